"""Section "Startup": warm cache, cold cache, read-only install."""

from __future__ import annotations

import os
from pathlib import Path
import shutil
import subprocess
import tempfile

from . import ROOT
from .report import Report
from .report import table
from .timing import run_worker


def _startup_row(label: str, wall: float, info: dict) -> list:
    """Return a row of the startup table from a ``startup`` worker's answer."""
    return [
        label,
        f'{wall:.3f}',
        f"{info['import']:.3f}",
        f"{info['model']:.3f}",
        f"{info['warmup']:.3f}",
        f"{1e3 * info['first_calls']:.2f}",
        f"{1e3 * info['second_calls']:.3f}",
    ]


def _warm_startup(scope: str) -> tuple[float, dict] | None:
    """Return the median of 3 warm-cache startups with ``warmup(scope)``: (wall, info)."""
    warm = []
    for _ in range(3):
        info, wall, _ = run_worker('startup', args=('--scope', scope))
        if info:
            warm.append((wall, info))
    return sorted(warm, key=lambda x: x[0])[len(warm) // 2] if warm else None


def section_startup(rep: Report):
    rows = []
    # warm cache (the cache this process uses: NUMBA_CACHE_DIR from scripts/ros_env.sh,
    # else the default)
    run_worker('startup', args=('--scope', 'all'))  # make sure the cache is populated
    control = _warm_startup('control')
    if control:
        wall, info = control
        cache = '`' + info['cache_dir'] + '`'
        rows.append(_startup_row(f"warm cache ({cache}), `warmup('control')`", wall, info))
        rep.target('startup to first output (warm cache)', f'{wall:.2f} s', '< 1 s', wall < 1.0)
    else:
        rep.target('startup to first output (warm cache)', 'error', '< 1 s', None)
    every = _warm_startup('all')
    if every:
        rows.append(_startup_row('warm cache, `warmup()` (every kernel)', *every))
    cold_dir = tempfile.mkdtemp(prefix='nb_cold_')
    try:
        info, wall, err = run_worker(
            'startup', {'NUMBA_CACHE_DIR': cold_dir}, args=('--scope', 'all')
        )
        size = sum(f.stat().st_size for f in Path(cold_dir).rglob('*') if f.is_file())
        if info:
            label = f'cold cache (empty NUMBA_CACHE_DIR), `warmup()`; writes {size / 1e6:.1f} MB'
            rows.append(_startup_row(label, wall, info))
        else:
            rows.append(['cold cache', 'error', err[-200:], '', '', '', ''])
    finally:
        shutil.rmtree(cold_dir, ignore_errors=True)
    ro_rows, ro_text = readonly_install()
    rows += ro_rows
    rep.add(
        '## Startup (fresh interpreter: import + Panda model + `warmup` + first calls), seconds',
        '',
        "The node runs `warmup('control')` before it is ready: the kernels of its control path "
        '(`_backend.CONTROL_ENTRIES` and the batch inverse dynamics); every other kernel loads '
        'from the cache at its first call. The read-only rows run the same.',
        '',
    )
    rep.add(
        *table(
            [
                'case',
                'process start -> first output',
                'import',
                'model load',
                'warmup (compile / load cache)',
                'first 3 calls [ms]',
                'next 3 calls [ms]',
            ],
            rows,
        )
    )
    rep.add('', ro_text, '')


def _worker_row(label: str, info: dict | None, wall: float, err: str) -> list:
    """Return the startup row of a worker's answer, or an error row with its last line."""
    if info:
        return _startup_row(label, wall, info)
    last = err.strip().splitlines()[-1][:200] if err.strip() else '?'
    return [label, 'error', last, '', '', '', '']


def _readonly_copy(base: Path) -> tuple[Path, tuple]:
    """
    Copy the package and its configs to ``base/site``, made read-only.

    Return the folder and the command prefix that runs a process without the capabilities
    that let root write there anyway (``setpriv``; empty when not root).
    """
    site = base / 'site'
    shutil.copytree(
        ROOT / 'newton_euler_ros',
        site / 'newton_euler_ros',
        ignore=shutil.ignore_patterns('__pycache__', '*.pyc'),
    )
    shutil.copytree(ROOT / 'config', site / 'config')
    subprocess.run(['chmod', '-R', 'a-w', str(site)], check=True)
    prefix = ()
    if os.geteuid() == 0 and shutil.which('setpriv'):
        caps = '-dac_override,-dac_read_search,-fowner'
        prefix = ('setpriv', f'--inh-caps={caps}', f'--bounding-set={caps}')
    return site, prefix


def _readonly_run(site: Path, home: Path, prefix: tuple) -> tuple:
    """Run a ``startup`` worker on the read-only copy with ``home`` as HOME."""
    env = {'HOME': str(home), 'XDG_CACHE_HOME': str(home / '.cache')}
    info, wall, err = run_worker(
        'startup', env, env_drop=('NUMBA_CACHE_DIR',), python_path=str(site), prefix=prefix
    )
    if info and not info['kernels_file'].startswith(str(site)):
        info, err = None, f"imported {info['kernels_file']}, not the read-only copy"
    return info, wall, err


def _readonly_text(ok: bool, user: list, in_pkg: int, rooted: bool, nocache: str) -> str:
    return (
        'Read-only install (package copied to a folder made read-only with `chmod -R a-w`, '
        'run '
        + ('without CAP_DAC_OVERRIDE so that root cannot write it, ' if rooted else '')
        + 'NUMBA_CACHE_DIR unset, HOME a fresh writable folder): '
        + (
            'works; numba finds `__pycache__` beside `_kernels/` not writable and caches '
            'in the user '
            f"cache folder `~/{user[0] if user else '?'}` ({len(user)} folder(s), "
            f'{in_pkg} cache files '
            f'inside the package); the 2nd run loads from there.'
            if ok
            else 'FAILED, see the table.'
        )
        + nocache
    )


def readonly_install() -> tuple[list, str]:
    """
    Copy the package to a read-only folder and run it with NUMBA_CACHE_DIR unset and a fresh HOME.

    As root, permission bits do not stop writes: the runs drop CAP_DAC_OVERRIDE (setpriv), so the
    read-only folder is really read-only for them.
    """
    base = Path(tempfile.mkdtemp(prefix='ne_ro_'))
    rows = []
    try:
        site, prefix = _readonly_copy(base)
        home = base / 'home'
        home.mkdir()
        ok = True
        for label in (
            'read-only install, 1st run (empty user cache)',
            'read-only install, 2nd run',
        ):
            info, wall, err = _readonly_run(site, home, prefix)
            ok = ok and bool(info)
            rows.append(_worker_row(label, info, wall, err))
        in_pkg = [
            p for p in (site / 'newton_euler_ros').rglob('*') if p.suffix in ('.nbi', '.nbc')
        ]
        user = sorted({str(p.parent.relative_to(home)) for p in home.rglob('*.nbi')})
        # nothing writable at all: read-only install and read-only HOME
        home2 = base / 'home_ro'
        home2.mkdir()
        home2.chmod(0o555)
        info, wall, err = _readonly_run(site, home2, prefix)
        label = 'read-only install and read-only HOME (no cache possible)'
        rows.append(_worker_row(label, info, wall, err))
        nocache = (
            ' With HOME read-only too, numba has no cache location: the JIT still works '
            f"({info['status']})."
            if info
            else ' With HOME read-only too: FAILED, see the table.'
        )
        return rows, _readonly_text(ok, user, len(in_pkg), bool(prefix), nocache)
    except Exception as exc:  # noqa: BLE001
        return rows, f'Read-only install check failed: {type(exc).__name__}: {exc}'
    finally:
        subprocess.run(['chmod', '-R', 'u+w', str(base)], check=False)
        shutil.rmtree(base, ignore_errors=True)
