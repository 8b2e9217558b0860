"""
Bounded text for everything the node logs or reports: :func:`clip` (ROS-free).

Names, values and reasons in log lines, ``/diagnostics`` and parameter-service responses come
from other processes (joint names of a JointState, a URDF, a parameter value); a message with
eight joint names of 1 MB each must not become an 8 MB log line copied to ``/rosout`` and
``/diagnostics``. Every such text goes through :func:`clip` once before it leaves the node.
"""

from __future__ import annotations

from itertools import islice
from typing import Iterable

__all__ = ['clip', 'clip_items', 'ITEM_CHARS', 'DETAIL_CHARS', 'MAX_ITEMS']

#: characters kept of one name or value
ITEM_CHARS = 200
#: characters kept of one whole detail (a log line's variable part, a diagnostics value)
DETAIL_CHARS = 1000
#: items of a list shown (names in a detail)
MAX_ITEMS = 8


def clip(text: str, limit: int = DETAIL_CHARS) -> str:
    """
    Clip ``text`` to ``limit`` characters.

    ``text`` if it has at most ``limit`` characters, else its first ``limit`` characters
    followed by ``... [N chars]`` stating the total length.
    """
    text = str(text)
    if len(text) <= limit:
        return text
    return f'{text[:limit]}... [{len(text)} chars]'


def clip_items(items: Iterable, total: int | None = None, limit: int = MAX_ITEMS) -> str:
    """
    Format a list of names for a detail.

    A list of names for a detail: the first ``limit`` items, each :func:`clip`-ped to
    :data:`ITEM_CHARS` and quoted (``repr``), and how many there are (``total``, if known).
    """
    shown = [
        repr(clip(x, ITEM_CHARS)) if isinstance(x, str) else clip(repr(x), ITEM_CHARS)
        for x in islice(items, limit)
    ]
    text = '[' + ', '.join(shown)
    if total is not None and total > len(shown):
        return f'{text}, ...] ({total} in all)'
    return text + ']'
