"""Test helper: read a bag the way `rz analyze` and `rz replay` do, and say how it ended.

Usage: ``python bag_consumer.py BAG [RLIMIT_AS_BYTES]`` prints ``ok N`` (N messages read) or
``BagError <message>``; anything else (a traceback, MemoryError, a crash) is a failure. With
RLIMIT_AS_BYTES the address space is capped first, to prove reading has bounded memory.
"""

from __future__ import annotations

import resource
import sys
from pathlib import Path

from rz_bag.columns import read_columns
from rz_bag.errors import BagError
from rz_bag.reader import decode, open_bag

ANALYZED = ("suspension/travel", "ground_truth/normal_reaction", "peak_friction")


def consume(bag: Path) -> str:
    """Open the bag, read its analysed topics in bulk, every message in order, and decode /diagnostics."""
    try:
        contents = open_bag(bag)
        names = [t.name for t in contents.info.topics]
        read_columns(contents, [n for n in names if n.endswith(ANALYZED)])
        count = 0
        for message in contents.messages():
            count += 1
            if message.topic == "/diagnostics":
                decode(message.type, message.data)
    except BagError as err:
        return f"BagError {err}"
    return f"ok {count}"


def main() -> int:
    if len(sys.argv) > 2:
        limit = int(sys.argv[2])
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    print(consume(Path(sys.argv[1])), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
