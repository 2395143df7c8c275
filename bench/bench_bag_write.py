"""Benchmark of :class:`rz_bag.writer.BagWriter`: 1,000,000 small messages into one bag.

The payload is a 76-byte CDR ``sensor_msgs/msg/JointState`` (frame ``fl``, one joint ``z`` with
position, velocity and effort), serialized once with rosbags.
Prints messages per second for the write loop alone and including ``close()``, next to the
bare ``mcap.writer.Writer`` on the same data (the ceiling for a writer built on it).
"""

from __future__ import annotations

import platform
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from mcap.writer import CompressionType, Writer

from rz_bag.metadata import QosProfile, TopicInfo
from rz_bag.schemas import typestore
from rz_bag.writer import BagWriter

N = 1_000_000


def _payload() -> bytes:
    store = typestore()
    types = store.types
    stamp = types["builtin_interfaces/msg/Time"](sec=1, nanosec=2)
    header = types["std_msgs/msg/Header"](stamp=stamp, frame_id="fl")
    one = np.ones(1)
    msg = types["sensor_msgs/msg/JointState"](header=header, name=["z"], position=one, velocity=one, effort=one)
    return bytes(store.serialize_cdr(msg, "sensor_msgs/msg/JointState"))


PAYLOAD = _payload()


def bench_bag(root: Path, compression: str, n: int = N) -> tuple[float, float]:
    start = time.perf_counter()
    with BagWriter(root / f"bag_{compression}", compression=compression) as bag:
        channel = bag.add_topic(TopicInfo("/j", "sensor_msgs/msg/JointState", offered_qos_profiles=[QosProfile()]))
        write = bag.write
        for i in range(n):
            write(channel, i, PAYLOAD)
        loop = time.perf_counter()
    return n / (loop - start), n / (time.perf_counter() - start)


def bench_mcap(root: Path, n: int = N) -> float:
    start = time.perf_counter()
    with (root / "bare.mcap").open("wb") as out:
        writer = Writer(out, chunk_size=262_144, compression=CompressionType.ZSTD)
        writer.start("ros2", "bench")
        channel = writer.register_channel("/j", "cdr", writer.register_schema("s", "ros2msg", b""))
        add = writer.add_message
        for i in range(n):
            add(channel, i, PAYLOAD, i, i)
        writer.finish()
    return n / (time.perf_counter() - start)


def run(n: int = N) -> dict[str, Any]:
    """Messages per second: the bare mcap writer, and BagWriter with zstd and without compression."""
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        out: dict[str, Any] = {"messages": n, "payload_bytes": len(PAYLOAD), "bare_mcap_per_s": bench_mcap(root, n)}
        for compression in ("zstd", "none"):
            loop, total = bench_bag(root, compression, n)
            out[f"bag_{compression}"] = {"loop_per_s": loop, "with_close_per_s": total}
    return out


def main() -> None:
    print(f"python {sys.version.split()[0]} on {platform.machine()}, {N:,} messages of {len(PAYLOAD)} bytes")
    result = run()
    print(f"bare mcap.writer.Writer (zstd)          : {result['bare_mcap_per_s']:>9,.0f} msg/s")
    for compression in ("zstd", "none"):
        r = result[f"bag_{compression}"]
        print(f"BagWriter {compression:<4} write loop / with close: {r['loop_per_s']:>9,.0f} / "
              f"{r['with_close_per_s']:,.0f} msg/s")


if __name__ == "__main__":
    main()
