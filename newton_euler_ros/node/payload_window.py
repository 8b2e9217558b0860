"""
The node's payload window, without ROS: :class:`PayloadWindow`.

The last ``payload_estimation.window`` seconds of joint states with effort, in a
preallocated ring, and for every sample the rows of the payload's normal equations (the last
link's block of the regressor, the target torque, the direction of gravity in the tool
frame), computed once its successor gives ``q̈`` (numpy.gradient's central difference),
:data:`ROWS_BATCH` samples per compiled call. The ``~/estimate_payload`` service then only
sums the stored rows, maps the sums to the tool-frame parameters (``Aᵀ (Σ Y_nᵀ Y_n) A`` with
``A = tool_to_link``) and solves a 10 × 10 system: 5000 Panda samples in 3-8 ms, against
50-150 ms when it built them all (benchmarks/effort.py, shared machine). The first and the
last sample of the window (numpy.gradient's one-sided differences there) and any sample
without stored rows (the plain path: no JIT) are computed by the service, so the result is
that of :func:`~newton_euler_ros.identification.identify_payload` on the window.
"""

from __future__ import annotations

import numpy as np

from .. import _backend
from .. import _kernels
from ..identification.normal import Samples
from ..identification.payload import arm_model
from ..identification.payload import distinct_directions
from ..identification.payload import gravity_directions
from ..identification.payload import orientation_subsample
from ..identification.payload import payload_from_sums
from ..identification.payload import payload_rows
from ..identification.payload import PayloadError
from ..identification.payload import PayloadEstimate
from ..identification.payload import tool_to_link
from ..model import RobotModel

__all__ = ['PayloadWindow', 'MAX_WINDOW_SAMPLES']

#: the window never holds more samples than this (10 s at 10 kHz)
MAX_WINDOW_SAMPLES = 100_000
#: initial capacity; it doubles (up to MAX_WINDOW_SAMPLES) while the window fills
_START_CAPACITY = 1024
#: samples whose rows are computed in one compiled call: 2.0 us a Panda sample in a batch,
#: against 2.9 us with one call per message (measured; the dispatch and, in the node, the
#: kernel's code and data evicted between messages are paid once a batch); one message in
#: 16 pays about 35 us
ROWS_BATCH = 16
_PARAMETERS = 10


