"""
The node's bounded text: :mod:`newton_euler_ros.bounded_text`, under its old name.

The clipping rules live below the node (the joint-state merger, which identification shares,
clips its details too); this module keeps ``newton_euler_ros.node.report`` importable.
"""

from ..bounded_text import clip
from ..bounded_text import clip_items
from ..bounded_text import DETAIL_CHARS
from ..bounded_text import ITEM_CHARS
from ..bounded_text import MAX_ITEMS

__all__ = ['clip', 'clip_items', 'ITEM_CHARS', 'DETAIL_CHARS', 'MAX_ITEMS']
