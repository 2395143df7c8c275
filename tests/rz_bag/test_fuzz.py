"""Hostile and damaged bags: mutated copies of bags/samples/{passive,active}, their first 2 s.

The mutations work on a short copy of each sample bag (its first complete chunks, rewritten as a
finalized bag by :func:`rz_bag.repair.repair_bag`: the same records, the same writer, the
scenario kept), so that reading each case back takes a fifth of the time the whole 10 s bag does.

Every case must end in success or a :class:`~rz_bag.errors.BagError` with a message, within
:data:`CASE_CPU_SECONDS` of this process's CPU time (a bound on the work a hostile file can cause,
which, unlike wall time, a busy neighbour does not stretch); the worst cases (inflated length
fields) run again in a child process whose address space is capped at :data:`ADDRESS_SPACE`,
which proves the memory bound.
The RNG is seeded, so a failing case can be rerun by its id.
"""

from __future__ import annotations

import random
import shutil
import struct
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest
from bag_consumer import consume

from rz_bag.repair import repair_bag

pytestmark = pytest.mark.offline

HERE = Path(__file__).parent
SAMPLES = HERE.parents[1] / "bags" / "samples"
CASE_CPU_SECONDS = 10.0  # typical cases take well under 1 s
ADDRESS_SPACE = 768 * 1024 * 1024  # the reader's imports take ~180 MB of it
SEED = 20261212
MCAP_MAGIC = b"\x89MCAP0\r\n"


def records(data: bytes) -> list[tuple[int, int, int]]:
    """(offset, opcode, length) of every top-level record of an intact MCAP file."""
    out, at = [], len(MCAP_MAGIC)
    while at + 9 <= len(data) - len(MCAP_MAGIC):
        opcode, length = struct.unpack_from("<BQ", data, at)
        out.append((at, opcode, length))
        at += 9 + length
    return out


def put_u64(data: bytearray, at: int, value: int) -> None:
    struct.pack_into("<Q", data, at, value)


def mcap_mutations(data: bytes, rng: random.Random) -> list[tuple[str, bytes]]:
    """Named mutated copies of one MCAP file."""
    cases: list[tuple[str, bytes]] = []
    size = len(data)
    for i in range(10):
        flipped = bytearray(data)
        for _ in range(rng.randint(1, 8)):
            at = rng.randrange(size)
            flipped[at] ^= 1 << rng.randrange(8)
        cases.append((f"bitflip{i}", bytes(flipped)))
    for i in range(5):
        cases.append((f"truncate{i}", data[: rng.randrange(size)]))
    for i in range(4):
        garbage = bytearray(data)
        at, length = rng.randrange(size), rng.randint(1, 4096)
        garbage[at : at + length] = rng.randbytes(min(length, size - at))
        cases.append((f"garbage_region{i}", bytes(garbage)))
    cases.append(("random_bytes", rng.randbytes(65536)))
    cases.append(("magic_then_random", MCAP_MAGIC + rng.randbytes(65536)))
    cases.append(("empty", b""))
    huge = (2**63 - 1, 2**40, size + 1)
    found = records(data)
    chunks = [r for r in found if r[1] == 0x06]
    picks = found[:3] + rng.sample(chunks, 2) + found[-2:]
    for offset, opcode, _ in picks:
        for value in huge:
            inflated = bytearray(data)
            put_u64(inflated, offset + 1, value)
            cases.append((f"record_length_{opcode:#04x}@{offset}={value}", bytes(inflated)))
    for offset, _, _ in rng.sample(chunks, 2):
        for field, at in (("uncompressed_size", 9 + 16), ("data_length", 9 + 32 + 4)):
            for value in (2**62, 2**31):
                inflated = bytearray(data)
                put_u64(inflated, offset + at, value)
                cases.append((f"chunk_{field}@{offset}={value}", bytes(inflated)))
    return cases


def write_case(root: Path, sample: Path, name: str, mcap: bytes | None = None, metadata: str | None = None,
               keep_metadata: bool = True) -> Path:
    bag = root / name.replace("/", "_")
    bag.mkdir()
    (bag / f"{bag.name}_0.mcap").write_bytes(mcap if mcap is not None else next(sample.glob("*.mcap")).read_bytes())
    if metadata is not None:
        (bag / "metadata.yaml").write_text(metadata)
    elif keep_metadata:
        text = (sample / "metadata.yaml").read_text().replace(f"{sample.name}_0.mcap", f"{bag.name}_0.mcap")
        (bag / "metadata.yaml").write_text(text)
    return bag


def timed(bag: Path) -> tuple[str, float]:
    start = time.process_time()
    outcome = consume(bag)
    return outcome, time.process_time() - start


def check(outcome: str, elapsed: float, name: str) -> None:
    assert outcome.startswith(("ok ", "BagError ")), (name, outcome)
    if outcome.startswith("BagError"):
        assert len(outcome) > len("BagError ") + 10, (name, outcome)  # a message, not an empty error
        assert len(outcome) < 2000, (name, outcome[:300])  # a hostile value is not echoed whole
    assert elapsed < CASE_CPU_SECONDS, (name, elapsed)


