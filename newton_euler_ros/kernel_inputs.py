"""
The checked inputs of the dynamics functions, and the kernels' arguments made from them.

Wrong shapes or non-finite values raise ``ValueError`` naming the argument and the joint
(:func:`checked_array`); the fast paths' conversions (:func:`as_floats`, :func:`packed`) return
their input, or None, for anything they do not take, and the general path then names it.
"""

from __future__ import annotations

import math
import struct

import numpy as np

from . import _kernels
from .model import RobotModel

ZERO3 = (0.0, 0.0, 0.0)
NDARRAY = np.ndarray
SEQUENCES = (list, tuple)
#: what struct.pack raises for values that are not numbers
NOT_NUMBERS = (struct.error, TypeError, ValueError, OverflowError)
#: the ``ext`` rows of a model pack: inverse dynamics with and without gravity, rigid body
#: alone and with the model's friction
ID_ROW = _kernels.PACK_ID
NO_GRAVITY_ROW = _kernels.PACK_ID_NO_GRAVITY
FRICTION_ID_ROW = _kernels.PACK_FRICTION_ID
FRICTION_NO_GRAVITY_ROW = _kernels.PACK_FRICTION_ID_NO_GRAVITY


def id_row(gravity, friction) -> int:
    """
    Return the model pack's ``ext`` row of inverse dynamics with or without gravity, friction.

    The friction rows of a model without friction hold no band: ``rnea`` adds nothing.
    """
    if friction:
        return FRICTION_ID_ROW if gravity else FRICTION_NO_GRAVITY_ROW
    return ID_ROW if gravity else NO_GRAVITY_ROW


def checked_array(model: RobotModel, name: str, x, *, batch_ok: bool = True) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f'{name}: expected numbers, got {type(x).__name__}') from None
    n = model.dof
    if a.ndim == 1 and a.shape[0] == n:
        pass
    elif batch_ok and a.ndim == 2 and a.shape[1] == n:
        pass
    else:
        want = f'({n},)' + (f' or (N, {n})' if batch_ok else '')
        raise ValueError(
            f'{name}: expected shape {want} for joints {list(model.joint_names)}, got {a.shape}'
        )
    if not np.isfinite(a).all():
        bad = np.argwhere(~np.isfinite(a))[0]
        joint = model.joint_names[int(bad[-1])]
        where = f' (sample {int(bad[0])})' if a.ndim == 2 else ''
        raise ValueError(f'{name}: non-finite value for joint {joint!r}{where}')
    return a


def checked_state(model: RobotModel, **arrays) -> list[np.ndarray]:
    out = [checked_array(model, k, v) for k, v in arrays.items()]
    shapes = {a.shape for a in out}
    if len(shapes) > 1:
        raise ValueError(f"{', '.join(arrays)}: shapes differ {[a.shape for a in out]}")
    return out


