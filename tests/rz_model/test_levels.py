"""The one freshness rule: an input is STALE once silent for more than its timeout, or never heard."""

from __future__ import annotations

import pytest

from rz_model.levels import is_stale, silence

pytestmark = pytest.mark.offline


def test_stale_is_more_than_the_timeout_since_the_input_or_never_heard() -> None:
    assert is_stale(None, 0.0, 1.0)
    assert not is_stale(10.0, 11.0, 1.0)  # exactly the timeout: still fresh
    assert is_stale(10.0, 11.001, 1.0)


def test_the_silence_is_said_the_same_way_everywhere() -> None:
    assert silence(None, 5.0) == "yet"
    assert silence(3.0, 4.25) == "for 1.25 s"
