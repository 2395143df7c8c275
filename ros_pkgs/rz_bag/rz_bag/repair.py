"""Rewrite what survives of a damaged bag (killed recorder, full disk) as a valid, finalized bag.

:func:`repair_bag` reads every file of the source with :func:`rz_bag.reader.open_bag`
(every complete chunk of a truncated file; a chunk of a finished file that fails its CRC or
does not decompress is left out and reported), writes every message, in log-time order, into a
new bag with :class:`rz_bag.writer.BagWriter`, and so gets a fresh ``metadata.yaml`` whose
counts are those of its MCAP file. Topics keep their type, offered QoS and type hash.

Output paths come only from the chosen output directory: the new storage file is
``<output>/<output name>_0.mcap``, whatever the source's metadata says. The scenario (the
parameters the nodes ran with, :mod:`rz_bag.scenario`) is kept: from the source's
``params.yaml``, else from the attachment its MCAP files carry (a killed recorder wrote it
first), into the new bag's ``params.yaml`` and its MCAP, with the recording's code version.
MCAP sequence numbers are renumbered per channel from 0.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

from rz_bag.errors import BagError, BagWriteError
from rz_bag.reader import DamagedChunk, Truncation, open_bag
from rz_bag.scenario import bag_scenario
from rz_bag.writer import DEFAULT_CHUNK_SIZE, BagWriter

if TYPE_CHECKING:
    import os

__all__ = ["RepairReport", "default_output", "repair_bag"]


class RepairReport(NamedTuple):
    """What a repair did.

    Attributes:
        source: The damaged bag.
        output: The new bag directory.
        messages: Messages written to the new bag.
        topics: Messages per topic.
        truncations: What was found damaged in the source (empty if it was intact).
        damaged_chunks: Chunks of finished files left out (CRC mismatch, not decompressible).
        scenario: Where the scenario kept in the new bag came from (None: the source has none).
    """

    source: Path
    output: Path
    messages: int
    topics: dict[str, int]
    truncations: tuple[Truncation, ...]
    damaged_chunks: tuple[DamagedChunk, ...] = ()
    scenario: Path | None = None


def default_output(source: str | os.PathLike[str]) -> Path:
    """``<source>_repaired`` next to the source bag (for a ``.mcap`` file: next to its directory)."""
    path = Path(source)
    directory = path.parent if path.is_file() else path
    return directory.parent / f"{directory.resolve().name}_repaired"


def repair_bag(source: str | os.PathLike[str], output: str | os.PathLike[str] | None = None,
               *, chunk_size: int | None = None) -> RepairReport:
    """Rewrite the readable part of ``source`` into the new bag ``output``.

    Args:
        source: A bag directory or one ``.mcap`` file.
        output: New bag directory (must not exist or be empty); default :func:`default_output`.
        chunk_size: Chunk size of the new bag; default the writer's.

    Raises:
        BagReadError: The source cannot be read at all (see :func:`rz_bag.reader.open_bag`).
        BagWriteError: The output exists and is not empty, is the source, or cannot be written.
    """
    contents = open_bag(source)
    target = Path(output) if output is not None else default_output(source)
    if target.resolve() == contents.directory.resolve():
        raise BagWriteError(f"output {target} is the source bag; choose a new output directory")
    scenario = bag_scenario(contents)
    counts: dict[str, int] = {}
    damaged: list[DamagedChunk] = []
    with BagWriter(target, chunk_size=DEFAULT_CHUNK_SIZE if chunk_size is None else chunk_size,
                   scenario=None if scenario is None else scenario.text,
                   code_version="" if scenario is None else scenario.code_version) as writer:
        channels = {}
        for topic in contents.info.topics:
            try:
                channels[topic.name] = writer.add_topic(topic)
            except BagError as err:
                raise BagWriteError(f"cannot repair {source}: {err}") from err
        for message in contents.messages(damaged=damaged):
            channel = channels.get(message.topic)
            if channel is None:  # a channel the metadata did not list
                continue
            writer.write(channel, message.log_time_ns, message.data)
            counts[message.topic] = counts.get(message.topic, 0) + 1
    return RepairReport(Path(source), target, sum(counts.values()), counts, contents.truncations, tuple(damaged),
                        None if scenario is None else scenario.source)