@pytest.fixture(scope="module")
def short(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Per sample bag, its first 2 s or so: the complete chunks of its first fifth, finalized."""
    root = tmp_path_factory.mktemp("short")
    out = {}
    for name in ("passive", "active"):
        mcap = next((SAMPLES / name).glob("*.mcap")).read_bytes()
        cut = root / f"{name}_cut"
        cut.mkdir()
        (cut / f"{name}_cut_0.mcap").write_bytes(mcap[: len(mcap) // 5])
        shutil.copy(SAMPLES / name / "params.yaml", cut / "params.yaml")
        out[name] = root / name
        repair_bag(cut, out[name])
    return out


@pytest.mark.parametrize("sample_name", ["passive", "active"])
def test_mutated_mcap_files_end_in_success_or_a_bag_error(tmp_path: Path, sample_name: str,
                                                          short: dict[str, Path]) -> None:
    sample = short[sample_name]
    rng = random.Random(f"{SEED}-{sample_name}")
    data = next(sample.glob("*.mcap")).read_bytes()
    outcomes: Counter[str] = Counter()
    worst = 0.0
    for i, (name, mutated) in enumerate(mcap_mutations(data, rng)):
        bag = write_case(tmp_path, sample, f"c{i}_{name}", mutated, keep_metadata=i % 2 == 0)
        outcome, elapsed = timed(bag)
        check(outcome, elapsed, name)
        outcomes[outcome.split(" ", 1)[0]] += 1
        worst = max(worst, elapsed)
        shutil.rmtree(bag)
    print(f"{sample_name}: {sum(outcomes.values())} cases, {dict(outcomes)}, slowest {worst:.2f} s of CPU")
    assert outcomes["ok"] > 0 and outcomes["BagError"] > 0  # the cases both survive and refuse


HOSTILE_METADATA = {
    "python_object_tag": "rosbag2_bagfile_information: !!python/object/apply:os.system ['touch {marker}']\n",
    "python_name_tag": "rosbag2_bagfile_information:\n  version: !!python/name:os.system\n",
    "garbage_bytes": "\x00\x01\x02\xff garbage: [unclosed\n",
    "not_a_map": "- just\n- a list\n",
    "deep_nesting": "rosbag2_bagfile_information: " + "[" * 100_000 + "]" * 100_000 + "\n",
    "billion_laughs": "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
        for p, c in zip("abcdefgh", "bcdefghi", strict=True))
        + "rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: *i\n",
    "huge_integer": "rosbag2_bagfile_information:\n  version: " + "9" * 5000 + "\n",
}


def edited_metadata(sample: Path, bag_name: str, old: str, new: str) -> str:
    text = (sample / "metadata.yaml").read_text().replace(f"{sample.name}_0.mcap", f"{bag_name}_0.mcap")
    assert old in text
    return text.replace(old, new)


def test_hostile_metadata_is_refused_clearly(tmp_path: Path) -> None:
    sample = SAMPLES / "passive"
    marker = tmp_path / "PWNED"
    outside = tmp_path / "outside.mcap"
    shutil.copy(next(sample.glob("*.mcap")), outside)
    cases = {name: text.replace("{marker}", str(marker)) for name, text in HOSTILE_METADATA.items()}
    cases["oversized"] = "# " + "x" * (17 * 1024 * 1024) + "\n"
    name = "hm"
    cases["absolute_path"] = edited_metadata(sample, name, f"- {name}_0.mcap", f"- {outside}")
    cases["dotdot_path"] = edited_metadata(sample, name, f"- {name}_0.mcap", "- ../outside.mcap")
    cases["nested_dotdot_path"] = edited_metadata(sample, name, f"- {name}_0.mcap", "- sub/../../outside.mcap")
    cases["nul_in_path"] = edited_metadata(sample, name, f"- {name}_0.mcap", '- "a\\0b.mcap"')
    cases["symlink_out"] = edited_metadata(sample, name, f"- {name}_0.mcap", "- link.mcap")
    cases["huge_counts"] = edited_metadata(sample, name, "message_count: ", "message_count: 1000000000000000000000")
    for case, text in cases.items():
        root = tmp_path / case
        root.mkdir()
        bag = write_case(root, sample, name, metadata=text)
        (bag / "link.mcap").symlink_to(outside)
        outcome, elapsed = timed(bag)
        check(outcome, elapsed, case)
        if case != "huge_counts":
            assert outcome.startswith("BagError"), (case, outcome)
    assert not marker.exists()  # no tag ran code


def test_without_metadata_a_symlink_out_of_the_bag_is_refused(tmp_path: Path) -> None:
    outside = tmp_path / "outside.mcap"
    shutil.copy(next((SAMPLES / "active").glob("*.mcap")), outside)
    bag = tmp_path / "b"
    bag.mkdir()
    (bag / "b_0.mcap").symlink_to(outside)
    assert consume(bag).startswith("BagError") and "leads outside the bag directory" in consume(bag)


def test_inflated_lengths_read_within_a_capped_address_space(tmp_path: Path, short: dict[str, Path]) -> None:
    sample = short["active"]
    data = next(sample.glob("*.mcap")).read_bytes()
    rng = random.Random(SEED)
    worst = [c for c in mcap_mutations(data, rng) if c[0].startswith(("record_length", "chunk_"))]
    assert len(worst) >= 20
    seen = Counter()
    for i, (name, mutated) in enumerate(worst[::4]):
        bag = write_case(tmp_path, sample, f"m{i}", mutated, keep_metadata=False)
        done = subprocess.run([sys.executable, str(HERE / "bag_consumer.py"), str(bag), str(ADDRESS_SPACE)],
                              capture_output=True, text=True, timeout=60, check=False)
        assert done.returncode == 0, (name, done.stdout, done.stderr[-2000:])
        assert done.stdout.startswith(("ok ", "BagError ")), (name, done.stdout, done.stderr[-2000:])
        seen[done.stdout.split(" ", 1)[0]] += 1
    print(f"under RLIMIT_AS {ADDRESS_SPACE >> 20} MiB: {dict(seen)}")
