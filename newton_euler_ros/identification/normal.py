"""Samples and their reduction to the normal equations (``Y_bᵀ W Y_b``, ``Y_bᵀ W τ``).

The reduction is additive (``a + b`` is the reduction of both sample sets), so a long
recording, many files or many machines reduce chunk by chunk in O(r²) memory and the results
are summed: this is the contract the chunked/parallel pipelines build on. The sums are kept per
joint, so that the per-joint RMS and the weights of weighted least squares come from them
without a second pass over the data.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from .base import BaseParameters
from .regressor import coulomb_columns
from .regressor import parameter_vector
from .regressor import regressor
from .regressor import viscous_columns
from .. import dynamics
from ..model import ModelError
from ..model import RobotModel

__all__ = ['Samples', 'NormalEquations', 'normal_equations', 'as_samples', 'CHUNK']

#: samples per regressor evaluation: (4096, 7, 91) doubles = 21 MB for a 7-joint arm
CHUNK = 4096
_FIELDS = ('t', 'q', 'qd', 'qdd', 'effort')


@dataclass(frozen=True, eq=False)
class Samples:
    """Measured motion and effort: ``t`` (N,), ``q``, ``qd``, ``qdd``, ``effort`` (N, n).

    ``weights`` (N, n), optional: how much each sample of each joint counts (0 leaves it out;
    :func:`~newton_euler_ros.identification.preparation.prepare` zeroes the samples near a
    velocity reversal, where the filtered effort and the Coulomb column disagree). Build from
    raw measurements with :func:`~newton_euler_ros.identification.preparation.prepare`.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    effort: np.ndarray
    weights: np.ndarray | None = None

    def __post_init__(self):
        q = np.asarray(self.q, dtype=float)
        if q.ndim != 2:
            raise ValueError(f'q: expected shape (N, n), got {q.shape}')
        names = _FIELDS + (('weights',) if self.weights is not None else ())
        for name in names:
            a = np.asarray(getattr(self, name), dtype=float)
            want = q.shape[:1] if name == 't' else q.shape
            if a.shape != want:
                raise ValueError(f'{name}: expected shape {want}, got {a.shape}')
            if not np.isfinite(a).all():
                raise ValueError(f'{name}: non-finite value')
            object.__setattr__(self, name, a)
        if self.weights is not None and np.any(self.weights < 0.0):
            raise ValueError('weights: expected values >= 0')

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def select(self, index) -> 'Samples':
        """The samples at ``index`` (a slice, mask or index array)."""
        w = None if self.weights is None else self.weights[index]
        return Samples(*(getattr(self, f)[index] for f in _FIELDS), weights=w)

    def split(self, held_out: float) -> tuple['Samples', 'Samples']:
        """``(fit, validation)``: the last fraction ``held_out`` of the samples held out."""
        if not 0.0 <= held_out < 1.0:
            raise ValueError(f'held_out: expected a fraction in [0, 1), got {held_out}')
        cut = len(self) - int(round(held_out * len(self)))
        return self.select(slice(0, cut)), self.select(slice(cut, None))


def as_samples(samples: Any) -> Samples:
    """``samples`` as :class:`Samples` (a :class:`Samples`, or a mapping with its fields)."""
    if isinstance(samples, Samples):
        return samples
    if isinstance(samples, Mapping):
        missing = [f for f in _FIELDS if f not in samples]
        if missing:
            raise ValueError(
                f'samples: missing {missing}; derive qd/qdd with identification.prepare(...)'
            )
        return Samples(*(samples[f] for f in _FIELDS), weights=samples.get('weights'))
    raise TypeError(f'samples: expected Samples or a mapping, got {type(samples).__name__}')


