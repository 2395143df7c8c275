"""Who can see a graph: the DDS domain and discovery range every node of a run gets.

ROS 2 Jazzy's rcl reads two variables at ``rclpy.init``:

* ``ROS_DOMAIN_ID`` (0 when unset): participants on different domains never see each other.
* ``ROS_AUTOMATIC_DISCOVERY_RANGE``: ``SUBNET`` (the ROS default when unset), ``LOCALHOST``
  (only this computer), ``OFF`` (nobody, not even this computer's other processes) or
  ``SYSTEM_DEFAULT`` (the middleware's own setting). rcl takes any other value as ``LOCALHOST``;
  here it is refused instead. The deprecated ``ROS_LOCALHOST_ONLY=1`` still overrides it.

:func:`discovery_environment` decides what a command's children run with: a variable the
user has set is respected, an unset range gets the command's default (``rz graph``, a
simulation: ``LOCALHOST``), and ``--domain-id`` overrides ``ROS_DOMAIN_ID``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

from rz_model.errors import ParameterError

__all__ = ["DOMAIN_ENV", "MAX_DOMAIN_ID", "RANGES", "RANGE_ENV", "Discovery", "discovery_environment"]

DOMAIN_ENV = "ROS_DOMAIN_ID"
RANGE_ENV = "ROS_AUTOMATIC_DISCOVERY_RANGE"
_LOCALHOST_ONLY_ENV = "ROS_LOCALHOST_ONLY"
#: The largest domain id whose RTPS ports (7400 + 250 * id + offsets) stay below 65536.
MAX_DOMAIN_ID = 232
RANGES = ("LOCALHOST", "SUBNET", "OFF", "SYSTEM_DEFAULT")


class Discovery(NamedTuple):
    """The domain and discovery range of a run, and where each came from.

    Attributes:
        domain_id: The DDS domain.
        domain_source: ``--domain-id``, ``ROS_DOMAIN_ID`` (the user's) or ``default``.
        range: One of :data:`RANGES`.
        range_source: ``ROS_AUTOMATIC_DISCOVERY_RANGE`` (the user's), ``ROS_LOCALHOST_ONLY=1``
            or the command's ``default``.
        environment: The variables to set in every child's environment (and this process's).
    """

    domain_id: int
    domain_source: str
    range: str
    range_source: str
    environment: dict[str, str]

    def banner(self) -> str:
        """``domain 7 (--domain-id), discovery LOCALHOST (default)``."""
        return f"domain {self.domain_id} ({self.domain_source}), discovery {self.range} ({self.range_source})"


def _domain(value: object, name: str) -> int:
    allowed = f"an integer in [0, {MAX_DOMAIN_ID}]"
    try:
        domain = int(str(value).strip())
    except ValueError:
        raise ParameterError(name, value, allowed) from None
    if not 0 <= domain <= MAX_DOMAIN_ID:
        raise ParameterError(name, value, allowed)
    return domain


def discovery_environment(environ: Mapping[str, str], default_range: str,
                          domain_id: int | None = None) -> Discovery:
    """The discovery settings of a run started from ``environ``.

    Args:
        environ: The user's environment (``os.environ``).
        default_range: The command's range when the user has set none (one of :data:`RANGES`).
        domain_id: ``--domain-id``, or None to keep ``ROS_DOMAIN_ID``.

    Raises:
        ParameterError: ``--domain-id`` or ``ROS_DOMAIN_ID`` outside [0, 232], or a
            ``ROS_AUTOMATIC_DISCOVERY_RANGE`` that is none of :data:`RANGES`.
    """
    if default_range not in RANGES:
        raise ParameterError("default_range", default_range, f"one of {', '.join(RANGES)}")
    env: dict[str, str] = {}
    if domain_id is not None:
        domain, domain_source = _domain(domain_id, "--domain-id"), "--domain-id"
        env[DOMAIN_ENV] = str(domain)
    elif environ.get(DOMAIN_ENV, "").strip():
        domain, domain_source = _domain(environ[DOMAIN_ENV], DOMAIN_ENV), DOMAIN_ENV
    else:
        domain, domain_source = 0, "default"
    user_range = environ.get(RANGE_ENV, "").strip()
    if environ.get(_LOCALHOST_ONLY_ENV, "").strip() == "1":  # rcl then ignores the range
        discovery_range, range_source = "LOCALHOST", f"{_LOCALHOST_ONLY_ENV}=1"
    elif user_range:
        if user_range not in RANGES:
            raise ParameterError(RANGE_ENV, user_range, f"one of {', '.join(RANGES)} (or unset)")
        discovery_range, range_source = user_range, RANGE_ENV
    else:
        discovery_range, range_source = default_range, "default"
        env[RANGE_ENV] = default_range
    return Discovery(domain, domain_source, discovery_range, range_source, env)
