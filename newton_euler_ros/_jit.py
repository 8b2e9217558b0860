"""
The compiled path's machinery: a second copy of the kernel package, every function ``njit``-ed.

:func:`compile_package` executes the files of :mod:`newton_euler_ros._kernels` again as the
package :data:`COMPILED_PACKAGE`, compiles the helpers lazily and each entry point with its
stated signature at its first use, and keys numba's on-disk cache on every kernel file
(:func:`kernel_stamp`). :mod:`newton_euler_ros._backend` decides when (and whether) this runs.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import inspect
import os
import sys
import threading

from . import _kernels

#: what numba's BLAS probe imports (``numba.np.linalg.ensure_blas``); ``import numba`` itself
#: imports only the top-level ``scipy`` package (a version check, a few ms)
BLAS_PROBE = 'scipy.linalg'


@contextlib.contextmanager
def scipy_hidden():
    """
    Keep numba from importing scipy.linalg while it sets itself up (the kernels never use it).

    numba's first compile or cache load imports its numpy support, whose BLAS probe
    (``numba.np.arraymath._HAVE_BLAS``) imports ``scipy.linalg``: 0.25 s of a node start
    of about 1 s, and ~30 MB, for a flag that only picks how numba-compiled ``np.correlate``
    and ``np.convolve`` multiply (with its own loop instead of BLAS, same results). Nothing
    else changes: numba-compiled ``np.dot`` or ``np.linalg`` in the same process import
    scipy when they are compiled, and a process that imported scipy before is left alone.
    """
    if BLAS_PROBE in sys.modules:
        yield
        return
    sys.modules[BLAS_PROBE] = None  # "import scipy.linalg..." raises ImportError meanwhile
    try:
        yield
    finally:
        if BLAS_PROBE in sys.modules and sys.modules[BLAS_PROBE] is None:
            del sys.modules[BLAS_PROBE]


#: the compiled copy of the kernel package (numba's on-disk cache re-imports it by name)
COMPILED_PACKAGE = 'newton_euler_ros._kernels_compiled'
#: numba types of the type names of :mod:`newton_euler_ros._kernels.signature`
TYPE_NAMES = {
    'pack': ('Array', 2, 'C', True),
    'vec': ('Array', 1, 'A', True),
    'mat': ('Array', 2, 'A', True),
    'out': ('Array', 1, 'C', False),
    'out2': ('Array', 2, 'C', False),
}


def compile_package(numba, stamp: bytes | None):
    """
    Load a second copy of the kernel package and ``njit`` every function it defines.

    The helpers (every kernel that is not an entry point) are compiled lazily by numba at the
    first call of a kernel that uses them (those marked with
    :func:`~newton_euler_ros._kernels.signature.inline` into their callers); the entry points
    (those marked with :func:`~newton_euler_ros._kernels.signature.entry`) with their signature
    at their first use (:func:`_install_entries`). With a ``stamp`` (:func:`kernel_stamp`),
    numba's on-disk cache of every kernel is keyed on all the kernel files: numba itself checks
    only the file that defines a function, and a compiled kernel contains the code of the
    kernels it calls. ``stamp`` ``None``: compiled in memory only.
    """
    mod = _copy_package()
    helpers, entries = {}, {}
    for module in mod.MODULES:
        for name, fn in vars(module).items():
            if inspect.isfunction(fn) and fn.__module__ == module.__name__:
                target = entries if hasattr(fn, 'entry_signature') else helpers
                target.setdefault(f'{module.__name__.rpartition(".")[2]}.{fn.__name__}', fn)
    compiled_helpers = {}
    for key, fn in helpers.items():
        dispatcher = _njit(numba, fn, stamp)
        _rebind(mod, fn, dispatcher)
        compiled_helpers[key] = dispatcher
    mod.KERNELS = compiled_helpers  # the helpers' dispatchers by "module.name" (tests)
    signatures = {
        fn.__name__: (fn, _signature(numba.types, fn.entry_signature)) for fn in entries.values()
    }
    _install_entries(numba, mod, signatures, stamp)
    mod.CACHED = stamp is not None
    return mod


def _copy_package():
    """Execute the kernel package's files again as the package :data:`COMPILED_PACKAGE`."""
    inside = COMPILED_PACKAGE + '.'
    for name in [m for m in sys.modules if m == COMPILED_PACKAGE or m.startswith(inside)]:
        del sys.modules[name]
    folder = os.path.dirname(_kernels.__file__)
    spec = importlib.util.spec_from_file_location(
        COMPILED_PACKAGE, _kernels.__file__, submodule_search_locations=[folder]
    )
    mod = importlib.util.module_from_spec(spec)
    sys.modules[COMPILED_PACKAGE] = mod
    spec.loader.exec_module(mod)  # its modules import each other as COMPILED_PACKAGE.<module>
    return mod


def kernel_stamp(folder: str | None = None) -> bytes:
    """SHA-256 of every file of the kernel package (names and contents), sorted by name."""
    folder = folder or os.path.dirname(_kernels.__file__)
    digest = hashlib.sha256()
    for name in sorted(f for f in os.listdir(folder) if f.endswith('.py')):
        with open(os.path.join(folder, name), 'rb') as f:
            digest.update(name.encode() + b'\0' + f.read() + b'\0')
    return digest.digest()


