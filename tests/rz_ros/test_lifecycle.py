"""observer and monitor driven as Nav2's lifecycle manager would: from a separate process, through the services.

The two nodes start with ``autostart:=false`` and ``lockstep.enabled``. This test process is the
manager: it calls ``~/change_state``, checks ``~/get_state`` and ``~/get_available_transitions``
after each step, and keeps travel and R_z flowing all along, so that "silent" means silent with
input present. While the nodes are active it feeds them in lockstep (it plays the simulator): what
they publish for the samples fed is all in when a feed returns.
"""

from __future__ import annotations

import subprocess
import time
from collections.abc import Iterator

import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from graph_helpers import Diagnostics, Lockstep, Peer, node_process
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetAvailableTransitions, GetState
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from sensor_msgs.msg import JointState

from rz_model.monitoring.boundaries import BoundaryTable
from rz_model.parameters.params import CornerParams, TireParams, TractionParams
from rz_model.soil.soils import soil_by_name
from rz_ros.qos import SAMPLE_QOS, WINDOW_QOS

pytestmark = pytest.mark.node

NODES = ("/fl/observer", "/fl/monitor")
R_ZS = 13750.677  # the fed R_z [N]: the default corner's static load
FED_FRAME = "lifecycle_test"  # our R_z; the observer's carry fl_contact

# The transitions the standard state machine offers in each primary state (lifecycle_msgs ids).
OFFERED = {
    State.PRIMARY_STATE_UNCONFIGURED: {Transition.TRANSITION_CONFIGURE, Transition.TRANSITION_UNCONFIGURED_SHUTDOWN},
    State.PRIMARY_STATE_INACTIVE: {Transition.TRANSITION_CLEANUP, Transition.TRANSITION_ACTIVATE,
                                   Transition.TRANSITION_INACTIVE_SHUTDOWN},
    State.PRIMARY_STATE_ACTIVE: {Transition.TRANSITION_DEACTIVATE, Transition.TRANSITION_ACTIVE_SHUTDOWN},
}


# The state each transition leads to (lifecycle_msgs ids).
GOES_TO = {Transition.TRANSITION_CONFIGURE: State.PRIMARY_STATE_INACTIVE,
           Transition.TRANSITION_ACTIVATE: State.PRIMARY_STATE_ACTIVE,
           Transition.TRANSITION_DEACTIVATE: State.PRIMARY_STATE_INACTIVE,
           Transition.TRANSITION_CLEANUP: State.PRIMARY_STATE_UNCONFIGURED,
           Transition.TRANSITION_ACTIVE_SHUTDOWN: State.PRIMARY_STATE_FINALIZED,
           Transition.TRANSITION_INACTIVE_SHUTDOWN: State.PRIMARY_STATE_FINALIZED}


def _ns(stamp: Time) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


