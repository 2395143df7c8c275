"""The bridge's address (loopback unless written out) and its count of client subscriptions."""

from __future__ import annotations

import threading

import pytest

from rz_bridge.address import Address, is_loopback, parse_address
from rz_bridge.demand import Demand
from rz_bridge.errors import BridgeError

pytestmark = pytest.mark.offline


@pytest.mark.parametrize(("text", "expected"), [
    ("8765", Address("127.0.0.1", 8765)),
    ("0", Address("127.0.0.1", 0)),
    ("127.0.0.1:9000", Address("127.0.0.1", 9000)),
    ("0.0.0.0:8765", Address("0.0.0.0", 8765)),
    ("localhost:1", Address("localhost", 1)),
    ("[::1]:8765", Address("::1", 8765)),
])
def test_addresses_parse_with_loopback_as_the_default_host(text: str, expected: Address) -> None:
    assert parse_address(text) == expected


@pytest.mark.parametrize("text", ["", "x", "65536", "-1", ":8765", "host:", "[::1:8765", "1.2.3.4:80:"])
def test_bad_addresses_are_refused_in_one_line(text: str) -> None:
    with pytest.raises(BridgeError) as err:
        parse_address(text)
    assert "\n" not in str(err.value)
    assert repr(text) in str(err.value)


def test_loopback_is_this_machine_only() -> None:
    assert all(is_loopback(h) for h in ("127.0.0.1", "127.1.2.3", "::1", "localhost"))
    assert not any(is_loopback(h) for h in ("0.0.0.0", "192.168.1.5", "::", "example.org"))
    assert str(Address("::1", 8765)) == "[::1]:8765"
    assert str(Address("127.0.0.1", 8765)) == "127.0.0.1:8765"


def test_demand_counts_clients_and_reports_each_change_once() -> None:
    demand = Demand()
    demand.subscribe("/a")
    demand.subscribe("/a")
    demand.subscribe("/b")
    assert demand.changes() == {"/a": True, "/b": True}
    assert demand.changes() == {}
    demand.unsubscribe("/a")
    assert demand.changes() == {"/a": True}  # one client left
    demand.unsubscribe("/a")
    demand.unsubscribe("/a")  # never below zero
    assert demand.changes() == {"/a": False}
    demand.subscribe("/a")
    assert demand.wanted("/a")


def test_demand_is_consistent_across_threads() -> None:
    demand = Demand()

    def churn() -> None:
        for _ in range(2000):
            demand.subscribe("/t")
            demand.unsubscribe("/t")

    threads = [threading.Thread(target=churn) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert demand.changes() == {"/t": False}
    assert not demand.wanted("/t")
