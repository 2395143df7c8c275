"""Bad travel input into a live observer: refused, named on /diagnostics, never published; recovery after."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
import time
from collections.abc import Iterator

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from graph_helpers import ros_env
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.context import Context
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.serialization import deserialize_message
from rclpy.task import Future
from sensor_msgs.msg import JointState

from rz_cdr.codec import encode_joint_state
from rz_model.drive import drive
from rz_model.input_guard import InputLimits
from rz_model.observer import EstimatorParams, NormalReactionObserver
from rz_model.observer_pipeline import ObserverPipeline
from rz_model.params import CornerParams, SuspensionMode
from rz_model.scenario import Scenario
from rz_model.sensor import SensorParams, TravelSensor
from rz_model.terrain import TerrainParams
from rz_ros.qos import DIAGNOSTICS_QOS, SAMPLE_QOS

T0_NS = 1_000_000_000_000  # stamps start at 1000 s
MS = 1_000_000
JOINT = "fl_suspension"
STATUS = "observer: travel input"
SPACING = 300  # good samples after each one-off fault
FAULTS = 11  # one-off faults in the stream (_script)
# Samples the default estimator withholds after a restart (182 for the adaptive bank, active, 1 kHz).
SETTLE = NormalReactionObserver(CornerParams(), SuspensionMode.ACTIVE, EstimatorParams(), 1000.0).settle_samples


class ObserverLink:
    """A live observer process for /fl, and a test node that feeds it and listens to it.

    The node spins on the EventsExecutor and takes the 1 kHz R_z raw, deserialized by rclpy only
    when :attr:`outputs` is read: a ``spin_once`` loop that deserialized each message fell more
    than the observer's 1000-sample history behind on a busy machine (tests/graph_helpers.py).
    """

    def __init__(self) -> None:
        env = ros_env()
        self.process = subprocess.Popen(
            [sys.executable, "-m", "rz_observer.observer_node", "--ros-args", "-r", "__ns:=/fl",
             "-p", "suspension.mode:=active", "-p", "diagnostic_updater.period:=0.2"], env=env)
        self.context = Context()
        rclpy.init(context=self.context, domain_id=int(env["ROS_DOMAIN_ID"]))
        self.node = rclpy.create_node("travel_source", context=self.context)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._never = Future()
        self.travel = self.node.create_publisher(JointState, "/fl/suspension/travel", SAMPLE_QOS)
        self._raw_outputs: list[bytes] = []
        self._outputs: list[tuple[int, float]] = []
        self.statuses: list[tuple[int, str, dict[str, str]]] = []
        self.node.create_subscription(WrenchStamped, "/fl/normal_reaction", self._raw_outputs.append, SAMPLE_QOS,
                                      raw=True)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_status, DIAGNOSTICS_QOS)
        self.spin_until(lambda: self.travel.get_subscription_count() >= 1 and self.statuses, 30.0)
        assert self.statuses, "observer did not come up"

    @property
    def outputs(self) -> list[tuple[int, float]]:
        """(stamp [ns], R_z [N]) of every estimate received, in arrival order."""
        for data in self._raw_outputs[len(self._outputs):]:
            msg = deserialize_message(data, WrenchStamped)
            self._outputs.append((msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec, msg.wrench.force.z))
        return self._outputs

    def _on_status(self, msg: DiagnosticArray) -> None:
        for s in msg.status:
            if s.name == STATUS and s.hardware_id == "fl":
                self.statuses.append((s.level[0], s.message, {kv.key: kv.value for kv in s.values}))

    def spin_until(self, done, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while not done() and time.monotonic() < deadline:
            self.executor.spin_until_future_complete(self._never, timeout_sec=0.02)

    def send(self, messages: list[object], rate_hz: float = 1000.0) -> None:
        """Publish at about ``rate_hz`` wall rate, spinning in between."""
        start = time.monotonic()
        for k, message in enumerate(messages):
            self.travel.publish(message)
            wait = start + (k + 1) / rate_hz - time.monotonic()
            if wait > 0 or k % 20 == 0:  # behind schedule, still take what arrived every 20 messages
                self.executor.spin_until_future_complete(self._never, timeout_sec=max(wait, 0.001))

    def close(self) -> int | None:
        alive = self.process.poll()
        self.process.terminate()
        self.process.wait(timeout=20)
        rclpy.try_shutdown(context=self.context)
        return alive


def _running_link() -> Iterator[ObserverLink]:
    link = ObserverLink()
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
            r_z = pipeline.sample(stamp // 1_000_000_000, stamp % 1_000_000_000, [JOINT], [travel], [force], 0.0)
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
    # Until every expected estimate is in (generous: the observer may lag under load), then 1 s for any extra.
    link.spin_until(lambda: len(link.outputs) >= len(expected), 60.0)
    link.spin_until(lambda: False, 1.0)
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
    link.spin_until(lambda: link.statuses[-1][0] == 3, 30.0)
    level, message, _ = link.statuses[-1]
    assert level == 3 and message.startswith("no travel input for "), link.statuses[-5:]
    # The observer's own clock: STALE once input.stale_timeout (0.5 s) has passed (printed to 10 ms, so 0.50),
    # (its check runs every 0.25 s; the slack is for a loaded machine).
    assert 0.5 <= float(message.removeprefix("no travel input for ").removesuffix(" s")) < 2.0, message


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


shared_link = pytest.fixture(_running_link, scope="module", name="shared_link")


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
        shared_link.send(messages, rate_hz=5000.0)
        assert shared_link.process.poll() is None, "the observer died"

    check()
    shared_link.spin_until(lambda: False, 0.5)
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
    # The fuzzing's last estimates first: on a busy machine the observer may still be working through it.
    drained = -1
    while drained != len(shared_link.outputs):
        drained = len(shared_link.outputs)
        shared_link.spin_until(lambda seen=drained: len(shared_link.outputs) > seen, 1.0)
    before = len(shared_link.outputs)
    # Stamps from 1000 s on: behind whatever the fuzzer left as the last stamp (up to 2^31 s),
    # so the observer has to take them up as a new timeline (10 samples), then settle.
    shared_link.send([_sample(k, 0.0, 0.0) for k in range(400)])
    shared_link.spin_until(lambda: len(shared_link.outputs) - before >= 400 - 10 - SETTLE, 3.0)
    assert len(shared_link.outputs) - before >= 400 - 10 - SETTLE
    # Those may continue a timeline a fuzzed example left a few ms before 1000 s, bridged across the
    # gap from what that example fed in; after 10 s of silence (a restart) the estimate is the static load.
    before = len(shared_link.outputs)
    shared_link.send([_sample(k, 0.0, 0.0) for k in range(10_400, 10_800)])
    shared_link.spin_until(lambda: len(shared_link.outputs) - before >= 400 - SETTLE, 3.0)
    assert len(shared_link.outputs) - before >= 400 - SETTLE
    bad = [(s, v) for s, v in shared_link.outputs[before:] if not abs(v - 13750.677) < 50.0]
    assert not bad, (len(bad), bad[:5])
