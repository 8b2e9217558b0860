"""
The sensor inputs of :class:`~.logic.InverseDynamicsLogic`: :class:`SensorInputs`.

``~/base_imu`` (:mod:`.base_imu`), ``~/wrench_in`` and ``~/bias_ft_sensor`` (:mod:`.ft_input`):
what each message does to the logic's state, counted and rejected as every input is.
"""

from __future__ import annotations

import numpy as np

from .inputs import Rejected

__all__ = ['SensorInputs']


class SensorInputs:
    """
    The sensor inputs (a base of the logic).

    Uses the logic's ``rates``, ``_guard``, ``merger``, ``settings``, ``accel``, ``fresh``,
    ``model``, ``imu`` and ``ft``.
    """

    def on_imu(self, specific_force, angular_velocity, stamp: float, now: float) -> None:
        """Take a ``~/base_imu`` sample (:meth:`.base_imu.BaseImuInput.on_imu`); counted."""
        self.rates['base_imu'].tick()
        if self.imu.enabled:
            self._guard(self.imu.on_imu, specific_force, angular_velocity, stamp, now)

    def on_wrench_in(self, force, torque, frame_id: str, now: float) -> np.ndarray | None:
        """
        Compensate a ``~/wrench_in`` measurement at the arm's state now (None: disabled).

        The state: the merged joint state when complete and fresh, the desired accelerations
        while fresh (else q̈ differentiated from the joint states, else ``q̈ = 0``), a fresh
        base IMU's motion. Raises :class:`Rejected`.
        """
        self.rates['wrench_in'].tick()
        if not self.ft.enabled:
            return None
        state = None
        m, st = self.merger, self.settings
        if m is not None and m.complete and not m.is_stale(now, st.state_timeout):
            qdd = self.accel[0] if self.fresh(self.accel, now) else self.ft.acceleration
            qdd = np.zeros(m.q.shape[0]) if qdd is None else qdd
            state = (m.q, m.qd, qdd, self._ft_base(now))
        return self._guard(self.ft.on_wrench, force, torque, frame_id, now, state)

    def _ft_base(self, now: float):
        """Return a fresh IMU's base motion as the library takes it (model gravity on), or None."""
        if not (self.imu.enabled and self.imu.fresh(now)):
            return None
        w, dw, v0 = self.imu.imu.motion.craig_initial()
        return w, dw, v0 + self.model.gravity  # a₀ = v̇₀ + g: tool_load applies g again

    def bias_ft_sensor(self, now: float) -> str:
        """Set the F/T sensor's bias (``~/bias_ft_sensor``); raises :class:`Rejected`."""
        if not self.ft.enabled:
            raise Rejected('bias_ft_sensor.disabled', 'ft_sensor.enabled is false')
        return self._guard(self.ft.set_bias, now)
