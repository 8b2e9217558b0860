"""Section "JIT cost": compile time, cache and install size."""

from __future__ import annotations

import os
from pathlib import Path

from .report import Report
from .report import shown_path


def du(path: Path) -> int:
    return sum(f.stat().st_size for f in path.rglob('*') if f.is_file() and not f.is_symlink())


def section_jit_cost(rep: Report):
    import llvmlite
    import numba

    nb = Path(numba.__file__).parent
    ll = Path(llvmlite.__file__).parent
    cache = os.environ.get('NUMBA_CACHE_DIR')
    csize = du(Path(cache)) if cache and Path(cache).is_dir() else None
    rep.add(
        '## What the JIT costs',
        '',
        f'- install size: numba {numba.__version__} {du(nb) / 1e6:.0f} MB + llvmlite '
        f'{llvmlite.__version__} '
        f'{du(ll) / 1e6:.0f} MB (site-packages)',
        (
            f'- on-disk cache: {csize / 1e6:.1f} MB in `{shown_path(cache)}` (every kernel '
            "version compiled into it so far; one version's size: the 'cold cache' row above)"
            if csize is not None
            else '- on-disk cache: numba default (`__pycache__` beside `_kernels/`, else '
                 '`~/.cache/numba`)'
        ),
        "- first-compile time: the 'cold cache' row above (once per machine and kernel version; "
        'the cache is '
        'invalidated when a kernel file changes)',
        '',
    )
