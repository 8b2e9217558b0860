"""
The package's layers only point down, and no module uses another module's private name.

Every import of every module under ``newton_euler_ros/`` is read with :mod:`ast`: module level
and inside functions, ``import a.b`` and ``from .x import y`` alike. ``doc/development.md``
("Layers") states the same order and the same exceptions; change both together.
"""

import ast
from dataclasses import dataclass
import subprocess
import sys

from helpers import ROOT
import pytest

PACKAGE = 'newton_euler_ros'
#: the layers, lowest first. A module belongs to the longest prefix listed (``node.ros.core`` is
#: in ``node.ros``, ``node.logic`` in ``node``, ``identification.solve`` in ``offline``);
#: ``__init__`` is the package's own ``__init__.py``. A module may import its own layer and the
#: layers before it.
LAYERS = (
    ('kernels', ('_kernels', '_jit', '_backend', 'warm_cache')),
    ('foundations', ('__init__', 'inertia', 'transforms', 'configs', 'bounded_text')),
    ('model', ('model_parts', 'model')),
    ('urdf', ('urdf_tree', 'description_file', 'urdf', 'xacro_child')),
    ('parameters', ('parameters', 'tip_parameters')),
    ('dynamics', ('kernel_inputs', 'fast_paths', 'kinematics', 'joint_space', 'cartesian',
                  'dynamics', 'joint_states', 'base_motion')),
    (
        'offline',
        (
            'observer',
            'external_torque',
            'ft_sensor',
            'identification',
            'symbolic',
            'trajectory_io',
            'plotting',
        ),
    ),
    ('node', ('node',)),
    ('node.ros', ('node.ros',)),
    ('cli', ('cli',)),
)
#: the arrows up that stay, ``(importer, imported, function)`` -> why: convenience
#: constructors of the model import their loader inside the function (the loaders build a
#: ``RobotModel``, so the model cannot import them at module level)
DOCUMENTED_UP = {
    ('model', 'parameters', 'RobotModel.from_parameters'): 'constructor from a parameter dict',
    ('model', 'parameters', 'RobotModel.from_yaml'): 'constructor from a parameter file',
    ('model', 'urdf', 'RobotModel.from_urdf'): 'constructor from URDF text',
    ('model', 'urdf', 'RobotModel.from_description_file'): 'constructor from a URDF/xacro file',
    ('model', 'urdf', 'RobotModel.to_urdf'): 'the URDF writer, next to the reader',
}
#: arrows up and private names still in modules that are being reorganized in parallel work:
#: ``(importer, imported, name)``, ``name`` ``None`` for a layer arrow; ``importer`` covers its
#: submodules too (``cli`` covers ``cli.effort``). Remove an entry when its module is fixed
#: (the test fails on an entry that no longer matches anything).
PENDING: set = set()
#: top-level packages only ``node.ros`` may import (the rest of the package runs without ROS)
ROS_PACKAGES = ('rclpy', 'rcl_interfaces', 'builtin_interfaces', 'rosidl_runtime_py')


@dataclass(frozen=True)
class Use:
    """One import (or ``module._name`` attribute) of ``importer``, at ``line``."""

    importer: str
    imported: str  # a module of the package ('node.logic') or a top-level package ('numpy')
    name: str | None  # the name taken from it (None: the module itself)
    function: str  # qualified name of the enclosing function ('' at module level)
    line: int


def _modules() -> dict:
    """``{'node.logic': path, '__init__': path, ...}``: every module of the package."""
    found = {}
    for path in sorted((ROOT / PACKAGE).rglob('*.py')):
        parts = path.relative_to(ROOT / PACKAGE).with_suffix('').parts
        if parts[-1] == '__init__' and len(parts) > 1:
            parts = parts[:-1]
        found['.'.join(parts)] = path
    return found


MODULES = _modules()


def _absolute(dotted: str) -> str | None:
    """Return the package module ``newton_euler_ros.x.y`` names (``'x.y'``) or None."""
    if dotted == PACKAGE:
        return '__init__'
    if dotted.startswith(PACKAGE + '.'):
        return dotted[len(PACKAGE) + 1:]
    return None


