"""Bad travel input into a live observer: refused, named on /diagnostics, never published; recovery after."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from graph_helpers import Diagnostics, Lockstep, Peer, node_process, ros_env, stamp_ns
from hypothesis import given, settings
from hypothesis import strategies as st
from sensor_msgs.msg import JointState

from rz_cdr.codec import encode_joint_state
from rz_model.estimation.input_guard import InputLimits
from rz_model.estimation.observer import EstimatorParams, NormalReactionObserver
from rz_model.parameters.params import CornerParams, SuspensionMode
from rz_model.physics.drive import drive
from rz_model.physics.scenario import Scenario
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.terrain import TerrainParams
from rz_model.pipelines.observer_pipeline import ObserverPipeline
from rz_ros.qos import SAMPLE_QOS

pytestmark = pytest.mark.node

T0_NS = 1_000_000_000_000  # stamps start at 1000 s
CLOCK0_NS = 10_000_000_000_000  # the observer's clock (the test's /clock) starts at 10 000 s
MS = 1_000_000
JOINT = "fl_suspension"
STATUS = "observer: travel input"
SPACING = 300  # good samples after each one-off fault
FAULTS = 11  # one-off faults in the stream (_script)
# Samples the default estimator withholds after a restart (182 for the adaptive bank, active, 1 kHz).
SETTLE = NormalReactionObserver(CornerParams(), SuspensionMode.ACTIVE, EstimatorParams(), 1000.0).settle_samples


class ObserverLink:
    """A live observer process for /fl in lockstep, fed and heard by the test's node (tests/graph_helpers.py).

    The test plays the simulator: it publishes up to 50 travel messages, then ``/clock``, and waits
    for the observer's progress, so nothing it sends can be lost and the observer's clock is the
    test's: 1 ms per message sent, whatever stamps the messages carry.
    """

    def __init__(self, peer: Peer) -> None:
        self.peer = peer
        self.process = node_process("rz_observer.observer_node", peer.env, "-p", "suspension.mode:=active",
                                    "-p", "diagnostic_updater.period:=0.2", lockstep=True)
        self.travel = peer.node.create_publisher(JointState, "/fl/suspension/travel", SAMPLE_QOS)
        peer.keep("/fl/normal_reaction", WrenchStamped, SAMPLE_QOS)
        self.diagnostics = Diagnostics(peer)
        self.step = Lockstep(peer, "/clock", "/fl/observer")
        self.clock_ns = CLOCK0_NS
        self._outputs: list[tuple[int, float]] = []
        assert peer.spin_until(lambda: self.travel.get_subscription_count() >= 1 and self.statuses, 30.0), \
            "observer did not come up"
        self.step.ready(self.clock_ns)

    @property
    def statuses(self) -> list[tuple[int, str, dict[str, str]]]:
        """(level, message, values) of every "observer: travel input" status, in arrival order."""
        return [(s.level, s.message, s.values) for s in self.diagnostics.of(STATUS, "fl")]

    @property
    def outputs(self) -> list[tuple[int, float]]:
        """(stamp [ns], R_z [N]) of every estimate received, in arrival order."""
        for msg in self.peer.messages("/fl/normal_reaction")[len(self._outputs):]:
            self._outputs.append((stamp_ns(msg.header.stamp), msg.wrench.force.z))
        return self._outputs

    def send(self, messages: list[object]) -> None:
        """Publish in lockstep: the clock moves on 1 ms per message."""

        def timed() -> Iterator[tuple[int, object]]:
            for message in messages:
                self.clock_ns += MS
                yield self.clock_ns, message

        self.step.feed(self.travel.publish, timed())

    def wait(self, seconds: float) -> None:
        """Let ``seconds`` pass on the observer's clock, with no input."""
        self.clock_ns += round(seconds * 1e9)
        self.step.advance(self.clock_ns)

    def close(self) -> int | None:
        alive = self.process.poll()
        self.process.terminate()
        self.process.wait(timeout=20)
        return alive


def _running_link(peer: Peer) -> Iterator[ObserverLink]:
    link = ObserverLink(peer)
    try:
        yield link
    finally:
        link.close()


