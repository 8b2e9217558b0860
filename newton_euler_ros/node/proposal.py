"""
A parameter set on a running node, without ROS: validated first, swapped as one object.

:func:`check_changes` refuses what a running node does not accept (read-only, unknown,
undeclared, a bad value), naming the parameter; :func:`propose` builds the complete new
state (flat parameters, settings, model) before anything changes: a :class:`Proposal`, which
:meth:`~.logic.InverseDynamicsLogic.apply` swaps in. :func:`parameter_reason` is the bounded
key a rejected set is logged under.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

from .effort import EffortPipeline
from .ft_input import check_link
from .output_rules import Internal
from .output_rules import internal_model
from .output_rules import NO_INTERNAL
from .settings import check_parameter
from .settings import closest_parameter
from .settings import READONLY_SETTINGS
from .settings import ROS_PARAMETERS
from .settings import Settings
from .settings import settings_from_parameters
from .settings import WRITABLE_SECTIONS
from .settings import WRITABLE_SETTINGS
from .settings import WRITABLE_VALUES
from ..model import ModelError
from ..model import RobotModel
from ..parameters import MODEL_SECTIONS

__all__ = [
    'Proposal',
    'RUNTIME_ROBOT_PARAMETERS',
    'check_changes',
    'parameter_reason',
    'propose',
]

#: the ``robot.*`` parameters a running node accepts: gravity (the model rebuilt with it, as
#: for payload.*) and the internal gravity of feedforward_gravity difference (a setting)
RUNTIME_ROBOT_PARAMETERS = ('robot.gravity', 'robot.internal_gravity')


@dataclass(frozen=True)
class Proposal:
    """A validated parameter set: the complete new state, swapped in one assignment."""

    flat: dict
    settings: Settings
    model: RobotModel | None
    description: str | None
    internal: Internal = NO_INTERNAL  #: the robot's gravity model of ``model``, ``settings``


def check_changes(
    changes: Mapping[str, Any], structure_writable: bool = False, lifecycle: bool = False
) -> None:
    """
    Refuse a change a running node does not accept: :class:`ModelError` naming it.

    ``structure_writable``: allow ``robot.*`` (an unconfigured lifecycle node).
    ``lifecycle``: a refused ``robot.*`` says how to change it on the lifecycle node
    (cleanup, set, configure).
    """
    for name, value in changes.items():
        section = name.split('.', 1)[0]
        if value is None:
            raise ModelError(name, 'parameters cannot be undeclared')
        if name in ROS_PARAMETERS:
            continue
        check_parameter(name, value)
        if section == 'robot':
            if not structure_writable and name not in RUNTIME_ROBOT_PARAMETERS:
                raise ModelError(
                    name,
                    'read-only at runtime: the robot structure is fixed while the node '
                    + (
                        'is configured (cleanup, set it, configure again); '
                        if lifecycle
                        else 'runs (restart it with another params file); '
                    )
                    + 'friction.*, payload.*, contact.*, armature, '
                    + ', '.join(RUNTIME_ROBOT_PARAMETERS)
                    + ' are writable',
                )
        elif section in WRITABLE_SECTIONS:
            if '.' not in name and name not in WRITABLE_VALUES:
                raise ModelError(name, 'expected a key like friction.viscous')
        elif name in READONLY_SETTINGS:
            raise ModelError(name, 'read-only at runtime (fixed when the node starts)')
        elif name not in WRITABLE_SETTINGS:
            close = closest_parameter(name)
            raise ModelError(
                name,
                'unknown parameter (not a node setting nor in robot/friction/payload/contact)'
                + (f"; did you mean '{close}'?" if close else ''),
            )


def propose(
    current, changes: Mapping[str, Any], build: Callable, *, structure_writable: bool = False,
    lifecycle: bool = False,
) -> Proposal:
    """
    Validate a set of parameter changes; the new model is built before anything changes.

    ``current``: the running state (its ``flat``, ``description`` and ``model``); ``build``:
    ``(flat, description, settings) -> RobotModel``. Raises :class:`ModelError` naming the
    parameter (:func:`check_changes`).
    """
    check_changes(changes, structure_writable, lifecycle)
    flat = dict(current.flat)
    flat.update(
        {
            k: (list(v) if isinstance(v, (list, tuple)) or hasattr(v, 'typecode') else v)
            for k, v in changes.items()
        }
    )
    settings = settings_from_parameters(flat)
    description = current.description
    if 'robot_description' in changes and settings.source == 'urdf':
        description = changes['robot_description'] or description
    model_changed = any(
        (k.split('.', 1)[0] in MODEL_SECTIONS and k not in WRITABLE_SETTINGS)
        or k == 'robot_description'
        for k in changes
    )
    model = current.model
    if model_changed:
        try:
            model = build(flat, description, settings)
        except ModelError as exc:
            if not (
                settings.source == 'urdf'
                and exc.key == 'robot_description'
                and not description
            ):
                raise
            model = None
    EffortPipeline.check(model, settings)
    check_link(settings)
    return Proposal(flat, settings, model, description, internal_model(model, settings))


def parameter_reason(key: str) -> str:
    """
    Return the rate-limiter key of a rejected parameter set.

    The rate-limiter key of a rejected parameter set naming ``key``: its section or
    setting (a bounded set, whatever names the rejected sets carry).
    """
    section = key.split('.', 1)[0]
    if section in MODEL_SECTIONS or key in WRITABLE_SETTINGS or key in READONLY_SETTINGS:
        return f'parameters.{section}'
    return 'parameters.other'