def _package_of(module: str) -> list:
    """Return the dotted parts of the package ``module``'s relative imports start from."""
    if module == '__init__':
        return [PACKAGE]
    parts = [PACKAGE, *module.split('.')]
    return parts if MODULES[module].name == '__init__.py' else parts[:-1]


class _Imports(ast.NodeVisitor):
    """Collects the :class:`Use` records of one module, with the enclosing function."""

    def __init__(self, module: str):
        self.module = module
        self.scope: list = []
        self.uses: list = []
        self.aliases: dict = {}  # local name -> package module it is bound to

    def _scoped(self, node):
        self.scope.append(node.name)
        self.generic_visit(node)
        self.scope.pop()

    visit_FunctionDef = visit_AsyncFunctionDef = visit_ClassDef = _scoped

    def _use(self, node, imported: str, name: str | None):
        function = '.'.join(self.scope)
        self.uses.append(Use(self.module, imported, name, function, node.lineno))

    def visit_Import(self, node):
        for alias in node.names:
            target = _absolute(alias.name)
            if target is None:
                self._use(node, alias.name.split('.')[0], None)
                continue
            self._use(node, target, None)
            if alias.asname:
                self.aliases[alias.asname] = target

    def visit_ImportFrom(self, node):
        if node.level:
            base = _package_of(self.module)[: len(_package_of(self.module)) - node.level + 1]
            dotted = '.'.join(base + ([node.module] if node.module else []))
        else:
            dotted = node.module
        target = _absolute(dotted)
        if target is None:
            self._use(node, dotted.split('.')[0], None)
            return
        for alias in node.names:
            sub = alias.name if target == '__init__' else f'{target}.{alias.name}'
            if sub in MODULES:  # ``from . import dynamics``: the module itself
                self._use(node, sub, None)
                self.aliases[alias.asname or alias.name] = sub
            else:
                self._use(node, target, alias.name)

    def visit_Attribute(self, node):
        if isinstance(node.value, ast.Name) and node.value.id in self.aliases:
            target = self.aliases[node.value.id]
            sub = f'{target}.{node.attr}'
            if node.attr.startswith('_') and sub not in MODULES:
                self._use(node, target, node.attr)
        self.generic_visit(node)


def _uses() -> list:
    uses = []
    for module, path in MODULES.items():
        visitor = _Imports(module)
        visitor.visit(ast.parse(path.read_text(encoding='utf-8'), str(path)))
        uses += visitor.uses
    return uses


USES = _uses()


def layer_of(module: str) -> int | None:
    """Index in :data:`LAYERS` of the longest prefix that ``module`` starts with (or None)."""
    best, best_len = None, -1
    for index, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            inside = module == prefix or module.startswith(prefix + '.')
            if inside and len(prefix) > best_len:
                best, best_len = index, len(prefix)
    return best


def _private(name: str | None) -> bool:
    return bool(name) and name.startswith('_') and not name.startswith('__')


def _private_module_outside(use: Use) -> bool:
    """Tell a private module (``identification._optional``) imported from outside its package."""
    if use.imported not in MODULES:
        return False
    parts = use.imported.split('.')
    for depth, part in enumerate(parts):
        if _private(part):
            owner = '.'.join(parts[:depth])
            inside = not owner or use.importer == owner or use.importer.startswith(owner + '.')
            if not inside:
                return True
    return False


def _up_arrows() -> list:
    found = []
    for use in USES:
        if use.imported not in MODULES or use.imported == use.importer:
            continue
        if layer_of(use.imported) <= layer_of(use.importer):
            continue
        if (use.importer, use.imported, use.function) in DOCUMENTED_UP:
            continue
        found.append(use)
    return found


def _private_uses() -> list:
    return [
        use
        for use in USES
        if use.imported in MODULES and (_private(use.name) or _private_module_outside(use))
    ]


def _where(use: Use) -> str:
    name = f'.{use.name}' if use.name else ''
    inside = f' (in {use.function})' if use.function else ''
    return f'{use.importer}:{use.line}{inside} -> {use.imported}{name}'


