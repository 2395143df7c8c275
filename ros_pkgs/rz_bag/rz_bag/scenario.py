"""The scenario a bag was recorded with: ``params.yaml`` beside the storage files and inside each.

A drive can only be analysed with the parameters it ran with, so they travel with the bag
from the first byte. Given a scenario (the ``ros__parameters`` file the nodes read), the
:class:`~rz_bag.writer.BagWriter` writes it, before any message:

* as ``<bag>/params.yaml``, before the first storage file is created;
* in every MCAP file, right after the header and the ``rosbag2`` record: an attachment
  :data:`SCENARIO_FILENAME` (media type ``application/yaml``) and a metadata record
  :data:`SCENARIO_METADATA` with ``attachment``, ``sha256`` (of the attachment) and
  ``code_version`` (:func:`code_version` of the recording).

Both are top-level records written at open, so :func:`embedded_scenario` recovers them from a
file cut short by a killed recorder. :func:`find_scenario` looks in the bag directory first,
then in the storage files in order. rosbag2 ignores the attachment and the extra file.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

from mcap.records import Attachment, Metadata

from rz_bag.errors import BagError, BagReadError
from rz_bag.storage import BoundedFile, top_level_records

if TYPE_CHECKING:
    from collections.abc import Iterable

    from rz_bag.reader import BagContents

__all__ = [
    "MAX_SCENARIO_BYTES",
    "SCENARIO_FILENAME",
    "SCENARIO_MEDIA_TYPE",
    "SCENARIO_METADATA",
    "BagScenario",
    "bag_scenario",
    "code_version",
    "embedded_scenario",
    "find_scenario",
    "read_scenario_file",
    "scenario_metadata",
]

SCENARIO_FILENAME = "params.yaml"
SCENARIO_MEDIA_TYPE = "application/yaml"
SCENARIO_METADATA = "rz_scenario"
#: Largest scenario written or read (a parameter file is a few kB).
MAX_SCENARIO_BYTES = 1 << 20


class BagScenario(NamedTuple):
    """A bag's scenario and where it was found.

    Attributes:
        text: The ``ros__parameters`` file, as recorded.
        source: ``<bag>/params.yaml``, or the MCAP file that carries it.
        embedded: True if it came from an MCAP attachment (the directory copy was missing).
        code_version: The recording's :func:`code_version` ("" if not recorded).
    """

    text: str
    source: Path
    embedded: bool
    code_version: str


def code_version() -> str:
    """``rz-suite <version>``, plus ``git <commit>[-dirty]`` when the code runs from a git work tree."""
    try:
        release = f"rz-suite {version('rz-suite')}"
    except PackageNotFoundError:
        release = "rz-suite (not installed)"
    here = Path(__file__).resolve().parent
    env = {**os.environ, "GIT_OPTIONAL_LOCKS": "0"}  # never take the index lock of the user's checkout
    try:
        tracked = subprocess.run(["git", "-C", str(here), "ls-files", "--error-unmatch", "--", Path(__file__).name],
                                 capture_output=True, timeout=5, env=env, check=False)
        described = subprocess.run(["git", "-C", str(here), "describe", "--always", "--dirty", "--abbrev=12"],
                                   capture_output=True, text=True, timeout=5, env=env, check=False)
    except (OSError, subprocess.SubprocessError):
        return release
    if tracked.returncode or described.returncode or not described.stdout.strip():
        return release
    return f"{release}, git {described.stdout.strip()}"


def scenario_metadata(data: bytes, recorded_by: str) -> dict[str, str]:
    """The :data:`SCENARIO_METADATA` record written beside the attachment ``data``."""
    return {"attachment": SCENARIO_FILENAME, "sha256": hashlib.sha256(data).hexdigest(), "code_version": recorded_by}


def embedded_scenario(file: Path) -> BagScenario | None:
    """The scenario attachment of one MCAP file (finished or cut short), or None if it has none.

    Raises:
        BagReadError: The file cannot be opened.
    """
    try:
        with BoundedFile(file) as stream:
            records = top_level_records(stream, MAX_SCENARIO_BYTES + 4096)
    except OSError as err:
        raise BagReadError(f"cannot read bag file {file}: {err.strerror or err}") from err
    versions = [r.metadata for r in records if isinstance(r, Metadata) and r.name == SCENARIO_METADATA]
    for record in records:
        if isinstance(record, Attachment) and record.name == SCENARIO_FILENAME:
            digest = hashlib.sha256(record.data).hexdigest()
            meta = next((m for m in versions if m.get("sha256") == digest), {})
            try:
                text = record.data.decode("utf-8")
            except UnicodeDecodeError:
                continue
            return BagScenario(text, file, embedded=True, code_version=meta.get("code_version", ""))
    return None


def find_scenario(directory: Path, files: Iterable[Path]) -> BagScenario | None:
    """``<directory>/params.yaml`` if there is one, else the first storage file's attachment.

    A symbolic link in place of ``params.yaml`` is not followed (a bag is untrusted data).

    Raises:
        BagReadError: ``params.yaml`` is larger than :data:`MAX_SCENARIO_BYTES` or not UTF-8,
            or a storage file cannot be opened.
    """
    copy = Path(directory) / SCENARIO_FILENAME
    if copy.is_file() and not copy.is_symlink():
        with copy.open("rb") as f:
            data = f.read(MAX_SCENARIO_BYTES + 1)
        if len(data) > MAX_SCENARIO_BYTES:
            raise BagReadError(f"{copy} is larger than {MAX_SCENARIO_BYTES} bytes; not a parameter file")
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as err:
            raise BagReadError(f"{copy} is not UTF-8 text: {err}") from None
        embedded = next((s for s in map(embedded_scenario, files) if s is not None), None)
        recorded_by = embedded.code_version if embedded is not None and embedded.text == text else ""
        return BagScenario(text, copy, embedded=False, code_version=recorded_by)
    for file in files:
        found = embedded_scenario(file)
        if found is not None:
            return found
    return None


def bag_scenario(contents: BagContents) -> BagScenario | None:
    """:func:`find_scenario` of an opened bag."""
    return find_scenario(contents.directory, contents.files)


def read_scenario_file(path: str) -> str:
    """The text of the parameter file the recorder keeps in the bag (``scenario_file``), read with a bound."""
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_SCENARIO_BYTES + 1)
        if len(data) > MAX_SCENARIO_BYTES:
            raise BagError(f"parameter 'scenario_file': {path} is larger than {MAX_SCENARIO_BYTES} bytes")
        return data.decode("utf-8")
    except OSError as err:
        raise BagError(f"parameter 'scenario_file': cannot read {path}: {err.strerror or err}") from None
    except UnicodeDecodeError as err:
        raise BagError(f"parameter 'scenario_file': {path} is not UTF-8 text: {err}") from None