link = pytest.fixture(_running_link, name="link")


def _sample(k: int, travel: float, force: float) -> bytes:
    sec, nanosec = divmod(T0_NS + k * MS, 1_000_000_000)
    return encode_joint_state(sec, nanosec, b"", JOINT.encode(), travel, force)


def _joint_state(stamp_ns: int, names: list[str], position: list[float], effort: list[float]) -> JointState:
    msg = JointState(name=names, position=position, effort=effort)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    return msg


def _script(travel: np.ndarray, force: np.ndarray) -> tuple[list[object], list[tuple[int, float, float] | None]]:
    """The faulty stream, and what each message carries (stamp, L, F_sd) for the guard to judge."""
    messages: list[object] = []
    carried: list[tuple[int, float, float] | None] = []

    def good(k: int) -> None:
        messages.append(_sample(k, float(travel[k]), float(force[k])))
        carried.append((T0_NS + k * MS, float(travel[k]), float(force[k])))

    def bad(message: object, content: tuple[int, float, float] | None) -> None:
        messages.append(message)
        carried.append(content)

    stamp = lambda k: T0_NS + k * MS  # noqa: E731
    faults = [
        lambda k: bad(_sample(k, math.nan, 0.0), (stamp(k), math.nan, 0.0)),
        lambda k: bad(_sample(k, 0.0, math.inf), (stamp(k), 0.0, math.inf)),
        lambda k: bad(_joint_state(stamp(k), [JOINT], [], []), None),
        lambda k: bad(_joint_state(stamp(k), ["fr_suspension"], [0.0], []), None),
        lambda k: bad(_joint_state(stamp(k), [], [0.0], []), None),
        lambda k: bad(encode_joint_state(0, 0, b"", JOINT.encode(), float(travel[k]), 0.0), (0, float(travel[k]), 0.0)),
        lambda k: bad(_sample(k - 1, float(travel[k]), float(force[k])), (stamp(k - 1), 0.0, 0.0)),
        lambda k: bad(_sample(k - 40, float(travel[k]), float(force[k])), (stamp(k - 40), 0.0, 0.0)),
        lambda k: bad(_sample(k, 4.0, 0.0), (stamp(k), 4.0, 0.0)),
        lambda k: bad(_sample(k, float(travel[k]), 2e7), (stamp(k), float(travel[k]), 2e7)),  # > 100 R_z,s
        lambda k: bad(b"\x00\x01\x00\x00garbage", None),
    ]
    k = 0
    while k < 1000:  # settle
        good(k)
        k += 1
    assert len(faults) == FAULTS
    for fault in faults:  # one of each, far enough apart for each to be reported
        fault(k)
        k += 1
        for _ in range(SPACING):
            good(k)
            k += 1
    k += 300  # a 0.3 s dropout
    for _ in range(800):
        good(k)
        k += 1
    for _ in range(250):  # the sender runs at 500 Hz for 0.5 s
        good(k)
        k += 2
    for _ in range(1000):  # and back at 1 kHz
        good(k)
        k += 1
    return messages, carried