def checked_contact(model: RobotModel, contact) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    ``(force, torque, more)``: the first tip's contact wrench and the other tips' (T−1, 6).

    ``contact``: None (the model's), ``(force, torque)`` (the only tip's; a tree needs the
    mapping) or ``{tip: (force, torque), ...}`` (the tips named; the others exert nothing).
    Each in its tip's tool frame. ``ValueError`` naming ``contact`` (and the tip).
    """
    if contact is None:
        w = model.contact_entries()
        return w[_kernels.F_X:_kernels.F_Z + 1], w[_kernels.N_X:_kernels.N_Z + 1], more_of(w)
    tips = model.tips
    wrenches = np.zeros((len(tips), 6))
    if not isinstance(contact, dict):
        if len(tips) > 1:
            raise ValueError(
                f'contact: the model has several tips {list(tips)}: give {{tip: (force, torque)}}'
            )
        wrenches[0] = checked_wrench('contact', contact)
    else:
        for tip, wrench in contact.items():
            if tip not in tips:
                raise ValueError(
                    f'contact: {tip!r} is not a tip of the model (tips: {list(tips)})'
                )
            wrenches[tips.index(tip)] = checked_wrench(f'contact[{tip!r}]', wrench)
    return wrenches[0, :3], wrenches[0, 3:], wrenches[1:]


def checked_wrench(name: str, wrench) -> np.ndarray:
    """``(force[3], torque[3])`` as 6 finite floats; ``ValueError`` naming ``name``."""
    try:
        force, torque = wrench
        f = np.asarray(force, dtype=float).reshape(3)
        t = np.asarray(torque, dtype=float).reshape(3)
    except (TypeError, ValueError):
        raise ValueError(f'{name}: expected (force[3], torque[3]) in the tool frame') from None
    if not (np.isfinite(f).all() and np.isfinite(t).all()):
        raise ValueError(f'{name}: non-finite value')
    return np.concatenate([f, t])


def more_of(ext: np.ndarray) -> np.ndarray:
    """Return the wrenches of the tips after the first in ``ext`` entries, as ``(T−1, 6)``."""
    return ext[_kernels.EXT_WIDTH:].reshape(-1, _kernels.TIP_WRENCH)


def no_contact(model: RobotModel) -> np.ndarray:
    """Return the ``more`` of :func:`ext_row` for no contact on the tips after the first."""
    return np.zeros((len(model.more_tips), _kernels.TIP_WRENCH))


#: the parts of a ``base`` argument, in order (:func:`checked_base`)
BASE_PARTS = ('angular_velocity', 'angular_acceleration', 'linear_acceleration')
#: where each part goes in an ``ext`` row
BASE_COLUMNS = (_kernels.W0_X, _kernels.DW0_X, _kernels.A0_X)


def checked_base(base, samples: int | None) -> tuple[np.ndarray, ...] | None:
    """
    Check ``base``: its three parts (:data:`BASE_PARTS`) as float arrays, or None for None.

    Each part: shape ``(3,)`` (root-frame components), or ``(N, 3)`` for ``samples = N``
    states (a batch; ``(3,)`` then holds for every sample). ``ValueError`` naming the part
    (``base.angular_velocity``...) and the reason.
    """
    if base is None:
        return None
    if type(base) not in SEQUENCES or len(base) != len(BASE_PARTS):
        raise ValueError(
            'base: expected (angular_velocity, angular_acceleration, linear_acceleration), '
            f'got {type(base).__name__}'
        )
    return tuple(
        checked_base_part(f'base.{name}', x, samples) for name, x in zip(BASE_PARTS, base)
    )


def checked_base_part(name: str, x, samples: int | None) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f'{name}: expected 3 numbers, got {type(x).__name__}') from None
    if a.shape != (3,) and (samples is None or a.shape != (samples, 3)):
        want = '(3,)' + ('' if samples is None else f' or ({samples}, 3)')
        raise ValueError(f'{name}: expected shape {want} (root-frame components), got {a.shape}')
    if not np.isfinite(a).all():
        bad = np.argwhere(~np.isfinite(a))[0]
        where = f' (sample {int(bad[0])})' if a.ndim == 2 else ''
        raise ValueError(f'{name}: non-finite value in component {"xyz"[int(bad[-1])]}{where}')
    return a


def ext_row(gravity, force, torque, base=None, more=None, friction=None) -> np.ndarray:
    """
    Build the ``ext`` argument of the kernels: ``(W,)``, or ``(N, W)`` rows.

    ``base``: None (a fixed base: the base columns +0.0) or :func:`checked_base`'s parts;
    a part of shape ``(N, 3)`` makes one row per sample. ``more``: the ``(T−1, 6)`` wrenches
    of a tree's other tips (:func:`checked_contact`, :func:`no_contact`; None: none), after
    the EXT_WIDTH columns (``W = EXT_WIDTH + 6 (T−1)``). ``friction``: the model's
    ``Friction`` for ``rnea`` to add (its band and look-ahead), or None (none).
    """
    rows = () if base is None else max((p.shape[:-1] for p in base), key=len)
    extra = 0 if more is None else more.size
    ext = np.zeros(rows + (_kernels.EXT_WIDTH + extra,))
    ext[..., _kernels.G_X:_kernels.G_Z + 1] = gravity
    ext[..., _kernels.F_X:_kernels.F_Z + 1] = force
    ext[..., _kernels.N_X:_kernels.N_Z + 1] = torque
    if extra:
        ext[..., _kernels.EXT_WIDTH:] = more.reshape(-1)
    if base is not None:
        for column, part in zip(BASE_COLUMNS, base):
            ext[..., column:column + 3] = part
    if friction is not None:
        ext[..., _kernels.FRICTION_BAND] = friction.velocity_threshold
        ext[..., _kernels.FRICTION_LOOKAHEAD] = friction.breakaway_lookahead
    return ext


#: the columns of ``ext`` that are the same in every row (model constants the kernels test)
CONSTANT_COLUMNS = (_kernels.FRICTION_BAND, _kernels.FRICTION_LOOKAHEAD)


def kernel_ext(ext: np.ndarray):
    """
    Give ``ext`` as the plain kernels take it: a list of floats, or a list of columns.

    ``(N, EXT_WIDTH)`` rows become their ``(N,)`` columns: the vectorized path, where every
    per-joint value is such an array; the friction columns (:data:`CONSTANT_COLUMNS`) stay
    floats, as ``rnea``'s test of the band needs.
    """
    if ext.ndim == 1:
        return ext.tolist()
    columns = list(ext.T)
    for column in CONSTANT_COLUMNS:
        columns[column] = float(ext[0, column])
    return columns


def as_floats(x):
    """
    Convert lists and tuples to float arrays for the fast paths.

    Lists and tuples as a float array for the fast paths (anything else unchanged: the
    general path then reports what is wrong with it).
    """
    if type(x) is list or type(x) is tuple:
        try:
            return np.array(x, dtype=float)
        except (TypeError, ValueError):
            return x
    return x


def packed(pack, a, b, c=None):
    """
    Pack two or three lists/tuples of n numbers into the bytes of a ``*_packed_entry``.

    One ``struct.pack`` of all the values, ``q`` first: 0.23 us for two 7-joint lists against
    0.35 us for each ``np.array(list, dtype=float)``, and the packed entry's numba dispatch
    costs what the array entry's does (measured; numba's reflected lists cost 5.8 us a call).
    None for anything else (another type, a wrong length, a non-number): the general path
    then names the argument.
    """
    n = pack.dof
    if type(a) not in SEQUENCES or type(b) not in SEQUENCES or len(a) != n or len(b) != n:
        return None
    try:
        if c is None:
            return pack.packers[2].pack(*a, *b)
        if type(c) not in SEQUENCES or len(c) != n:
            return None
        return pack.packers[3].pack(*a, *b, *c)
    except NOT_NUMBERS:
        return None


def plain_args(model: RobotModel, q: np.ndarray, *vectors) -> tuple:
    """Kernel arguments ``(K, c, s, q, *vectors)`` of the plain path for one state (floats)."""
    ql = q.tolist()
    c = [math.cos(x) for x in ql]
    s = [math.sin(x) for x in ql]
    return (model.kernel_rows(), c, s, ql, *(v.tolist() for v in vectors))


def vector_args(model: RobotModel, q: np.ndarray, *vectors) -> tuple:
    """Kernel arguments of the vectorized plain path for ``(N, n)`` states (joints first)."""
    qt = q.T
    return (model.kernel_rows(), np.cos(qt), np.sin(qt), qt, *(v.T for v in vectors))


def compiled_batch_args(model: RobotModel, q: np.ndarray, *vectors) -> tuple:
    c = np.ascontiguousarray
    q = c(q)  # first: cos and sin of a Fortran-order q would be too (another specialisation)
    return (model.kernel_data(), np.cos(q), np.sin(q), q, *(c(v) for v in vectors))
