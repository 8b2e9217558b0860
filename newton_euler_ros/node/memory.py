"""
Giving freed memory back to the operating system after a huge input message.

A JointState with 10^5 names or a JointTrajectory with 10^5 points becomes 10^5 Python
objects and a payload buffer of tens of MB in the middleware; once it is processed and freed,
glibc keeps most of those pages in the process (a bare rclpy subscriber stays 21 MB larger
after one such reference, 65 MB after ten). :func:`release_free_memory` (``malloc_trim``)
returns them; the node calls it on its diagnostics timer after a large message, not per
message.
"""

from __future__ import annotations

import ctypes
import ctypes.util

__all__ = ['LARGE_MESSAGE', 'large', 'release_free_memory']

#: a message with more elements (names, points, values, characters / 100) than this is large
LARGE_MESSAGE = 10_000

_LIBC: list = []


def large(*sizes: int) -> bool:
    """Tell whether one of the element counts ``sizes`` exceeds :data:`LARGE_MESSAGE`."""
    return max(sizes, default=0) > LARGE_MESSAGE


def release_free_memory() -> bool:
    """``malloc_trim(0)``: free heap pages back to the OS (glibc only; else a no-op, False)."""
    if not _LIBC:
        name = ctypes.util.find_library('c')
        try:
            libc = ctypes.CDLL(name) if name else None
            _LIBC.append(libc if libc is not None and hasattr(libc, 'malloc_trim') else None)
        except OSError:
            _LIBC.append(None)
    libc = _LIBC[0]
    if libc is None:
        return False
    libc.malloc_trim(0)
    return True