def _expected(carried: list[tuple[int, float, float] | None]) -> tuple[list[bool], dict[int, float]]:
    """Which messages the library's pipeline uses, and what it publishes (stamp: R_z).

    The messages without our joint's entry are refused before the stamp checks, so they are left out.
    """
    pipeline = ObserverPipeline(CornerParams(), "active", EstimatorParams(), 1000.0, InputLimits(), JOINT)
    used, published = [], {}
    for c in carried:
        before = pipeline.health.accepted
        if c is not None:
            stamp, travel, force = c
            r_z = pipeline.step(stamp // 1_000_000_000, stamp % 1_000_000_000, [JOINT], [travel], [force], 0.0)
            if r_z is not None:
                published[stamp] = r_z
        used.append(pipeline.health.accepted > before)
    return used, published


def test_bad_samples_are_refused_named_and_never_published(link: ObserverLink) -> None:
    scenario = Scenario(terrain=TerrainParams(terrain_class="D"),
                        suspension=dataclasses.replace(Scenario().suspension, mode=SuspensionMode.ACTIVE))
    run = drive(scenario, 8.0).trajectory
    travel = TravelSensor(SensorParams(noise_std=5e-5)).measure(run.travel)
    messages, carried = _script(travel, run.damper_force)
    use, expected = _expected(carried)
    link.send(messages)
    link.wait(1.0)  # the input stops: one more second on the observer's clock
    assert link.close() is None, "the observer died"

    stamps = np.array([s for s, _ in link.outputs])
    values = np.array([v for _, v in link.outputs])
    assert np.isfinite(values).all()
    assert (np.diff(stamps) > 0).all()  # no duplicated or backwards sample went out
    used = {c[0] for c, u in zip(carried, use, strict=False) if u}
    assert set(stamps.tolist()) <= used  # nothing is published for a refused sample
    assert stamps.tolist() == list(expected)  # exactly what the library's pipeline publishes
    assert np.allclose(values, list(expected.values()), rtol=1e-9, atol=0)
    k = (stamps - T0_NS) // MS
    truth = run.normal_reaction[k]
    error = np.abs(values - truth) / 13750.677
    assert np.sqrt(np.mean(error**2)) < 0.02 and error.max() < 0.08
    # Output resumes after the one-off faults, after the dropout, and once the rate is right again.
    rate_from = T0_NS + (1000 + FAULTS * (SPACING + 1) + 300 + 800) * MS
    rate_to = rate_from + 500 * MS
    # No estimate at a foreign rate: the first 2 ms step cannot be told from a one-sample dropout and is
    # bridged (its estimate is the model's over the real 2 ms); the second reveals the rate.
    assert not ((stamps >= rate_from + 3 * MS) & (stamps < rate_to)).any()
    assert ((stamps > rate_to) & (stamps < rate_to + 1000 * MS)).sum() >= 1000 - SETTLE - 4
    assert ((stamps > rate_from - 800 * MS) & (stamps < rate_from)).sum() >= 800 - SETTLE

    messages_seen = [m for _, m, _ in link.statuses]
    for phrase in ("non-finite value", "empty position array", "wrong joint name", "missing joint name",
                   "zero or negative stamp", "duplicate stamp", "stamp went backwards", "travel out of range",
                   "damper force out of range: damper force 2e+07 N outside +-100 R_z,s",
                   "malformed message", "dropout: 300 samples missing",
                   "sample-rate mismatch: sample interval 2.000 ms"):
        assert any(phrase in m for m in messages_seen), (phrase, messages_seen)
    level, message, counts = [s for s in link.statuses if s[0] != 3][-1]  # before the input stopped
    assert (level, message) == (0, "estimating R_z")  # recovered by itself
    assert counts["refused: non-finite value"] == "2" and counts["refused: stamp went backwards"] == "1"
    assert counts["refused: malformed message"] == "1" and counts["published"] == str(len(values))


def test_a_status_goes_stale_when_travel_stops(link: ObserverLink) -> None:
    link.send([_sample(k, 0.0, 0.0) for k in range(300)])
    # STALE once input.stale_timeout (0.5 s) has passed on the observer's clock, the test's in lockstep. That
    # clock moved in steps of 50 messages: the last samples were taken at the step before them, 50 ms earlier.
    link.wait(0.44)
    assert link.statuses[-1][0] != 3, link.statuses[-3:]
    link.wait(0.02)
    level, message, _ = link.statuses[-1]
    assert (level, message) == (3, "no travel input for 0.51 s"), link.statuses[-3:]


_floats = st.one_of(st.floats(width=64), st.sampled_from([0.0, 0.01, -0.3, 1e308]))
def _fuzzed_joint_state(sec: int, nanosec: int, names: list[str], position: list[float],
                        effort: list[float]) -> JointState:
    msg = JointState(name=names, position=position, effort=effort)
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
    return msg


_joint_states = st.builds(
    _fuzzed_joint_state,
    st.one_of(st.integers(0, 2000), st.sampled_from([-(2**31), -1, 2**31 - 1])),
    st.one_of(st.integers(0, 999_999_999), st.sampled_from([1_000_000_000, 2**32 - 1])),
    st.lists(st.sampled_from([JOINT, "fr_suspension", "", "fl_suspension\u00e9"]), max_size=3),
    st.lists(_floats, max_size=3), st.lists(_floats, max_size=2))
_garbage = st.binary(max_size=120).map(lambda b: b"\x00\x01\x00\x00" + b)
# A random message: one of ours with its stamp some 0.25 ms steps from the last sound sample
# (backwards, duplicate, off-grid, a dropout ahead) and random values, or any JointState, or garbage.
_near = st.tuples(st.one_of(st.integers(-5, 6), st.integers(-5, 60)), _floats, _floats)
_streams = st.lists(st.one_of(_near, _near, _joint_states, _garbage), min_size=1, max_size=30)
FUZZ_T0_NS = 3_000 * 1_000_000_000  # after the fuzzed JointStates' own stamps (up to 2000 s), mostly
FUZZ_PREFIX = 200  # sound samples that settle the estimate (after a resync, if the last example left one)


@pytest.fixture(scope="module")
def shared_link() -> Iterator[ObserverLink]:
    peer = Peer(ros_env())
    try:
        yield from _running_link(peer)
    finally:
        peer.close()


def test_random_malformed_joint_states_give_no_output_or_a_bounded_one(shared_link: ObserverLink) -> None:
    """Each example settles the estimate, then sends random messages each followed by a sound sample.

    Every output must be finite and within 10 R_z,s; and the check must see estimates that the
    random messages could have reached: outputs for the sound samples among them.
    """
    cursor = FUZZ_T0_NS
    among: list[set[int]] = []  # per example: the stamps of the sound samples among its random messages

    @settings(max_examples=40, deadline=None)
    @given(_streams)
    def check(stream: list[object]) -> None:
        nonlocal cursor
        messages: list[object] = []
        for _ in range(FUZZ_PREFIX):
            cursor += MS
            messages.append(_stamped(cursor, 0.0, 0.0))
        among.append(set())
        for item in stream:
            if isinstance(item, tuple):
                quarters, travel, force = item
                item = _stamped(cursor + quarters * MS // 4, travel, force)
            messages.append(item)
            cursor += MS
            messages.append(_stamped(cursor, 0.0, 0.0))
            among[-1].add(cursor)
        cursor += 100 * MS
        shared_link.send(messages)
        assert shared_link.process.poll() is None, "the observer died"

    check()
    assert shared_link.process.poll() is None, "the observer died"
    for _, value in shared_link.outputs:
        assert math.isfinite(value) and abs(value - 13750.677) <= 10.0 * 13750.677
    published = {stamp for stamp, _ in shared_link.outputs}
    reached = sum(1 for stamps in among if stamps & published)
    assert reached >= len(among) // 4, f"only {reached} of {len(among)} examples published among their random messages"


def _stamped(stamp_ns: int, travel: float, force: float) -> bytes:
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    return encode_joint_state(sec, nanosec, b"", JOINT.encode(), travel, force)


def test_after_the_fuzzing_good_input_is_estimated_again(shared_link: ObserverLink) -> None:
    before = len(shared_link.outputs)
    # Stamps from 1000 s on: behind whatever the fuzzer left as the last stamp (up to 2^31 s),
    # so the observer has to take them up as a new timeline (10 samples), then settle.
    shared_link.send([_sample(k, 0.0, 0.0) for k in range(400)])
    assert len(shared_link.outputs) - before >= 400 - 10 - SETTLE
    # Those may continue a timeline a fuzzed example left a few ms before 1000 s, bridged across the
    # gap from what that example fed in; after 10 s of silence (a restart) the estimate is the static load.
    before = len(shared_link.outputs)
    shared_link.send([_sample(k, 0.0, 0.0) for k in range(10_400, 10_800)])
    assert len(shared_link.outputs) - before >= 400 - SETTLE
    bad = [(s, v) for s, v in shared_link.outputs[before:] if not abs(v - 13750.677) < 50.0]
    assert not bad, (len(bad), bad[:5])
