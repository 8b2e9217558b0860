"""
The single-state fast paths of the dynamics functions, generated from one table.

A dynamics function first tries one compiled entry point (:mod:`newton_euler_ros._kernels.entries`)
on float64 arrays, or on lists or tuples packed into bytes, and falls back to its general path
(the checks that name the argument and the joint) when the entry refuses them. The fast path
is written out in each function, not called as a helper: a helper call doubles the wrapper's
cost (0.3 -> 0.6 us, measured with make bench), and ``G(q)`` is held to 2x Pinocchio's 0.7 us.
So :func:`fast_path` writes it from :data:`FAST_PATHS` (one row a function) and one template
(:func:`_source`), and compiles it with ``exec``, as ``collections.namedtuple`` and
``dataclasses`` make their methods.

The entry is called through numba's compiled function of its one signature
(:func:`direct_entry`), without numba's type dispatch: 0.25-0.5 us less a call (measured on
the Panda and the Allegro finger, loaded 2-core machine). The fast path therefore admits only
what that signature takes: exact ``numpy.ndarray`` of dtype float64 and one dimension (any
strides), ``bytes`` packed by the model's packers, the model's own read-only pack.
"""

from __future__ import annotations

import functools
import inspect
import math
import typing

import numpy as np

from . import _backend
from .kernel_inputs import as_floats
from .kernel_inputs import FRICTION_ID_ROW
from .kernel_inputs import FRICTION_NO_GRAVITY_ROW
from .kernel_inputs import ID_ROW
from .kernel_inputs import NO_GRAVITY_ROW
from .kernel_inputs import NOT_NUMBERS
from .kernel_inputs import SEQUENCES


class FastPath(typing.NamedTuple):
    """One row of :data:`FAST_PATHS`: how a function's fast path calls its entry point."""

    #: the entry point on arrays, and on the packed lists or tuples (None: lists are
    #: converted to arrays first, for a function the node calls with lists and whose packed
    #: entry would be one more kernel to load)
    entry: str
    packed: str | None
    #: the state arguments (each ``(n,)``), in the entry's order
    arrays: tuple
    #: what the entry writes: ``'vector'`` (n), ``'square'`` (n×n), or ``'scalar'`` (it
    #: returns a float, NaN when it refuses the inputs)
    result: str
    #: the entry's argument before the state (an expression of the function's parameters)
    lead: str = ''
    #: the fast path's condition on the other parameters
    guard: str = ''


#: the ``ext`` row of the model pack for ``inverse_dynamics``'s ``gravity`` and ``friction``
#: (``kernel_inputs.id_row`` written out)
ROW = (
    '(FRICTION_ID_ROW if gravity else FRICTION_NO_GRAVITY_ROW) if friction '
    'else (ID_ROW if gravity else NO_GRAVITY_ROW)'
)
#: one row a dynamics function of :mod:`newton_euler_ros.joint_space`
FAST_PATHS = {
    'inverse_dynamics': FastPath(
        'rnea_entry', 'rnea_packed_entry', ('q', 'qd', 'qdd'), 'vector', ROW,
        'contact is None and base is None',
    ),
    'gravity_torques': FastPath('gravity_entry', None, ('q',), 'vector'),
    'velocity_torques': FastPath(
        'velocity_entry', 'velocity_packed_entry', ('q', 'qd'), 'vector'
    ),
    'mass_matrix': FastPath('crba_entry', None, ('q',), 'square'),
    'coriolis_matrix': FastPath(
        'coriolis_entry', 'coriolis_packed_entry', ('q', 'qd'), 'square'
    ),
    'forward_dynamics': FastPath(
        'forward_dynamics_entry', 'forward_dynamics_packed_entry', ('q', 'qd', 'tau'), 'vector',
        guard='contact is None and base is None and not (friction and model.kernel_pack.'
        'has_friction)',
    ),
    'kinetic_energy': FastPath(
        'kinetic_energy_entry', 'kinetic_energy_packed_entry', ('q', 'qd'), 'scalar'
    ),
}
#: the output each result kind allocates (``pack``: the model's ``KernelPack``)
_OUTPUTS = {'vector': 'empty(pack.dof)', 'square': 'empty(pack.square)', 'scalar': None}


