"""
The ROS parameters of one :class:`~newton_euler_ros.node.ros.core.InverseDynamicsCore`.

Every parameter is declared with a ``ParameterDescriptor`` made from its row of the tables in
:mod:`newton_euler_ros.node.settings` (:func:`descriptor`). :func:`as_declared_types` is the
pre-set callback (a numeric list sent as text or as integers becomes the double array its row
declares); :class:`ParameterIO` holds the flat parameters the model is built from and answers
the on-set (validate, propose) and post-set (apply) callbacks. ``doc/parameters.md`` lists the
rows.
"""

from __future__ import annotations

import sys
import time
from typing import Any

from rcl_interfaces.msg import FloatingPointRange
from rcl_interfaces.msg import IntegerRange
from rcl_interfaces.msg import ParameterDescriptor
from rcl_interfaces.msg import SetParametersResult
from rclpy.parameter import Parameter

from ..config_checks import params_file_warnings
from ..config_checks import params_files
from ..config_checks import unknown_parameter_warnings
from ..report import clip
from ..report import clip_items
from ..settings import check_parameter
from ..settings import check_runtime_change
from ..settings import known_parameter
from ..settings import MODEL_DEFAULTS
from ..settings import MODEL_PARAMETERS
from ..settings import numeric_list_from_text
from ..settings import parameter_spec
from ..settings import ROS_PARAMETERS
from ..settings import Setting
from ..settings import SETTINGS_DEFAULTS
from ..settings import STARTUP_ONLY
from ...configs import DEFAULT_ROBOT
from ...model import ModelError
from ...parameters import default_robot_parameters

__all__ = ['ParameterIO', 'as_declared_types', 'descriptor']

_INT64 = 2**63 - 1


def _range_text(spec: Setting) -> str:
    parts = []
    if spec.choices:
        parts.append('one of: ' + ', '.join(spec.choices))
    if spec.length is not None:
        parts.append(f'{spec.length} values' if spec.length else 'any number of values')
    if spec.minimum is not None or spec.maximum is not None:
        each = 'each ' if spec.length is not None else ''
        parts.append(f'{each}in [{spec.minimum:g}, {spec.maximum:g}]')
    if spec.kind is float:
        parts.append('integer or double')
    return '; '.join(parts)


def descriptor(spec: Setting, name: str, *, read_only: bool, ranged: bool = True):
    """
    Build the ``ParameterDescriptor`` of a table row: description, read_only, range.

    Numbers are dynamically typed (an integer is a valid double: ``mass: 1`` in YAML) and
    checked by the node's callback; strings and booleans are statically typed, so rclpy's
    own refusal names the given type. ``ranged=False``: no range (the value given at startup
    violates it; the configure step reports that with the node's reason).
    """
    d = ParameterDescriptor(
        name=name,
        description=spec.description,
        read_only=read_only,
        additional_constraints=_range_text(spec),
        dynamic_typing=spec.kind in (int, float) or not ranged,
    )
    if ranged and spec.minimum is not None and spec.length is None:
        if spec.kind is int:
            hi = _INT64 if spec.maximum is None else int(spec.maximum)
            d.integer_range = [IntegerRange(from_value=int(spec.minimum), to_value=hi, step=1)]
        elif spec.kind is float:
            hi = float('inf') if spec.maximum is None else float(spec.maximum)
            d.floating_point_range = [
                FloatingPointRange(from_value=float(spec.minimum), to_value=hi, step=0.0)
            ]
    return d


def _copy(d: ParameterDescriptor, **changes) -> ParameterDescriptor:
    fields = {f: getattr(d, f) for f in d.get_fields_and_field_types()}
    return ParameterDescriptor(**{**fields, **changes})


def _unchanged(value, current) -> bool:
    """Tell whether a set repeats the value the node has (``ros2 param load`` of a dump)."""
    if isinstance(current, (list, tuple)) and isinstance(value, (list, tuple)):
        return list(value) == list(current) and len(value) == len(current)
    return type(value) is type(current) and value == current


#: the parameter type of an empty list, by the row's item type
_ARRAY_TYPES = {
    float: Parameter.Type.DOUBLE_ARRAY,
    int: Parameter.Type.INTEGER_ARRAY,
    str: Parameter.Type.STRING_ARRAY,
    bool: Parameter.Type.BOOL_ARRAY,
}