def _njit(numba, fn, stamp, signature=None):
    """
    ``numba.njit`` one kernel (its signature: compiled or loaded now, nothing else later).

    ``stamp``: cache on disk, fresh while :func:`kernel_stamp` is ``stamp`` (``None``: in
    memory only).
    """
    inline = 'always' if getattr(fn, 'inline', False) else 'never'  # signature.inline
    dispatcher = numba.njit(fastmath=False, error_model='numpy', inline=inline)(fn)
    if stamp is not None:
        dispatcher._cache = _stamped_cache(numba, fn, stamp)
    if signature is not None:
        dispatcher.compile(signature)
        dispatcher.disable_compile()
    return dispatcher


def _stamped_cache(numba, fn, stamp: bytes):
    """
    Return numba's cache of ``fn`` (``FunctionCache``), its index stamped with ``stamp``.

    numba stamps the index with the defining file's hash and finds a stale index there; with
    the hash of every kernel file, a change in any of them makes every kernel's cache stale.
    """
    from numba.core.caching import FunctionCache

    cache = FunctionCache(fn)  # RuntimeError 'cannot cache ...': no writable location
    index = getattr(cache, '_cache_file', None)
    if getattr(index, '_source_stamp', None) is None:
        raise RuntimeError(f'cannot cache: numba {numba.__version__} has no index stamp')
    index._source_stamp = stamp
    return cache


def _signature(types, text: str):
    """Return the numba signature of an entry's ``'result(argument, ...)'`` text."""
    result, _, arguments = text.partition(')(') if text.startswith('(') else text.partition('(')
    names = [a.strip() for a in arguments.rstrip(')').split(',')]
    result = result.lstrip('(')
    if ',' in result:
        returned = types.Tuple(tuple(_type(types, r.strip()) for r in result.split(',')))
    else:
        returned = _type(types, result.strip())
    return returned(*[_type(types, a) for a in names])


def _type(types, name: str):
    """Return the numba type of a type name of :mod:`newton_euler_ros._kernels.signature`."""
    if name in TYPE_NAMES:
        _, ndim, layout, readonly = TYPE_NAMES[name]
        return types.Array(types.float64, ndim, layout, readonly=readonly)
    simple = {
        'bytes': types.Bytes(types.uint8, 1, 'C', readonly=True),
        'counts': types.Array(types.int64, 1, 'C'),
        'int': types.intp,
        'float': types.float64,
        'bool': types.boolean,
    }
    return simple[name]


def _rebind(mod, fn, compiled) -> None:
    """Put ``compiled`` wherever the compiled copy binds ``fn`` (its modules and itself)."""
    for module in (mod, *mod.MODULES):
        names = [name for name, value in vars(module).items() if value is fn]
        for name in names:
            setattr(module, name, compiled)


def _install_entries(numba, mod, entries: dict, stamp) -> None:
    """
    Compile each entry point of ``entries`` (name: (function, signature)) at its first use.

    An entry leaves the package's namespace; the package's ``__getattr__`` compiles it (from
    the cache: about 10 ms an entry, measured) at the first ``mod.<entry>``, the entries it
    calls first (its code resolves them as compiled globals), and puts the dispatcher in its
    place. So a process loads only the entries it uses: :func:`warmup` loads them all,
    ``warmup('control')`` those of the node's control path (:data:`CONTROL_ENTRIES`).
    """
    pending = dict(entries)
    for name in pending:
        mod.__dict__.pop(name, None)
    lock = threading.RLock()

    def load(name: str):
        with lock, scipy_hidden():
            if name in mod.__dict__:  # loaded by another thread meanwhile
                return mod.__dict__[name]
            if name not in pending:
                raise AttributeError(f'module {mod.__name__!r} has no attribute {name!r}')
            fn, sig = pending[name]
            for callee in _entries_called(fn, pending):
                load(callee)
            dispatcher = _njit(numba, fn, stamp, sig)
            _rebind(mod, fn, dispatcher)
            mod.__dict__[name] = dispatcher
            del pending[name]
            return dispatcher

    mod.__getattr__ = load  # PEP 562: called for names not in the module's dict
    mod.PENDING_ENTRIES = pending  # what is not loaded yet (tests)
    mod.ENTRIES = tuple(entries)


def _entries_called(fn, pending: dict) -> list[str]:
    """Return the pending entries ``fn`` calls, directly or through compiled helpers."""
    found, seen, todo = [], set(), [fn]
    while todo:
        caller = todo.pop()
        for name in caller.__code__.co_names:
            value = caller.__globals__.get(name)
            if id(value) in seen:
                continue
            seen.add(id(value))
            if name in pending and pending[name][0] is value:
                found.append(name)
                todo.append(value)
            helper = getattr(value, 'py_func', None)
            if helper is not None:
                todo.append(helper)
    return [name for name in found if pending[name][0] is not fn]