@dataclass(frozen=True, eq=False)
class NormalEquations:
    """Per-joint sums over samples of the base regressor and the target torque.

    ``target = effort − (known part)``: the torque of the entries that are not identified
    (``base.fixed``, the prior's values) and of the model's contact wrench are taken out.
    ``gram[j] = Σ w y_jᵀ y_j``, ``moment[j] = Σ w y_j target_j``, ``target_sq[j] = Σ w
    target_j²``, ``weight_sum[j] = Σ w`` (``y_j``: row j of ``Y_b``, ``w``: sample weight);
    ``effort_min``/``effort_max``: range of the measured effort (the NRMSE scale).
    """

    gram: np.ndarray
    moment: np.ndarray
    target_sq: np.ndarray
    weight_sum: np.ndarray
    effort_min: np.ndarray
    effort_max: np.ndarray
    count: int
    names: tuple

    @classmethod
    def zero(cls, base: BaseParameters, n: int) -> 'NormalEquations':
        """The reduction of no samples (the neutral element of ``+``)."""
        r = base.size
        return cls(
            np.zeros((n, r, r)),
            np.zeros((n, r)),
            np.zeros(n),
            np.zeros(n),
            np.full(n, np.inf),
            np.full(n, -np.inf),
            0,
            base.names,
        )

    def __add__(self, other: 'NormalEquations') -> 'NormalEquations':
        if not isinstance(other, NormalEquations):
            return NotImplemented
        if other.names != self.names or other.gram.shape != self.gram.shape:
            raise ValueError('normal equations of different base parameters cannot be added')
        return NormalEquations(
            self.gram + other.gram,
            self.moment + other.moment,
            self.target_sq + other.target_sq,
            self.weight_sum + other.weight_sum,
            np.minimum(self.effort_min, other.effort_min),
            np.maximum(self.effort_max, other.effort_max),
            self.count + other.count,
            self.names,
        )

    def __radd__(self, other):
        if isinstance(other, int) and other == 0:  # sum([...]) starts from 0
            return self
        return NotImplemented

    def residual_sq(self, beta) -> np.ndarray:
        """Per joint ``Σ w (target_j − y_j β)²``."""
        b = np.asarray(beta, dtype=float)
        quad = np.einsum('r,jrs,s->j', b, self.gram, b)
        return np.maximum(self.target_sq - 2.0 * self.moment @ b + quad, 0.0)

    def rms(self, beta) -> np.ndarray:
        """Per-joint RMS of the residual effort − prediction [N·m | N]."""
        return np.sqrt(self.residual_sq(beta) / np.maximum(self.weight_sum, 1e-300))

    def nrmse(self, beta) -> np.ndarray:
        """Per-joint RMS residual divided by the range of the measured effort."""
        span = self.effort_max - self.effort_min
        rms = self.rms(beta)
        return np.divide(rms, span, out=np.full_like(rms, np.inf), where=span > 0.0)

    @property
    def total_gram(self) -> np.ndarray:
        return self.gram.sum(axis=0)

    @property
    def total_moment(self) -> np.ndarray:
        return self.moment.sum(axis=0)

    def condition_number(self) -> float:
        """``cond(Y_b)`` of the stacked base regressor (from the eigenvalues of ``Y_bᵀ Y_b``)."""
        ev = np.linalg.eigvalsh(self.total_gram)
        if ev.size == 0 or ev[0] <= 0.0:
            return float('inf')
        return float(np.sqrt(ev[-1] / ev[0]))


def known_torques(model: RobotModel, base: BaseParameters, y: np.ndarray, q, qd, qdd):
    """Torque of the entries that are not identified (prior values) and of the contact."""
    n = model.dof
    pi = parameter_vector(model)
    friction_cols = np.concatenate([viscous_columns(n), coulomb_columns(n)])
    fixed = np.setdiff1d(base.fixed, friction_cols)
    known = y[..., fixed] @ pi[fixed]
    if np.isin(friction_cols, base.fixed).all():  # the prior's own friction law, static level too
        known = known + dynamics.friction_torques(model, q, qd, qdd)
    if np.any(model.contact.force) or np.any(model.contact.torque):
        known = known + dynamics.contact_torques(model, q)
    return known


def _weights(weights, count: int, n: int) -> np.ndarray:
    if weights is None:
        return np.ones((count, n))
    w = np.asarray(weights, dtype=float)
    if w.ndim == 1:
        w = w[:, None]
    w = np.broadcast_to(w, (count, n)) if w.shape[0] == count else None
    if w is None or not np.isfinite(w).all() or np.any(w < 0.0):
        raise ValueError('weights: expected finite values >= 0 of shape (N,) or (N, n)')
    return w


def normal_equations(
    model: RobotModel, samples, base: BaseParameters, weights=None, *, chunk: int = CHUNK
) -> NormalEquations:
    """The reduction of ``samples`` (:class:`Samples` or a mapping) for ``base``.

    ``model`` is the prior (its values of the entries that are not identified are known).
    ``weights``: optional per-sample (N,) or per-sample-and-joint (N, n) weights >= 0.
    """
    s = as_samples(samples)
    n = model.dof
    if s.q.shape[1] != n:
        raise ModelError('samples', f'expected {n} joints {list(model.joint_names)}')
    w_all = _weights(weights, len(s), n)
    if s.weights is not None:
        w_all = w_all * s.weights
    total = NormalEquations.zero(base, n)
    for start in range(0, len(s), chunk):
        part = slice(start, start + chunk)
        q, qd, qdd, effort, w = s.q[part], s.qd[part], s.qdd[part], s.effort[part], w_all[part]
        y = regressor(model, q, qd, qdd)
        target = effort - known_torques(model, base, y, q, qd, qdd)
        # joints first, contiguous: one batched BLAS product per chunk (1.7 us of CPU per Panda
        # sample against 70 us for the same sums with einsum)
        yb = np.take(y, base.independent, axis=2).transpose(1, 0, 2).copy()  # (n, N, r)
        wy_t = (yb * w.T[..., None]).transpose(0, 2, 1)  # (n, r, N)
        total = total + NormalEquations(
            np.matmul(wy_t, yb),
            np.matmul(wy_t, target.T[..., None])[..., 0],
            np.einsum('tj,tj->j', w, target * target),
            w.sum(axis=0),
            effort.min(axis=0),
            effort.max(axis=0),
            int(q.shape[0]),
            base.names,
        )
    return total
