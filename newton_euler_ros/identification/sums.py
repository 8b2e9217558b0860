"""Per-joint sums over samples: the normal equations and the residual statistics of a fit.

For the rows ``Y_j`` (N, p) of joint j's regressor and the measured efforts ``τ_j`` (N,),
:class:`JointSums` keeps ``Y_jᵀY_j``, ``Y_jᵀτ_j``, ``τ_jᵀτ_j``, ``Στ_j`` and the count: memory
``n·p²`` whatever N, and sums of chunks add up (``+``). From them, for any per-joint weights
``w_j`` (constant over samples), the weighted normal equations are
``YᵀWY = Σ_j w_j Y_jᵀY_j`` and ``YᵀWτ = Σ_j w_j Y_jᵀτ_j``, and for any parameters β the
residual sum of squares of joint j is ``τ_jᵀτ_j − 2 βᵀY_jᵀτ_j + βᵀY_jᵀY_j β``: one pass over
the data gives OLS, WLS (weights from the OLS residuals) and the fit statistics. The last
expression cancels: its relative error is about ``1e-16 · τ_jᵀτ_j / residual``, 1e-12 for a
fit with 1 % NRMSE.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ['JointSums', 'SplitSums']


@dataclass
class JointSums:
    """Sums over samples, per joint (module docstring). Shapes: (n, p, p), (n, p), (n,) x2."""

    gram: np.ndarray
    moment: np.ndarray
    square: np.ndarray
    total: np.ndarray
    count: int

    @classmethod
    def zeros(cls, n: int, p: int) -> 'JointSums':
        return cls(np.zeros((n, p, p)), np.zeros((n, p)), np.zeros(n), np.zeros(n), 0)

    @classmethod
    def of(cls, regressor: np.ndarray, effort: np.ndarray) -> 'JointSums':
        """Sums of a batch: ``regressor`` (N, n, p), ``effort`` (N, n)."""
        y = np.asarray(regressor, dtype=float)
        tau = np.asarray(effort, dtype=float)
        # one (n, p, N) @ (n, N, p) matmul (BLAS): 0.074 s against 0.13 s for einsum for
        # N=5000, n=7, p=70
        yt = np.ascontiguousarray(y.transpose(1, 2, 0))
        return cls(
            yt @ yt.transpose(0, 2, 1),
            np.einsum('ipk,ki->ip', yt, tau),
            np.einsum('ki,ki->i', tau, tau),
            tau.sum(axis=0),
            int(tau.shape[0]),
        )

    def __add__(self, other: 'JointSums') -> 'JointSums':
        return JointSums(
            self.gram + other.gram,
            self.moment + other.moment,
            self.square + other.square,
            self.total + other.total,
            self.count + other.count,
        )

    def normal_equations(self, weights=None) -> tuple[np.ndarray, np.ndarray]:
        """``(YᵀWY, YᵀWτ)`` with ``W = diag(weights)`` per joint (default 1)."""
        w = np.ones(self.square.shape[0]) if weights is None else np.asarray(weights, dtype=float)
        return np.einsum('i,ipq->pq', w, self.gram), w @ self.moment

    def residual_squares(self, beta) -> np.ndarray:
        """``Σ_k (τ_j − Y_j β)²`` per joint (clipped at 0 against round-off)."""
        b = np.asarray(beta, dtype=float)
        ss = self.square - 2.0 * (self.moment @ b) + np.einsum('p,ipq,q->i', b, self.gram, b)
        return np.maximum(ss, 0.0)

    def rms(self, beta) -> np.ndarray:
        """Root-mean-square residual per joint [N·m | N]."""
        return np.sqrt(self.residual_squares(beta) / max(1, self.count))

    def nrmse(self, beta) -> np.ndarray:
        """RMS residual over the standard deviation of the measured effort, per joint."""
        n = max(1, self.count)
        spread = np.maximum(self.square / n - (self.total / n) ** 2, 0.0)
        with np.errstate(divide='ignore', invalid='ignore'):
            return np.where(spread > 0.0, self.rms(beta) / np.sqrt(spread), np.inf)


@dataclass
class SplitSums:
    """:class:`JointSums` of the fit part and of the held-out part of the data."""

    fit: JointSums
    held_out: JointSums

    def __add__(self, other: 'SplitSums') -> 'SplitSums':
        return SplitSums(self.fit + other.fit, self.held_out + other.held_out)