class Manager:
    """The lifecycle manager's side: service clients, the input feed and what the data topics carried."""

    def __init__(self, peer: Peer) -> None:
        self.peer = peer
        n = self.node = peer.node
        self.change = {name: n.create_client(ChangeState, f"{name}/change_state") for name in NODES}
        self.state = {name: n.create_client(GetState, f"{name}/get_state") for name in NODES}
        self.offered = {name: n.create_client(GetAvailableTransitions, f"{name}/get_available_transitions")
                        for name in NODES}
        self.set_client = n.create_client(SetParameters, "/fl/monitor/set_parameters")
        self.travel = n.create_publisher(JointState, "/fl/suspension/travel", SAMPLE_QOS)
        self.reaction = n.create_publisher(WrenchStamped, "/fl/normal_reaction", SAMPLE_QOS)
        self.step = Lockstep(peer, "/clock", "/fl/monitor")  # the monitor follows the observer, which follows /clock
        # Per data topic: (stamp [ns], value) received. Every output carries the stamp of the input
        # sample it came from, so an output stamped after the last sample fed before a transition
        # was published after it, however late this process reads it.
        self.seen: dict[str, list[tuple[int, float]]] = {"/fl/normal_reaction": [], "/fl/margins": [],
                                                         "/fl/limits": []}
        self.diagnostics = Diagnostics(peer)

        def estimate(msg: WrenchStamped) -> None:
            if msg.header.frame_id != FED_FRAME:
                self.seen["/fl/normal_reaction"].append((_ns(msg.header.stamp), msg.wrench.force.z))

        n.create_subscription(WrenchStamped, "/fl/normal_reaction", estimate, SAMPLE_QOS)
        for topic in ("/fl/margins", "/fl/limits"):
            n.create_subscription(Vector3Stamped, topic, lambda m, t=topic: self.seen[t].append(
                (_ns(m.header.stamp), m.vector.x)), WINDOW_QOS)
        self.k = 0

    def call(self, client, request):
        """A request safe to repeat (a query, or a parameter set to the same value)."""
        response = self.peer.call(client, request, timeout=10.0, attempts=3)
        assert response is not None, f"no answer from {client.srv_name} to 3 requests"
        return response

    def transition(self, name: str, transition: int) -> bool:
        response = self.peer.call(self.change[name], ChangeState.Request(transition=Transition(id=transition)),
                                  timeout=10.0)
        if response is None:  # the answer was lost, not the request: the state says whether it happened
            return bool(self.call(self.state[name], GetState.Request()).current_state.id == GOES_TO[transition])
        return bool(response.success)

    def check_state(self, name: str, expected: int) -> None:
        state = self.call(self.state[name], GetState.Request()).current_state
        assert state.id == expected, f"{name} is {state.label}, expected state {expected}"
        if expected in OFFERED:
            offered = self.call(self.offered[name], GetAvailableTransitions.Request()).available_transitions
            assert {t.transition.id for t in offered} == OFFERED[expected], (name, state.label, offered)

    def set_parameter(self, name: str, value: str) -> tuple[bool, str]:
        pv = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
        result = self.call(self.set_client, SetParameters.Request(parameters=[ParameterMsg(name=name, value=pv)]))
        return result.results[0].successful, result.results[0].reason

    def feed(self, samples: int, travel: bool = True, reaction: bool = True, active: bool = True) -> None:
        """Publish travel (0 m, the static position) and R_z on a 1 kHz stamp grid, ``samples`` of each.

        Active nodes are fed in lockstep (each stretch of 50 samples taken before the next); inactive
        ones answer no progress, so then the samples only go out, and the feed spins 0.5 s after.
        """
        joint = JointState(name=["fl_suspension"], position=[0.0], effort=[0.0])
        wrench = WrenchStamped()
        wrench.header.frame_id = FED_FRAME
        wrench.wrench.force.z = R_ZS
        if active and self.step.answered is None:
            self.step.ready(self.k * 1_000_000)
        for _ in range(samples):
            self.k += 1
            sec, nanosec = divmod(self.k * 1_000_000, 1_000_000_000)
            for msg, on, pub in ((joint, travel, self.travel), (wrench, reaction, self.reaction)):
                if on:
                    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
                    pub.publish(msg)
            if self.k % 50 == 0:
                if active:
                    self.step.advance(self.k * 1_000_000)
                else:
                    self.step._publish(self.k * 1_000_000)
        if active:
            self.step.advance(self.k * 1_000_000)
        else:
            self.peer.spin_for(0.5)

    def counts(self, after_ns: int = -1) -> dict[str, int]:
        return {t: sum(1 for stamp, _ in v if stamp > after_ns) for t, v in self.seen.items()}

    def clear(self) -> None:
        for values in self.seen.values():
            values.clear()
        self.diagnostics.statuses.clear()


@pytest.fixture
def managed(peer: Peer) -> Iterator[tuple[Manager, list[subprocess.Popen[bytes]]]]:
    procs = [node_process(module, peer.env, "-p", "autostart:=false", lockstep=True)
             for module in ("rz_observer.observer_node", "rz_monitor.monitor_node")]
    manager = Manager(peer)
    try:
        yield manager, procs
    finally:
        for p in procs:
            if p.poll() is None:
                p.terminate()
            p.wait(timeout=20)