def direct_entry(entry):
    """
    Return the compiled function of the entry point ``entry`` for its one signature.

    numba's ``Dispatcher.get_overload``: the call skips the dispatcher's typing of the
    arguments, so the caller must pass exactly the signature's types (memory safety rests on
    it: the generated fast paths test them first). Anything else callable in the entry's
    place (a test's spy) is returned as it is.
    """
    if not hasattr(entry, 'get_overload'):
        return entry
    return entry.get_overload(entry.signatures[0])


def _call(row: FastPath, entry: str, state: str, out: str | None) -> list:
    """Return the lines that call ``entry`` on ``state`` and return its result if accepted."""
    lead = f'{row.lead}, ' if row.lead else ''
    load = [  # the dispatcher in the module now (a module switch, a test's spy: another)
        f'        entry = jit.{entry}',
        f'        if {entry}_slot[0] is not entry:',
        f'            {entry}_slot[:] = entry, direct_entry(entry)',
    ]
    if out is None:
        return load + [
            f'        e = {entry}_slot[1](pack.data, {lead}{state})',
            '        if e == e:  # not NaN: the entry took the inputs',
            '            return e',
        ]
    return load + [
        f'        out = {out}',
        f'        if {entry}_slot[1](pack.data, {lead}{state}, out):',
        '            return out',
    ]


def _source(name: str, row: FastPath, params: str, call: str) -> str:
    """Write the source of ``name``: the fast path of ``row``, then the general path's ``call``."""
    arrays = row.arrays
    names = ', '.join(arrays)
    # without a packed entry, lists and tuples become arrays first (an array: one type test)
    test = '(type({0}) is NDARRAY or type({0} := as_floats({0})) is NDARRAY)' if (
        row.packed is None) else 'type({0}) is NDARRAY'
    is_array = ' and '.join(
        f'{test.format(a)} and {a}.dtype is F8 and {a}.ndim == 1' for a in arrays
    )
    guard = f' and {row.guard}' if row.guard else ''
    lines = [
        f'def {name}({params}):',
        '    jit = _backend.compiled()',
        f'    if jit is not None{guard}:',
        '        pack = model.kernel_pack',
    ]
    lines.append(f'        if {is_array}:')
    lines += ['    ' + x for x in _call(row, row.entry, names, _OUTPUTS[row.result])]
    if row.packed is not None:
        n = len(arrays)
        is_list = ' and '.join(f'type({a}) in SEQUENCES and len({a}) == pack.dof' for a in arrays)
        values = ', '.join(f'*{a}' for a in arrays)
        lines += [
            f'        elif {is_list}:',
            '            try:',
            f'                b = pack.packers[{n}].pack({values})',
            '            except NOT_NUMBERS:',
            '                b = None',
            '            if b is not None:',
        ]
        lines += ['        ' + x for x in _call(row, row.packed, 'b', _OUTPUTS[row.result])]
    lines.append(f'    return general({call})')
    return '\n'.join(lines) + '\n'


def fast_path(general):
    """
    Make the dynamics function ``general`` (its general path) with its row's fast path first.

    The result has ``general``'s name, signature and docstring (``__wrapped__``: ``general``).
    """
    name = general.__name__
    row = FAST_PATHS[name]
    sig = inspect.signature(general)
    bare = sig.replace(
        parameters=[p.replace(annotation=p.empty) for p in sig.parameters.values()],
        return_annotation=sig.empty,
    )
    call = ', '.join(
        f'{p.name}={p.name}' if p.kind is p.KEYWORD_ONLY else p.name
        for p in sig.parameters.values()
    )
    scope = {
        '_backend': _backend,
        'direct_entry': direct_entry,
        'general': general,
        'empty': np.empty,
        'as_floats': as_floats,
        'NDARRAY': np.ndarray,
        'F8': np.dtype(np.float64),
        'SEQUENCES': SEQUENCES,
        'NOT_NUMBERS': NOT_NUMBERS,
        'ID_ROW': ID_ROW,
        'NO_GRAVITY_ROW': NO_GRAVITY_ROW,
        'FRICTION_ID_ROW': FRICTION_ID_ROW,
        'FRICTION_NO_GRAVITY_ROW': FRICTION_NO_GRAVITY_ROW,
        'nan': math.nan,
    }
    for entry in (row.entry, row.packed):
        if entry is not None:
            scope[f'{entry}_slot'] = [None, None]  # (the entry's dispatcher, its direct call)
    exec(_source(name, row, str(bare)[1:-1], call), scope)  # noqa: S102 (our own template)
    return functools.wraps(general)(scope[name])