def as_declared_types(params: list[Parameter]) -> list[Parameter]:
    """
    Give a numeric-array value the double-array type its row declares (pre-set callback).

    ``ros2 param set /n payload.com "[0, 0, 0.1]"`` arrives as a string (ros2cli makes a
    list mixing integers and doubles a string) and ``"[1, 2]"`` as an integer array: both
    become the double array they mean. Anything else is left for the checks to judge.
    """
    out = []
    for p in params:
        spec = parameter_spec(p.name) if p.name not in ROS_PARAMETERS else None
        if spec is not None and spec.kind is float and spec.length is not None:
            if p.type_ == Parameter.Type.INTEGER_ARRAY:
                values = [float(v) for v in p.value]
            elif p.type_ == Parameter.Type.STRING:
                values = numeric_list_from_text(p.value)
            else:
                values = None
            if values is not None:
                p = Parameter(p.name, Parameter.Type.DOUBLE_ARRAY, list(values))
        out.append(p)
    return out


def _plain(value: Any) -> Any:
    """Convert rclpy parameter values (array.array for numeric arrays) to plain Python values."""
    if hasattr(value, 'typecode'):
        return list(value)
    return value


class ParameterIO:
    """
    Declares the parameters of a core's node and answers their set callbacks.

    ``flat``: the flat parameters the model is built from (startup values, then each applied
    change). The core registers :meth:`on_set` (abortable by a signal) and :meth:`post_set`
    (under its lock); reads ``core.node``, ``core.log``, ``core.logic`` and
    ``core.structure_read_only``.
    """

    def __init__(self, core):
        self.core = core
        self.node = core.node
        self.log = core.log
        self._pending = None
        self._internal = False  # the node itself sets a parameter (robot.joints): no checks
        self.default_robot = None  # the embedded default robot's file, when it is used
        self._empty_rows: set = set()
        self.flat = self._declare()

    def _startup_values(self) -> dict:
        """Return the values given at startup, with the default robot when none is."""
        node = self.node
        overrides = {
            name: _plain(p.value)
            for name, p in node._parameter_overrides.items()
            if name not in ROS_PARAMETERS
        }
        files = params_files(sys.argv)
        for warning in params_file_warnings(files, node.get_fully_qualified_name()):
            self.log.warning(warning)
        flat = dict(overrides)
        if not any(k.startswith('robot.') for k in overrides):
            defaults, path = default_robot_parameters()
            self.default_robot = path
            flat = {**defaults, **overrides}
            hint = (
                'the --params-file given has no robot.* parameters for this node'
                if files
                else 'pass --params-file to use yours'
            )
            self.log.info(
                f'no robot.* parameters given: starting on the embedded default robot '
                f"'{defaults.get('robot.name', DEFAULT_ROBOT)}' ({path}); {hint}"
            )
        return flat

    def _declare(self) -> dict:
        """
        Declare every parameter, with its descriptor.

        Warns about files and names that contribute nothing. Returns the flat parameters the
        model is built from.
        """
        node = self.node
        flat = self._startup_values()
        joints = flat.get('robot.joints') or []
        joints = list(joints) if isinstance(joints, (list, tuple)) else []
        for warning in unknown_parameter_warnings(flat, joints):
            self.log.warning(warning)
        for k, v in {**SETTINGS_DEFAULTS, **MODEL_DEFAULTS}.items():
            flat.setdefault(k, list(v) if isinstance(v, tuple) else v)
        for name, value in flat.items():
            if not node.has_parameter(name) and known_parameter(name, joints):
                self._declare_one(name, value)
        # per-joint lists not given (armature, ...): declared empty, so that list, get and
        # describe answer for them, but kept out of the model's parameters ("not given")
        for row in MODEL_PARAMETERS:
            if row.writable and row.length == 0 and not node.has_parameter(row.name):
                self._declare_one(row.name, [])
                self._empty_rows.add(row.name)
        return flat

    def _declare_one(self, name: str, value) -> None:
        spec = parameter_spec(name) if name not in ROS_PARAMETERS else None
        if spec is None or value is None:
            return
        try:
            check_parameter(name, value)
            ranged = True
        except ModelError:
            ranged = False  # configure reports it (the lifecycle node may be fixed first)
        structure_read_only = self.core.structure_read_only
        read_only = name in STARTUP_ONLY or (not spec.writable and structure_read_only)
        d = descriptor(spec, name, read_only=read_only, ranged=ranged)
        if isinstance(value, (list, tuple)) and not value:
            # an empty list has no type of its own: declared with the row's array type, then
            # set (an uninitialised parameter makes get_parameters, i.e. ros2 param dump, fail
            # for the whole request, and ros2 param get says "not set"), then made read-only
            kind = _ARRAY_TYPES[spec.kind]
            typed = _copy(d, read_only=False, dynamic_typing=False)
            self.node.declare_parameter(name, kind, typed)
            self.node.set_parameters([Parameter(name, kind, [])])
            self.node.set_descriptor(name, _copy(typed, read_only=read_only, type=kind.value))
            return
        self.node.declare_parameter(name, value, d)

    def publish_joint_order(self, model) -> None:
        """``robot.joints`` = ``model``'s joint order, read-only, whatever the source."""
        names = list(model.joint_names)
        name = 'robot.joints'
        spec = parameter_spec(name)
        d = descriptor(spec, name, read_only=self.core.structure_read_only)
        self._internal = True
        try:
            if not self.node.has_parameter(name):
                self.node.declare_parameter(name, names, d)
            elif list(self.node.get_parameter(name).value) != names:
                # read-only for everybody else; rclpy's own route for new descriptors
                self.node._set_parameters_atomically_common(
                    [Parameter(name, value=names)], descriptors={name: d}
                )
        finally:
            self._internal = False

    def on_set(self, params: list[Parameter]) -> SetParametersResult:
        """Validate a set and keep what it proposes for :meth:`post_set` (on-set callback)."""
        if self._internal:
            return SetParametersResult(successful=True)
        changes = {
            p.name: (None if p.type_ == Parameter.Type.NOT_SET else _plain(p.value))
            for p in params
        }
        changes = {
            k: v
            for k, v in changes.items()
            if k not in ROS_PARAMETERS and not self._repeats(k, v)
        }
        if not changes:  # nothing new (e.g. ros2 param load of a dump): nothing to rebuild
            return SetParametersResult(successful=True)
        try:
            for name, value in changes.items():
                check_runtime_change(name)  # robot.description_file: never from a peer
                if value is not None:
                    check_parameter(name, value)  # types and ranges, naming the given type
        except ModelError as exc:
            self.log.warning(f'parameter change rejected: {exc}')
            return SetParametersResult(successful=False, reason=str(exc))
        logic = self.core.logic
        if logic is None:  # unconfigured lifecycle node: configure validates the rest
            self._pending = ('flat', changes)
            return SetParametersResult(successful=True)
        try:
            proposal = logic.propose(changes, lifecycle=not self.core.structure_read_only)
        except ModelError as exc:
            reason = clip(str(exc))  # the value in it may be a 10^6-element array
            self._parameters_rejected(logic, exc.key, reason)
            return SetParametersResult(successful=False, reason=reason)
        self._pending = ('proposal', proposal)
        return SetParametersResult(successful=True)

    def _repeats(self, name: str, value) -> bool:
        """Tell whether a set leaves ``name`` as it is (a dump loaded back, an empty row)."""
        if name in self.flat:
            return _unchanged(value, self.flat[name])
        return name in self._empty_rows and isinstance(value, (list, tuple)) and not value

    def post_set(self, params: list[Parameter]) -> None:
        """Apply what :meth:`on_set` accepted (post-set callback, under the core's lock)."""
        pending, self._pending = self._pending, None
        if pending is None:
            return
        kind, value = pending
        if kind == 'flat':
            self.flat.update(value)
            return
        self.core.logic.apply(value)  # one assignment each: the next message sees all of it
        self.flat = dict(value.flat)
        names = [p.name for p in params]
        self.log.info(f'parameters applied: {clip_items(names, len(names))}')

    def _parameters_rejected(self, logic, key: str, reason: str) -> None:
        """
        Log a rejected parameter set, rate-limited.

        Log a rejected parameter set at most once per second per parameter section (a
        bounded set of keys, whatever names the sets carry), like rejected messages.
        """
        reason_key = logic.parameter_reason(key)
        ok, suppressed = logic.limiter.allow(reason_key, time.monotonic())
        if ok:
            more = f' (+{suppressed} more since the last report)' if suppressed else ''
            self.log.warning(f'parameter change rejected: {reason}{more}')
