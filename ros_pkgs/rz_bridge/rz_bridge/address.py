"""The bridge's listening address: ``[HOST:]PORT``, loopback unless the user names another host.

The Foxglove WebSocket protocol has no authentication: whoever reaches the port reads every
topic (and, with the parameter capability, could change parameters). So the default host is
127.0.0.1 and any other address has to be written out by the user.
"""

from __future__ import annotations

import ipaddress
from typing import NamedTuple

from rz_bridge.errors import BridgeError

__all__ = ["DEFAULT_HOST", "DEFAULT_PORT", "Address", "is_loopback", "parse_address"]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765  # foxglove_bridge's default


class Address(NamedTuple):
    """Where the WebSocket server listens."""

    host: str
    port: int

    def __str__(self) -> str:
        return f"[{self.host}]:{self.port}" if ":" in self.host else f"{self.host}:{self.port}"


def parse_address(text: str, option: str = "--foxglove") -> Address:
    """Parse ``PORT``, ``HOST:PORT`` or ``[IPv6]:PORT``; the host defaults to 127.0.0.1.

    ``option`` names the option in the error message.

    Raises:
        BridgeError: No valid port in 0..65535 (0 = any free port), or an empty host.
    """
    value = text.strip()
    host, sep, port_text = value.rpartition(":")
    if not sep:
        host, port_text = DEFAULT_HOST, value
    elif host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
    if not host or ("]" in host or "[" in host):
        raise BridgeError(f"{option}: bad host in {text!r}; allowed: [HOST:]PORT, e.g. 8765 or 127.0.0.1:8765")
    try:
        port = int(port_text)
    except ValueError:
        port = -1
    if not 0 <= port <= 65535:
        raise BridgeError(f"{option}: port must be an integer in [0, 65535] (0 = any free port), got {text!r}")
    return Address(host, port)


def is_loopback(host: str) -> bool:
    """True for 127.0.0.0/8, ::1 and ``localhost``: addresses only this machine can reach."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False
