"""
Reading damaged rosbag2 files: every failure of ``rosbags`` as a :class:`SourceError`.

A truncated sqlite3 file, corrupt mcap bytes or a CDR message of the wrong size raise many
types inside ``rosbags`` (``sqlite3.DatabaseError``, ``OverflowError``, ``struct.error``,
``SerdeError``...); the reader turns each into one error naming the bag and the first line
of the cause (160 characters: the text comes from the file).
"""

from __future__ import annotations

__all__ = ['bag_messages', 'corrupt_bag', 'decode', 'SourceError']


class SourceError(ValueError):
    """Unreadable identification data; the message names the file, column, row or topic."""


def corrupt_bag(where: str, exc: Exception) -> SourceError:
    lines = str(exc).splitlines()
    detail = f'{type(exc).__name__}: {lines[0][:160]}' if lines else type(exc).__name__
    return SourceError(f'{where}: corrupt or truncated rosbag2 ({detail})')


def decode(store, raw, msgtype: str, where: str):
    """Deserialize one CDR message; corrupt bytes raise :class:`SourceError` naming the bag."""
    try:
        return store.deserialize_cdr(raw, msgtype)
    except Exception as exc:  # rosbags: SerdeError, OverflowError, struct.error, IndexError...
        raise corrupt_bag(where, exc) from None


def bag_messages(reader, connections, where: str, **kwargs):
    """``reader.messages(...)``; a truncated or corrupt file raises :class:`SourceError`."""
    messages = reader.messages(connections, **kwargs)
    while True:
        try:
            message = next(messages)
        except StopIteration:
            return
        except Exception as exc:  # sqlite3.DatabaseError, mcap's OverflowError, rosbags' errors
            raise corrupt_bag(where, exc) from None
        yield message