def _pending_entry(use: Use, name) -> tuple | None:
    """Return the :data:`PENDING` entry that allows ``use`` (``name``: None for an arrow)."""
    for entry in PENDING:
        importer, imported, allowed = entry
        inside = use.importer == importer or use.importer.startswith(importer + '.')
        if inside and use.imported == imported and allowed == name:
            return entry
    return None


def _pending(use: Use, name) -> bool:
    return _pending_entry(use, name) is not None


def test_every_module_has_a_layer():
    unplaced = sorted(m for m in MODULES if layer_of(m) is None)
    assert not unplaced, f'modules in no layer of LAYERS (and doc/development.md): {unplaced}'


def test_no_import_runs_up_the_layers():
    up = [u for u in _up_arrows() if not _pending(u, None)]
    names = [name for name, _ in LAYERS]
    detail = [
        f'{_where(u)}: {names[layer_of(u.importer)]} imports {names[layer_of(u.imported)]}'
        for u in up
    ]
    assert not detail, 'imports up the layer order:\n' + '\n'.join(detail)


def test_no_module_uses_another_modules_private_name():
    private = [u for u in _private_uses() if not _pending(u, u.name)]
    detail = [_where(u) for u in private]
    assert not detail, 'private names used across modules:\n' + '\n'.join(detail)


def test_only_node_ros_imports_ros():
    ros = layer_of('node.ros')
    found = [
        _where(u)
        for u in USES
        if u.imported not in MODULES
        and (u.imported in ROS_PACKAGES or u.imported.endswith(('_msgs', '_srvs')))
        and layer_of(u.importer) != ros
    ]
    assert not found, 'ROS imported outside node.ros:\n' + '\n'.join(found)


def test_pending_entries_still_match_something():
    matched = {_pending_entry(u, u.name) for u in _private_uses()}
    matched |= {_pending_entry(u, None) for u in _up_arrows()}
    stale = sorted(PENDING - matched, key=str)
    assert not stale, f'fixed, remove from PENDING: {stale}'


def test_documented_exceptions_are_still_used():
    used = {(u.importer, u.imported, u.function) for u in USES}
    stale = sorted(set(DOCUMENTED_UP) - used)
    assert not stale, f'no longer imported there, remove from DOCUMENTED_UP: {stale}'


# the checker itself, on small sources: a rule that cannot fail checks nothing
@pytest.mark.parametrize(
    'module, source, expected',
    [
        ('dynamics', 'from .node.logic import X\n', ('node.logic', 'X', '')),
        ('dynamics', 'def f():\n    from .node import logic\n', ('node.logic', None, 'f')),
        ('model', 'import newton_euler_ros.cli as c\n', ('cli', None, '')),
        ('identification.sources', 'from ..node.inputs import _x\n', ('node.inputs', '_x', '')),
        ('observer', 'from . import dynamics\ndynamics._x\n', ('dynamics', '_x', '')),
    ],
)
def test_the_reader_finds_imports_at_every_scope(module, source, expected):
    visitor = _Imports(module)
    visitor.visit(ast.parse(source))
    got = [(u.imported, u.name, u.function) for u in visitor.uses]
    assert expected in got


def test_the_rules_flag_an_arrow_up_and_a_private_name():
    assert layer_of('node.ros.core') > layer_of('node.logic') > layer_of('identification.solve')
    assert layer_of('dynamics') < layer_of('identification.sources') < layer_of('node.inputs')
    assert layer_of('joint_states') < layer_of('identification.sources')
    assert _private_module_outside(Use('node.logic', 'identification._optional', None, '', 1))
    assert not _private_module_outside(Use('identification.base', 'identification._optional',
                                           None, '', 1))
    assert not _private_module_outside(Use('node.logic', '_kernels', None, '', 1))


def test_importing_identification_loads_no_node_module():
    # the bag reader merges joint states with the node's rules; they live below both
    loaded = subprocess.check_output(
        [
            sys.executable,
            '-c',
            'import sys, newton_euler_ros.identification.streaming as s; '
            "print(sorted(m for m in sys.modules if m.startswith('newton_euler_ros.node')))",
        ],
        cwd=ROOT,
        text=True,
        timeout=120,
    )
    assert loaded.strip() == '[]'