class PayloadWindow:
    """
    A ring of the last seconds of samples and their payload rows (one model).

    One float array, a row per sample with the named columns of
    :func:`~newton_euler_ros._kernels.window_columns` (the compiled entry writes a sample and
    its predecessor's rows in one call).
    """

    def __init__(self, model: RobotModel, capacity: int = _START_CAPACITY):
        self.model = model
        self._arm = arm_model(model)
        # a chain's (the compiled rows' map); a tree's per estimate, for its tip
        self._map = np.ascontiguousarray(tool_to_link(model, model.tips[0]))
        self._gravity = model.gravity / max(float(np.linalg.norm(model.gravity)), 1e-300)
        n = model.dof
        q, qd, tau, qdd, target, rows, self._width = _kernels.window_columns(n)
        self._cols = {
            'q': slice(q, q + n),
            'qd': slice(qd, qd + n),
            'tau': slice(tau, tau + n),
            'qdd': slice(qdd, qdd + n),
            'target': slice(target, target + n),
            'rows': slice(rows, self._width),
            'direction': slice(_kernels.WIN_GX, _kernels.WIN_GZ + 1),
        }
        self.data = np.zeros((min(capacity, MAX_WINDOW_SAMPLES), self._width))
        # the ring's state, named by _kernels.RING_*: the compiled step reserves rows itself
        self.ring = np.zeros(_kernels.RING_FIELDS, dtype=np.int64)
        self.entry_args = self._entry_args()
        self.clear()

    def clear(self) -> None:
        self.ring[:] = 0

    def __len__(self) -> int:
        return int(self.ring[_kernels.RING_COUNT])

    @property
    def start(self) -> int:
        """Row of the oldest sample."""
        return int(self.ring[_kernels.RING_START])

    @property
    def capacity(self) -> int:
        return self.data.shape[0]

    def column(self, name: str, slots) -> np.ndarray:
        """Return the block ``name`` (``q``, ``qd``, ``tau``, ``qdd``, ``target``, ``rows``)."""
        return self.data[slots, self._cols[name]]

    def append(self, t: float, q, qd, tau, horizon: float) -> None:
        """
        Add a sample (``q``, ``qd``, ``tau``: model order) and drop those before ``horizon``.

        Samples get their rows once they have both neighbours, :data:`ROWS_BATCH` at a time in
        one compiled call (without the JIT the service computes them). The node makes that
        call together with the observer's (:attr:`entry_args`); the compiled rows' targets
        have the arm's friction taken out in the kernel (the pack's friction row).
        """
        slot = self.reserve(t, horizon)
        jit = _backend.compiled()
        pack = self._arm.kernel_pack.data
        stored = jit is not None and jit.window_entry(
            pack, self._gravity, self.data, t, q, qd, tau, *slot
        )
        self.commit(slot, stored, t, q, qd, tau)

    def reserve(self, t: float, horizon: float) -> tuple[int, int, int]:
        """
        Drop the samples before ``horizon`` and make room for one at time ``t``.

        Returns the slot ``(row, first row due, rows due)`` of ``_kernels.window_entry``
        (``_kernels.window_reserve``, growing the ring while it may).
        """
        while not _kernels.window_reserve(
            self.data, self.ring, t, horizon, ROWS_BATCH, self.capacity < MAX_WINDOW_SAMPLES
        ):
            self._grow()
        return self._reservation()

    def _reservation(self) -> tuple[int, int, int]:
        """Return the last reservation: ``(row, first row due, rows due)``."""
        return tuple(int(x) for x in self.ring[_kernels.RING_ROW:])

    def _entry_args(self) -> tuple:
        """
        Return the window's fixed arguments of ``_kernels.observer_window_entry``.

        ``(arm pack, gravity direction, ring, its state, batch, may grow)``: kept as
        :attr:`entry_args` until the ring grows.
        """
        return (
            self._arm.kernel_pack.data, self._gravity, self.data, self.ring, ROWS_BATCH,
            self.data.shape[0] < MAX_WINDOW_SAMPLES,
        )

    def commit(self, slot: tuple[int, int, int], stored: bool, t: float, q, qd, tau) -> None:
        """Finish :meth:`reserve` (``stored``: the compiled call wrote the sample and rows)."""
        k, first, due = slot
        if not stored:
            self._store(k, t, q, qd, tau)
            return
        self.ring[_kernels.RING_TODO] -= due

    def _store(self, k: int, t: float, q, qd, tau) -> None:
        """Store a sample without its rows (no JIT): the service computes them."""
        row = self.data[k]
        row[_kernels.WIN_T] = t
        row[_kernels.WIN_STORED] = 0.0
        for name, value in (('q', q), ('qd', qd), ('tau', tau)):
            row[self._cols[name]] = value

    def _order(self) -> np.ndarray:
        """Slots of the window's samples, oldest first."""
        return (self.start + np.arange(len(self))) % self.capacity

    def _grow(self) -> None:
        """Double the capacity, the samples in order from slot 0 (while the window fills)."""
        old = self.data[self._order()]
        self.data = np.zeros((min(2 * self.capacity, MAX_WINDOW_SAMPLES), self._width))
        self.data[: len(old)] = old
        self.ring[_kernels.RING_START] = 0
        self.entry_args = self._entry_args()

    # -- the service
    def estimate(self, tip=None) -> PayloadEstimate:
        """
        :func:`~newton_euler_ros.identification.identify_payload` on the window.

        ``tip``: the tip carrying the payload (None: the only tip). The compiled rows are
        those of a chain's last link; a tree's are all computed here (about 3 ms per 100
        samples of a 15-joint tree). :class:`PayloadError` with the reason when it cannot
        determine the payload.
        """
        if len(self) < 3:
            raise PayloadError('fewer than 3 samples')
        order = self._order()
        t, qd = self.data[order, _kernels.WIN_T], self.column('qd', order)
        stored = self.data[order, _kernels.WIN_STORED] > 0.5
        stored[0] = stored[-1] = False  # one-sided differences there (numpy.gradient)
        chain = not self.model.is_tree
        if not chain:
            stored[:] = False
        kept = order[stored]
        y = self.column('rows', kept).reshape(-1, _PARAMETERS)
        target = self.column('target', kept).reshape(-1)
        a = self._map if chain else tool_to_link(self.model, tip)  # the stored rows: Y_n
        gram, moment, square = a.T @ (y.T @ y) @ a, a.T @ (y.T @ target), float(target @ target)
        rest = ~stored
        samples = Samples(
            t[rest],
            self.column('q', order[rest]),
            qd[rest],
            np.gradient(qd, t, axis=0)[rest],
            self.column('tau', order[rest]),
        )
        y2, target2 = payload_rows(self.model, samples, self._arm, a, tip)
        y2, target2 = y2.reshape(-1, _PARAMETERS), target2.reshape(-1)
        gram += y2.T @ y2
        moment += y2.T @ target2
        square += float(target2 @ target2)
        return payload_from_sums(
            self.model, (gram, moment, square), len(order),
            lambda: self._orientations(order, chain, tip),
        )

    def _orientations(self, order: np.ndarray, chain: bool = True, tip=None) -> int:
        """:func:`~newton_euler_ros.identification.payload.orientations` from stored rows."""
        sub = order[orientation_subsample(len(order))]
        d = self.data[sub, self._cols['direction']]
        missing = self.data[sub, _kernels.WIN_STORED] < 0.5
        if not chain:
            missing[:] = True
        if missing.any():
            d[missing] = gravity_directions(self.model, self.column('q', sub[missing]), tip)
        return distinct_directions(d)
