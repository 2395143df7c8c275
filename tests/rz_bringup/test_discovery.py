"""Who can see a graph: the domain and discovery range a run decides from the user's environment."""

from __future__ import annotations

import pytest

from rz_bringup.discovery import discovery_environment
from rz_model.errors import ParameterError

pytestmark = pytest.mark.offline


def test_an_unset_range_gets_the_commands_default() -> None:
    d = discovery_environment({}, "LOCALHOST")
    assert (d.domain_id, d.domain_source, d.range, d.range_source) == (0, "default", "LOCALHOST", "default")
    assert d.environment == {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    assert d.banner() == "domain 0 (default), discovery LOCALHOST (default)"
    assert discovery_environment({"ROS_AUTOMATIC_DISCOVERY_RANGE": ""}, "SUBNET").environment == {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}  # empty is unset, as rcl reads it


def test_the_users_variables_are_respected() -> None:
    d = discovery_environment({"ROS_DOMAIN_ID": "17", "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}, "LOCALHOST")
    assert (d.domain_id, d.domain_source, d.range, d.range_source) == (17, "ROS_DOMAIN_ID", "SUBNET",
                                                                       "ROS_AUTOMATIC_DISCOVERY_RANGE")
    assert d.environment == {}  # nothing overridden
    legacy = discovery_environment({"ROS_LOCALHOST_ONLY": "1"}, "SUBNET")  # rcl then ignores the range
    assert (legacy.range, legacy.range_source, legacy.environment) == ("LOCALHOST", "ROS_LOCALHOST_ONLY=1", {})


def test_domain_id_option_overrides_the_environment() -> None:
    d = discovery_environment({"ROS_DOMAIN_ID": "17"}, "LOCALHOST", domain_id=232)
    assert (d.domain_id, d.domain_source) == (232, "--domain-id")
    assert d.environment == {"ROS_DOMAIN_ID": "232", "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}


@pytest.mark.parametrize(("environ", "domain_id", "name"), [
    ({}, 233, "--domain-id"), ({}, -1, "--domain-id"),
    ({"ROS_DOMAIN_ID": "abc"}, None, "ROS_DOMAIN_ID"), ({"ROS_DOMAIN_ID": "500"}, None, "ROS_DOMAIN_ID"),
    ({"ROS_AUTOMATIC_DISCOVERY_RANGE": "localhost"}, None, "ROS_AUTOMATIC_DISCOVERY_RANGE"),
])
def test_a_bad_value_is_refused_naming_where_it_came_from(environ: dict[str, str], domain_id: int | None,
                                                          name: str) -> None:
    with pytest.raises(ParameterError) as err:
        discovery_environment(environ, "LOCALHOST", domain_id)
    assert err.value.name == name
    assert str(err.value).startswith(f"{name} must be ")
