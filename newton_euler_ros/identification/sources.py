"""
Identification data read in chunks: CSV files and rosbag2 recordings (ROS-free).

Every source yields :class:`SampleChunk` objects of at most ``chunk_size`` samples in time
order, so a recording of any length is read with bounded memory.

* CSV (:func:`csv_chunks`): the trajectory format of ``newton_euler torques``
  (:mod:`newton_euler_ros.trajectory_io`: ``t``, ``q_<joint>``, optional ``qd_<joint>``,
  ``qdd_<joint>``) plus the measured ``effort_<joint>`` of every joint. ``qd``/``qdd``
  columns are all-or-none per kind; missing ones are ``None`` in the chunks (data
  preparation differentiates them).
* rosbag2 (:func:`bag_chunks`): a bag folder, ``.mcap`` or ``.db3`` file read with the
  pure-Python ``rosbags`` package, ``sensor_msgs/JointState`` on one topic. Names are mapped
  like the node maps them (:class:`~newton_euler_ros.joint_states.JointStateMerger`: partial
  and reordered messages merged, names of other joints ignored, invalid messages rejected
  with the node's reasons); the effort of each joint comes from the last accepted message
  naming it (a message without effort is rejected as ``joint_states.no_effort``). One
  sample per header stamp: the merged state once every message with that stamp is in
  (unstamped messages use the bag's receive time). ``qd`` is the messages' velocity when
  every accepted message of a chunk had one, else ``None``; ``qdd`` is always ``None``
  (JointState carries no acceleration).

The result of a bag equals the result of the same samples written as CSV
(:func:`write_samples_csv`).

:mod:`.samples` holds the chunks and their windows, :mod:`.csv_source` and :mod:`.bag_source`
the two readers; their names are re-exported here.
"""

from __future__ import annotations

from pathlib import Path

from .bag_errors import SourceError
from .bag_source import bag_chunks
from .bag_source import bag_time_span
from .bag_source import BagStats
from .bag_source import DEFAULT_TOPIC
from .bag_source import EffortMerger  # noqa: F401 (re-exported)
from .bag_source import typestore  # noqa: F401 (re-exported)
from .bag_source import write_joint_state_bag
from .csv_source import check_time_increases  # noqa: F401 (re-exported)
from .csv_source import columns_of  # noqa: F401 (re-exported)
from .csv_source import csv_chunks
from .csv_source import csv_columns  # noqa: F401 (re-exported)
from .csv_source import csv_time_span
from .csv_source import data_lines  # noqa: F401 (re-exported)
from .csv_source import MAX_LINE_CHARS  # noqa: F401 (re-exported)
from .csv_source import parse_rows  # noqa: F401 (re-exported)
from .csv_source import write_samples_csv
from .samples import DEFAULT_CHUNK
from .samples import join_chunks  # noqa: F401 (re-exported)
from .samples import SampleChunk
from .samples import windows

__all__ = [
    'SampleChunk',
    'SourceError',
    'DEFAULT_TOPIC',
    'DEFAULT_CHUNK',
    'csv_chunks',
    'bag_chunks',
    'data_chunks',
    'is_bag',
    'write_samples_csv',
    'write_joint_state_bag',
    'BagStats',
    'time_span',
    'windows',
]


def is_bag(path) -> bool:
    """
    Tell whether ``path`` is a bag.

    A rosbag2 folder (with ``metadata.yaml``) or a ``.mcap``/``.db3`` file.
    """
    p = Path(path)
    return (p.is_dir() and (p / 'metadata.yaml').is_file()) or p.suffix in ('.mcap', '.db3')


def data_chunks(path, joint_names, *, topic=DEFAULT_TOPIC, chunk_size=DEFAULT_CHUNK, stats=None):
    """Chunks of a CSV file or a rosbag2 recording (:func:`is_bag`), see the module docstring."""
    if is_bag(path):
        return bag_chunks(path, joint_names, topic=topic, chunk_size=chunk_size, stats=stats)
    return csv_chunks(path, joint_names, chunk_size=chunk_size)


def time_span(path, joint_names, *, topic: str = DEFAULT_TOPIC) -> tuple[float, float]:
    """
    ``(first, last)`` sample time of a CSV file or a bag, without reading all of it.

    For a bag: the stamps of the first message and of the last message on ``topic``.
    """
    if not is_bag(path):
        return csv_time_span(path, joint_names)
    return bag_time_span(path, topic)
