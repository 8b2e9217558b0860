"""
The node inside a control stack, without ROS: command order, stale command, console warnings.

* :func:`command_order` -- ``command_joints`` (the controller's ``joints:`` list) as indices
  into the model's joint order; a name that is not a model joint is a :class:`ModelError`.
* :class:`CommandGate` -- ``stale_command``: after the last torque command, the state going
  stale gives one all-zero command (``zero``) or nothing (``hold``), then silence until fresh
  states return (doc/node.md, "ros2_control").
* :func:`input_warnings` -- what is wrong with the input now: ``waiting for joints [...]``
  and ``stale joint_states``; :class:`InputEdges` says each once when it starts and once
  when it ends (a warning every few seconds for as long as the state stays stale was noise),
  and counts how often each started (``/diagnostics``).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..model import ModelError

__all__ = ['command_order', 'CommandGate', 'input_warnings', 'InputEdges', 'short_names']


def command_order(model_names: Sequence[str], command_joints: Sequence[str]) -> np.ndarray | None:
    """Model indices of ``command_joints`` (``None``: empty, the model order itself)."""
    if not command_joints:
        return None
    index = {name: i for i, name in enumerate(model_names)}
    seen = set()
    for name in command_joints:
        if name not in index:
            raise ModelError(
                'command_joints',
                f'{name!r} is not a joint of the model (model joints: {list(model_names)})',
            )
        if name in seen:
            raise ModelError('command_joints', f'{name!r} is listed twice')
        seen.add(name)
    return np.fromiter((index[n] for n in command_joints), dtype=int, count=len(command_joints))


class CommandGate:
    """Whether a zero command is due: once per stretch of torque commands that went stale."""

    def __init__(self):
        self.commanding = False  # a torque command went out since the state was last stale

    def commanded(self) -> None:
        """Note that a torque command was published."""
        self.commanding = True

    def expire(self, expired: bool, mode: str) -> bool:
        """
        Tell whether to publish the zero command now.

        ``expired``: no output can be computed now (stale, incomplete, no model, deactivated);
        True means: publish the zero command now (``mode`` ``zero``).
        """
        if not (self.commanding and expired):
            return False
        self.commanding = False
        return mode == 'zero'


def input_warnings(logic, now: float) -> list[tuple[str, str]]:
    """``[(key, text)]`` of the console warnings due about the input (key: for throttling)."""
    if logic.model is None or logic.merger is None:
        return []
    warnings = _joint_state_warnings(logic, now)
    imu = logic.imu
    if imu.enabled and not imu.fresh(now):
        timeout = logic.settings.state_timeout
        what = 'no ~/base_imu sample yet' if imu.imu.motion is None else (
            f'~/base_imu stale (no accepted sample for more than {timeout:g} s, state_timeout)'
        )
        warnings.append(
            ('stale_base_imu', f'{what}: robot.gravity on a fixed base instead of the IMU')
        )
    return warnings


def _joint_state_warnings(logic, now: float) -> list[tuple[str, str]]:
    """Return the :func:`input_warnings` about joint_states."""
    merger = logic.merger
    timeout = logic.settings.state_timeout
    missing = merger.missing()
    if missing and merger.seen.any():
        return [
            (
                'waiting_for_joints',
                f'waiting for joints {short_names(missing)} on joint_states: no torques until '
                'every model joint was received (check the names and remappings)',
            )
        ]
    if missing:
        return []  # nothing received yet: the startup log already says what is awaited
    stale = merger.stale(now, timeout)
    if stale:
        return [
            (
                'stale_joint_states',
                f'stale joint_states: {short_names(stale)} not updated for more than '
                f'{timeout:g} s (state_timeout): not publishing torques',
            )
        ]
    return []


class InputEdges:
    """
    Turn the :func:`input_warnings` of each tick into log lines at their start and end only.

    :meth:`update` returns ``[(level, text)]``: ``warning`` with the text when a key starts,
    ``info`` when it ends. :attr:`started` counts the starts per key.
    """

    #: what the log says when a warning's condition ends
    ENDED = {
        'stale_joint_states': 'joint_states fresh again: publishing torques',
        'waiting_for_joints': 'every model joint received on joint_states: publishing torques',
        'stale_base_imu': '~/base_imu fresh again: the base motion comes from the IMU',
    }

    def __init__(self):
        self.active: set[str] = set()
        self.started: dict[str, int] = dict.fromkeys(self.ENDED, 0)

    def update(self, warnings: list[tuple[str, str]]) -> list[tuple[str, str]]:
        """Return the log lines due for this tick's warnings (``[(key, text)]``)."""
        now = {key for key, _ in warnings}
        lines = [('info', self.ENDED[key]) for key in sorted(self.active - now)]
        for key, text in warnings:
            if key not in self.active:
                self.started[key] = self.started.get(key, 0) + 1
                lines.append(('warning', text + ' (said once; /diagnostics counts it)'))
        self.active = now
        return lines


def short_names(names: Sequence[str], limit: int = 8) -> str:
    """``names`` for a log line: at most ``limit`` names of at most 60 characters each."""
    shown = [n if len(n) <= 60 else n[:60] + '...' for n in names[:limit]]
    more = f' and {len(names) - limit} more' if len(names) > limit else ''
    return f'{shown}{more}'
