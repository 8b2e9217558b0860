"""
Fill the compiled kernels' disk cache: ``python -m newton_euler_ros.warm_cache [all|control]``.

The node starts this as a child process at low priority when the cache is cold
(:class:`newton_euler_ros.node.backend_switch.BackendSwitch`), and serves on the plain path
meanwhile. Exit status 0: the scope's kernels are in the cache
(:func:`newton_euler_ros._backend.cache_ready`); 1: no compiled path or no writable cache
folder (the reason on stderr's last line, nothing compiled); 2: a bad scope.
"""

from __future__ import annotations

import os
import sys

from . import _backend

#: the child's niceness: the control path of the node that started it comes first
NICENESS = 19


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    scope = args[0] if args else 'all'
    if scope not in _backend.SCOPES:
        print(f"warm_cache: scope: expected 'all' or 'control', got {scope[:40]!r}",
              file=sys.stderr)
        return 2
    os.nice(NICENESS)
    if _backend.cache_dir() is None:  # a compile here could not be shared: none
        why = _backend.unavailable() or (
            'no writable cache folder for the compiled kernels (set NUMBA_CACHE_DIR to a '
            'writable folder)'
        )
        print(f'warm_cache: {why}', file=sys.stderr)
        return 1
    _backend.warmup(scope)
    if _backend.cache_ready(scope):
        return 0
    print(f'warm_cache: not cached: dynamics {_backend.jit_status()}', file=sys.stderr)
    return 1


if __name__ == '__main__':
    sys.exit(main())
