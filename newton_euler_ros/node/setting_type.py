"""
The :class:`Setting` type: one parameter row (name, default, type, range, description).

A row checks a value (:meth:`Setting.check`: numbers take integers or doubles only; a type
error names the type given) and names its ROS type. The node's rows are the tables of
:mod:`newton_euler_ros.node.settings` (node settings) and
:mod:`newton_euler_ros.node.model_schema` (the robot model's parameters).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

from ..model import ModelError

__all__ = ['Setting', 'kind_ok', 'numeric_list_from_text', 'type_of']


@dataclass(frozen=True)
class Setting:
    """One parameter (a row of ``SETTINGS`` or ``MODEL_PARAMETERS``)."""

    name: str  #: ROS parameter name (``<joint>``: any model joint in MODEL_PARAMETERS)
    default: Any
    kind: type  #: bool, int, float or str (of the items, for an array)
    writable: bool  #: accepted by a running node (SetParameters)
    description: str  #: one line, units in brackets
    minimum: float | None = None  #: numeric range (inclusive), of every item of an array
    maximum: float | None = None
    choices: tuple = ()  #: allowed strings (empty: any)
    length: int | None = None  #: None: a scalar; 0: an array of any length; n: exactly n items
    attribute: str = ''  #: the attribute in :class:`Settings` when the last part is taken

    @property
    def field(self) -> str:
        """Attribute name in :class:`Settings` (``robot.root_link`` -> ``root_link``)."""
        return self.attribute or self.name.rsplit('.', 1)[-1]

    @property
    def type_name(self) -> str:
        """ROS type as the docs show it: ``double``, ``double[3]``, ``string[]``, ..."""
        base = _TYPE_NAMES[self.kind]
        if self.length is None:
            return base
        return f"{base}[{self.length or ''}]"

    def check(self, value) -> Any:
        """
        Convert ``value`` to the setting's type (a tuple for an array).

        Raises :class:`ModelError` naming the parameter and the type or value given.
        """
        if self.length is None:
            return self._item(value)
        if isinstance(value, (str, bytes, bool, int, float)) or not hasattr(value, '__len__'):
            hint = _MIXED_LIST_HINT if isinstance(value, str) and self.kind is float else ''
            raise ModelError(
                self.name, f'expected {self._expected()}, got {_given(value)}{hint}'
            )
        items = list(value)
        if self.length and len(items) != self.length:
            raise ModelError(
                self.name, f'expected {self._expected()}, got {len(items)} values'
            )
        if not all(kind_ok(self.kind, v) for v in items):
            raise ModelError(self.name, f'expected {self._expected()}, got {_given(value)}')
        return tuple(self._item(v, f'[{i}]') for i, v in enumerate(items))

    def _expected(self) -> str:
        what = {bool: 'true or false', int: 'an integer', float: 'a number', str: 'a string'}
        if self.length is None:
            return f'{what[self.kind]} {self._range_text()}'.rstrip()
        count = f'{self.length} ' if self.length else ''
        items = {float: 'numbers', int: 'integers', str: 'strings', bool: 'booleans'}[self.kind]
        return f'an array of {count}{items} {self._range_text()}'.rstrip()

    def _item(self, value, where: str = '') -> Any:
        if not kind_ok(self.kind, value):
            raise ModelError(self.name, f'expected {self._expected()}, got {_given(value)}')
        if self.kind is str:
            if self.choices and value not in self.choices:
                raise ModelError(
                    self.name, f"expected {' or '.join(self.choices)}, got {_preview(value)}"
                )
            return value
        if self.kind is bool:
            return value
        number = float(value)
        if not math.isfinite(number) or not self._in_range(number):
            raise ModelError(
                self.name,
                f'expected {self._expected()}, got {_preview(value)}'
                + (f' at {where}' if where else ''),
            )
        return value if self.kind is int else number

    def _in_range(self, v) -> bool:
        lo, hi = self.minimum, self.maximum
        return (lo is None or v >= lo) and (hi is None or v <= hi)

    def _range_text(self) -> str:
        parts = []
        if self.minimum is not None:
            parts.append(f'>= {self.minimum:g}')
        if self.maximum is not None:
            parts.append(f'<= {self.maximum:g}')
        return ' and '.join(parts)


_TYPE_NAMES = {bool: 'bool', int: 'integer', float: 'double', str: 'string'}


def kind_ok(kind: type, value) -> bool:
    """Integer or double for numbers (never bool, bytes or str), exact types otherwise."""
    if kind is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, kind)


#: said when a string arrives for a numeric array (and is not a list of numbers)
_MIXED_LIST_HINT = (
    '; write every number as a double, e.g. [0.0, 0.0, 0.1] (ros2 param set makes a list '
    'that mixes integers and doubles a string)'
)
#: characters of a string read as a numeric list at most (a per-joint list is far shorter)
_NUMERIC_TEXT_CHARS = 100_000


def numeric_list_from_text(text) -> tuple[float, ...] | None:
    """
    Read ``'[0, 0, 0.1]'`` as ``(0.0, 0.0, 0.1)``; ``None`` unless it is a list of numbers.

    What ``ros2 param set`` sends for a list mixing integers and doubles. JSON, so the cost
    is linear; longer than 100,000 characters: ``None``. Range and length are checked later.
    """
    import json

    if not isinstance(text, str) or len(text) > _NUMERIC_TEXT_CHARS:
        return None
    if not text.strip().startswith('['):
        return None
    try:
        items = json.loads(text)
    except ValueError:
        return None
    if not isinstance(items, list) or not all(kind_ok(float, v) for v in items):
        return None
    return tuple(float(v) for v in items)


def type_of(value) -> str:
    """Name the ROS parameter type of a value: ``double``, ``string``, ``byte array``, ..."""
    for kind, name in ((bool, 'bool'), (bytes, 'byte'), (str, 'string')):
        if isinstance(value, kind):
            return name
    if isinstance(value, int):
        return 'integer'
    if isinstance(value, float):
        return 'double'
    try:
        items = list(value)
    except TypeError:
        return type(value).__name__
    if not items:
        return 'empty array'
    first = type_of(items[0])
    same = all(type_of(v) == first for v in items)
    return f'{first} array' if same else 'mixed array'


def _preview(value, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else f'{text[:limit]}... ({len(text)} characters)'


def _given(value) -> str:
    """Describe what was given, for a type error: ``a string ('[0, 0, 0.1]')``, ..."""
    kind = type_of(value)
    article = 'an' if kind[0] in 'aeiou' else 'a'
    if kind in ('string', 'integer', 'double', 'bool'):
        return f'{article} {kind} ({_preview(value)})'
    return f'{article} {kind}'
