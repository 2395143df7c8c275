"""rosbag2 bags (metadata v9, MCAP storage; sqlite3 and other writers' MCAP through rosbags) in one place.

Module map:

* :mod:`rz_bag.metadata`: pure conversions between typed bag metadata and the rosbag2 v9
  ``metadata.yaml`` layout (also embedded in the MCAP ``rosbag2`` metadata record).
* :mod:`rz_bag.schemas`: message definitions (``ros2msg`` text) and RIHS01 type hashes.
* :mod:`rz_bag.writer`: :class:`~rz_bag.writer.BagWriter`, the chunked MCAP writer.
* :mod:`rz_bag.reader`: :func:`~rz_bag.reader.open_bag`, reading and truncation recovery; which
  files take the fast path and which the general one.
* :mod:`rz_bag.storage`: bounded byte-level access to MCAP files (header, summary, chunks, CRC).
* :mod:`rz_bag.rosbags_reader`: the general path, sqlite3 and other writers' MCAP through rosbags.
* :mod:`rz_bag.endpoints`: rclpy-side conversions (offered QoS, subscription QoS, message classes).
* :mod:`rz_bag.recorder_node`: the ``recorder`` node.
* :mod:`rz_bag.series`, :mod:`rz_bag.columns`: recorded topics as numpy series (bulk CDR decoding).
* :mod:`rz_bag.playback`: the replay schedule; :mod:`rz_bag.player_node`: the ``player`` node.

Only :mod:`rz_bag.endpoints`, :mod:`rz_bag.recorder_node` and :mod:`rz_bag.player_node` import rclpy.
"""

from __future__ import annotations

from rz_bag._version import __version__

__all__ = ["__version__"]
