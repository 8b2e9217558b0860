"""
The README and ``doc/`` name only what exists: files, links, topics and parameters.

Every relative link resolves; every repository path written in backticks exists (globs must
match something); every ``~/topic`` is one the node creates; every dotted parameter name of
the node's sections is a known parameter. A rename in the code that leaves a page behind
fails here, not in a new user's terminal.
"""

from __future__ import annotations

import functools
import glob
from pathlib import Path
import re

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = sorted([ROOT / 'README.md', *(ROOT / 'doc').glob('*.md')])

#: folders a backticked path may start with; other text in backticks is not a path
_PATH_ROOTS = ('doc/', 'config/', 'test/', 'scripts/', 'benchmarks/', 'newton_euler_ros/',
               'resource/', '.ci/')
#: package-relative paths (``node/logic.py``) are looked up under the package too
_PACKAGE = ROOT / 'newton_euler_ros'
_LINK = re.compile(r'\]\(([^)\s\'"]+)\)')
_CODE = re.compile(r'`([^`\n]+)`')
_TOPIC = re.compile(r'~/([A-Za-z_][A-Za-z0-9_/]*)')
#: the parameter sections of the node (doc/parameters.md); a dotted word starting with one
#: of these in backticks is a parameter name
_SECTIONS = ('robot.', 'payload.', 'friction.', 'contact.', 'external_torque.', 'trajectory.')


def _code_spans(page: Path) -> list[str]:
    text = page.read_text()
    text = re.sub(r'```.*?```', '', text, flags=re.S)  # code blocks: commands, not claims
    return _CODE.findall(text)


def _is_placeholder(text: str) -> bool:
    return any(c in text for c in '<>{}$') or '...' in text or '…' in text


def _exists(path: str, base: Path, *, folders=None) -> bool:
    """Tell whether ``path`` (a glob, or ``file.py::test_name``) names something that exists."""
    path, _, test_name = path.split('#')[0].partition('::')
    path = path.rstrip('/').rstrip('.,;:')
    if not path:
        return True
    for folder in folders or (base, ROOT, _PACKAGE):
        found = glob.glob(str(folder / path))
        if found and not test_name:
            return True
        if found and f'def {test_name.split("[")[0]}(' in Path(found[0]).read_text():
            return True
    return False


@pytest.mark.parametrize('page', PAGES, ids=lambda p: p.name)
def test_every_relative_link_resolves(page):
    text = re.sub(r'```.*?```', '', page.read_text(), flags=re.S)
    broken = [
        link for link in _LINK.findall(text)
        if not re.match(r'[a-z]+:', link) and not link.startswith('#')
        and not _exists(link, page.parent, folders=(page.parent,))  # as a browser resolves it
    ]
    assert not broken, f'{page.name}: links to files that do not exist: {broken}'


@pytest.mark.parametrize('page', PAGES, ids=lambda p: p.name)
def test_every_repository_path_in_backticks_exists(page):
    missing = []
    for span in _code_spans(page):
        for word in span.split():
            word = word.split(':=')[-1].strip('"\'(),')
            if word.startswith(_PATH_ROOTS) and not _is_placeholder(word):
                if not _exists(word, ROOT):
                    missing.append(word)
    assert not missing, f'{page.name}: paths that are not in the repository: {missing}'


#: the services rclpy gives every node (parameters) and every lifecycle node
_RCLPY_SERVICES = {
    'describe_parameters', 'get_parameter_types', 'get_parameters', 'list_parameters',
    'set_parameters', 'set_parameters_atomically', 'change_state', 'get_state',
    'get_available_states', 'get_available_transitions', 'get_transition_graph',
}


@functools.lru_cache(maxsize=None)
def _node_topics() -> frozenset[str]:
    topics = set(_RCLPY_SERVICES)
    for source in (_PACKAGE / 'node').rglob('*.py'):
        topics.update(re.findall(r"'~/([A-Za-z0-9_/]+)'", source.read_text()))
    return frozenset(topics)


@pytest.mark.parametrize('page', PAGES, ids=lambda p: p.name)
def test_every_private_topic_is_one_the_node_creates(page):
    known = _node_topics()
    unknown = sorted({
        topic for span in _code_spans(page) for topic in _TOPIC.findall(span)
        if topic not in known and not _is_placeholder(span)
    })
    assert not unknown, f'{page.name}: topics the node does not create: {unknown}'


_FILE_ENDINGS = ('.urdf', '.xacro', '.yaml', '.py', '.md', '.csv', '.db3', '.mcap')


@functools.lru_cache(maxsize=None)
def _code_names() -> frozenset[str]:
    """Every dotted name quoted in the package's source: rejection reasons, keys."""
    names = set()
    for source in _PACKAGE.rglob('*.py'):
        names.update(re.findall(r"'([a-z_]+(?:\.[a-z_0-9]+)+)'", source.read_text()))
    return frozenset(names)


def _is_known(name: str) -> bool:
    import importlib

    from newton_euler_ros.node.settings import known_parameter
    from newton_euler_ros.node.settings import SETTINGS

    joints = ('joint1', 'joint2', 'joint3')
    if known_parameter(name, joints) or name in _code_names():
        return True
    if any(known_parameter(f'{name}.{key}', joints) for key in ('mass', 'joint1')):
        return True  # a group: robot.joint2, robot.locked_joints
    if any(s.name.startswith(name + '.') for s in SETTINGS):
        return True
    module, _, attribute = name.rpartition('.')
    try:  # a library name, e.g. external_torque.replay
        return hasattr(importlib.import_module(f'newton_euler_ros.{module}'), attribute)
    except ImportError:
        return False


@pytest.mark.parametrize('page', PAGES, ids=lambda p: p.name)
def test_every_parameter_name_is_a_known_parameter(page):
    unknown = set()
    for span in _code_spans(page):
        if ': ' in span:
            continue  # a quoted error message names the wrong key on purpose
        for word in re.split(r'[\s,\[\]()"\']+', span):
            name = word.split(':=')[0].split('=')[0].rstrip('.:;')
            if (name.startswith(_SECTIONS) and not _is_placeholder(name) and '*' not in name
                    and not name.endswith(_FILE_ENDINGS) and not _is_known(name)):
                unknown.add(name)
    assert not unknown, f'{page.name}: parameters the node does not have: {sorted(unknown)}'


def test_the_scan_finds_what_it_is_meant_to_find(tmp_path):
    """The scanners would see a wrong name: the checks are not vacuous."""
    page = tmp_path / 'page.md'
    page.write_text('Run `config/no_such.yaml` on `~/no_such_topic` with `payload.no_such`.\n')
    spans = _code_spans(page)
    assert 'config/no_such.yaml' in spans
    assert not _exists('config/no_such.yaml', ROOT)
    assert 'no_such_topic' not in _node_topics()
    assert {'feedforward', 'effort_command'} <= _node_topics()
    assert not _is_known('payload.no_such') and _is_known('payload.mass')
    this_test = 'test/unit/test_doc_references.py::test_the_scan_finds_what_it_is_meant_to_find'
    assert _exists(this_test, ROOT)
    assert not _exists('test/unit/test_doc_references.py::test_no_such_test', ROOT)