def _bearing(soil: str) -> float:
    return BoundaryTable(CornerParams(), TireParams(), soil_by_name(soil), TractionParams()).at(R_ZS, 0.27)[0]


def _silent(m: Manager, what: str) -> None:
    """Feed 500 samples after a transition and check that nothing came out of it after the transition."""
    fed_ns, since = m.k * 1_000_000, time.monotonic()  # the last sample fed before, and the time
    m.feed(500, active=False)
    assert m.counts(fed_ns) == dict.fromkeys(m.seen, 0), f"published while {what}: {m.counts(fed_ns)}"
    ours = [s for s in m.diagnostics.statuses if s.at > since and s.name.startswith(("observer:", "monitor:"))
            and not (s.level == 3 and "inactive" in s.message)]
    assert not ours, f"/diagnostics while {what}: {ours[:3]}"


def test_every_transition_through_the_services_and_publication_only_while_active(managed) -> None:
    m, procs = managed
    unconfigured, inactive, active = (State.PRIMARY_STATE_UNCONFIGURED, State.PRIMARY_STATE_INACTIVE,
                                      State.PRIMARY_STATE_ACTIVE)
    for name in NODES:
        m.check_state(name, unconfigured)
    _silent(m, "unconfigured")

    for name in NODES:
        assert m.transition(name, Transition.TRANSITION_CONFIGURE)
        m.check_state(name, inactive)
    _silent(m, "inactive")

    for name in NODES:
        assert m.transition(name, Transition.TRANSITION_ACTIVATE)
        m.check_state(name, active)
    m.clear()
    m.feed(500)
    assert all(m.counts().values()), f"active but not publishing: {m.counts()}"
    assert m.peer.spin_until(lambda: {s.name.split(":")[0] for s in m.diagnostics.statuses} >= {"observer", "monitor"},
                             10.0)

    m.clear()
    for name in NODES:
        assert m.transition(name, Transition.TRANSITION_DEACTIVATE)
        m.check_state(name, inactive)
    # Leaving active is said once on /diagnostics: every task STALE, "inactive".
    assert m.peer.spin_until(lambda: {s.name.split(":")[0] for s in m.diagnostics.statuses
                                      if s.level == 3 and "inactive" in s.message} >= {"observer", "monitor"}, 10.0), \
        m.diagnostics.statuses[-5:]
    _silent(m, "deactivated")

    # A parameter changed while inactive takes effect through cleanup and configure.
    m.clear()
    assert m.set_parameter("soil.name", "heavy_clay_40") == (True, "")
    for name in NODES:
        assert m.transition(name, Transition.TRANSITION_CLEANUP)
        m.check_state(name, unconfigured)
    _silent(m, "cleaned up")
    for name in NODES:
        assert m.transition(name, Transition.TRANSITION_CONFIGURE)
        assert m.transition(name, Transition.TRANSITION_ACTIVATE)
        m.check_state(name, active)
    m.clear()
    m.feed(500)
    assert m.seen["/fl/limits"]
    expected, before = _bearing("heavy_clay_40"), _bearing("norfolk_sandy_loam")
    assert abs(m.seen["/fl/limits"][-1][1] - expected) < 1.0 and abs(expected - before) > 1000.0

    # Shutdown from active (the observer) and from inactive (the monitor).
    assert m.transition("/fl/observer", Transition.TRANSITION_ACTIVE_SHUTDOWN)
    assert m.transition("/fl/monitor", Transition.TRANSITION_DEACTIVATE)
    m.check_state("/fl/monitor", inactive)
    assert m.transition("/fl/monitor", Transition.TRANSITION_INACTIVE_SHUTDOWN)
    for p in procs:  # a process whose nodes are all finalized ends by itself
        assert p.wait(timeout=30) == 0
