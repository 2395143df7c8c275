"""Parameters changed at runtime: a bad value is refused with its reason and the old one stays; a good one acts."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from graph_helpers import Lockstep, Peer, node_process
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters

from rz_model.monitoring.boundaries import BoundaryTable
from rz_model.parameters.params import CornerParams, TireParams, TractionParams
from rz_model.soil.soils import soil_by_name
from rz_ros.qos import SAMPLE_QOS, WINDOW_QOS

pytestmark = pytest.mark.node

R_ZS = 13750.677
T0_NS = 1_000_000_000_000


class MonitorLink:
    """A live monitor for /fl fed a steady R_z in lockstep, with its limits and its parameter services."""

    def __init__(self, peer: Peer) -> None:
        self.peer = peer
        self.process = node_process("rz_monitor.monitor_node", peer.env, lockstep=True)
        self.node = peer.node
        self.executor = peer.executor
        self.reaction = self.node.create_publisher(WrenchStamped, "/fl/normal_reaction", SAMPLE_QOS)
        self.limits: list[float] = []
        self.node.create_subscription(Vector3Stamped, "/fl/limits", lambda m: self.limits.append(m.vector.x),
                                      WINDOW_QOS)
        self.set_client = self.node.create_client(SetParameters, "/fl/monitor/set_parameters")
        self.get_client = self.node.create_client(GetParameters, "/fl/monitor/get_parameters")
        self.step = Lockstep(peer, "/fl/observer/progress", "/fl/monitor")
        self.k = 0
        # Both services matched before any call: a request sent before discovery can be lost.
        assert peer.spin_until(lambda: self.set_client.service_is_ready() and self.get_client.service_is_ready()
                               and self.reaction.get_subscription_count(), 30.0), "monitor did not come up"
        self.step.ready(T0_NS)

    def feed(self, samples: int) -> list[float]:
        """Publish ``samples`` steady R_z samples and return the W_s values the monitor reported meanwhile."""
        start = len(self.limits)
        msg = WrenchStamped()
        msg.wrench.force.z = R_ZS

        def stream():
            for _ in range(samples):
                self.k += 1
                stamp = T0_NS + self.k * 1_000_000
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
                yield stamp, msg

        self.step.feed(self.reaction.publish, stream())
        return self.limits[start:]

    def _call(self, client, request):
        # These requests are safe to repeat (a get, or a set that is refused or sets the same value).
        response = self.peer.call(client, request, timeout=10.0, attempts=3)
        assert response is not None, "no answer from the monitor to 3 requests of 10 s each"
        return response

    def set(self, name: str, value: float | str) -> tuple[bool, str]:
        if isinstance(value, str):
            pv = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
        else:
            pv = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(value))
        result = self._call(self.set_client, SetParameters.Request(parameters=[ParameterMsg(name=name, value=pv)]))
        return result.results[0].successful, result.results[0].reason

    def get(self, name: str) -> ParameterValue:
        return self._call(self.get_client, GetParameters.Request(names=[name])).values[0]

    def close(self) -> None:
        self.process.terminate()
        self.process.wait(timeout=20)


@pytest.fixture
def monitor(peer: Peer) -> Iterator[MonitorLink]:
    link = MonitorLink(peer)
    try:
        yield link
    finally:
        link.close()


def _static_bearing(soil: str) -> float:
    return BoundaryTable(CornerParams(), TireParams(), soil_by_name(soil), TractionParams()).at(R_ZS, 0.27)[0]


def test_changing_the_soil_moves_the_bearing_capacity(monitor: MonitorLink) -> None:
    before = monitor.feed(200)
    assert before and abs(before[-1] - _static_bearing("norfolk_sandy_loam")) < 1.0
    assert monitor.set("soil.name", "heavy_clay_40") == (True, "")
    after = monitor.feed(200)
    expected = _static_bearing("heavy_clay_40")
    assert abs(after[-1] - expected) < 1.0 and abs(expected - before[-1]) > 1000.0
    assert monitor.get("soil.cohesion").double_value == soil_by_name("heavy_clay_40").cohesion  # the soil came whole


@pytest.mark.parametrize(
    ("name", "value", "reason"),
    # rclpy refuses a value outside the descriptor's closed range in its own words; the model
    # refuses the open ends and names in the same words as at start-up.
    [("soil.n", 2.5, "Parameter soil.n out of range Min: 0.0, Max: 2.0, value: 2.5"),
     ("soil.n", 0.0, "soil.n must be in (0, 2], got 0.0"),
     ("soil.friction_angle_deg", 50.0, "soil.friction_angle_deg must be in [0, 50), got 50.0"),
     ("tire.width", 0.0, "tire.width must be in (0, 2], got 0.0"),
     ("corner.sprung_mass", -5.0, "Parameter corner.sprung_mass out of range Min: 0.0, Max: 1000000.0, value: -5.0"),
     ("soil.name", "moon_dust", "soil.name must be one of"),
     ("suspension.mode", "magic", "suspension.mode must be one of")],
)
def test_a_bad_runtime_value_is_refused_and_the_old_one_stays(monitor: MonitorLink, name: str, value: float | str,
                                                              reason: str) -> None:
    old = monitor.get(name)
    before = monitor.feed(100)
    ok, why = monitor.set(name, value)
    assert not ok and reason in why
    assert monitor.get(name) == old
    after = monitor.feed(100)
    assert after and after[-1] == before[-1]  # the boundaries did not move
