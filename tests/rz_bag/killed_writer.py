"""Test helper process: write COUNT messages into a new bag at DIR, then wait to be killed.

Usage: ``python killed_writer.py DIR COUNT CHUNK_SIZE``. Prints ``written COUNT`` once every
message has been handed to :meth:`rz_bag.writer.BagWriter.write`; the bag is never closed.
"""

from __future__ import annotations

import sys
import time

from rz_bag.metadata import TopicInfo
from rz_bag.writer import BagWriter


# std_msgs/msg/String "message <i>": CDR header, length, text, NUL
def payload(i: int) -> bytes:
    text = f"message {i:06d}".encode() + b"\x00"
    return b"\x00\x01\x00\x00" + len(text).to_bytes(4, "little") + text


def main() -> int:
    directory, count, chunk_size = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    writer = BagWriter(directory, chunk_size=chunk_size)
    channel = writer.add_topic(TopicInfo("/t", "std_msgs/msg/String"))
    for i in range(count):
        writer.write(channel, 1_000 + i, payload(i))
    print(f"written {count}", flush=True)
    time.sleep(600)
    return 0


if __name__ == "__main__":
    sys.exit(main())
