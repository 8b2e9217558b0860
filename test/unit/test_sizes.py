"""
Every module of the package reads at once: at most 600 lines a file, 80 lines a function.

Measured with :mod:`ast` on every file under ``newton_euler_ros/``: a file's lines, and a
function's (or method's, nested ones too) from its ``def`` to its last line, docstring
included. ``doc/development.md`` ("Sizes") states the same limits; change both together.
"""

import ast

from helpers import ROOT
import pytest

PACKAGE = ROOT / 'newton_euler_ros'
#: the longest file [lines]
MAX_FILE_LINES = 600
#: the longest function [lines, from ``def`` to its last line]
MAX_FUNCTION_LINES = 80
#: files and functions allowed to be longer, path (or ``path::qualified.name``) -> why (none
#: now). The test fails on an entry that no longer exceeds its limit, so the list only
#: shrinks. The kernels' unrolled arithmetic (``_kernels/``) needs no entry.
OVER_THE_LIMIT: dict = {}


def _functions(tree: ast.AST, prefix: str = ''):
    """Yield ``(qualified name, lines)`` of every function and method of ``tree``."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield prefix + node.name, node.end_lineno - node.lineno + 1
            yield from _functions(node, f'{prefix}{node.name}.')
        elif isinstance(node, ast.ClassDef):
            yield from _functions(node, f'{prefix}{node.name}.')
        else:
            yield from _functions(node, prefix)


def _sizes() -> dict:
    """``{'path': lines, 'path::function': lines}`` of every file and function of the package."""
    sizes = {}
    for path in sorted(PACKAGE.rglob('*.py')):
        name = path.relative_to(PACKAGE).as_posix()
        text = path.read_text(encoding='utf-8')
        sizes[name] = len(text.splitlines())
        for function, lines in _functions(ast.parse(text, str(path))):
            sizes[f'{name}::{function}'] = lines
    return sizes


SIZES = _sizes()


def _limit(key: str) -> int:
    return MAX_FUNCTION_LINES if '::' in key else MAX_FILE_LINES


def _too_long() -> dict:
    return {key: lines for key, lines in SIZES.items() if lines > _limit(key)}


def test_no_file_or_function_is_over_its_limit():
    over = {key: lines for key, lines in _too_long().items() if key not in OVER_THE_LIMIT}
    detail = [f'{key}: {lines} lines (limit {_limit(key)})' for key, lines in sorted(over.items())]
    assert not detail, 'too long to read at once:\n' + '\n'.join(detail)


def test_every_allowed_entry_is_still_over_its_limit():
    fits = sorted(key for key in OVER_THE_LIMIT if SIZES.get(key, 0) <= _limit(key))
    assert not fits, f'within the limit now (or gone), remove from OVER_THE_LIMIT: {fits}'


@pytest.mark.parametrize(
    'source, expected',
    [
        ('def f():\n    pass\n', {'f': 2}),
        ('class A:\n    def m(self):\n        def g():\n            pass\n',
         {'A.m': 3, 'A.m.g': 2}),
        ('if True:\n    async def h():\n        pass\n', {'h': 2}),
    ],
)
def test_the_counter_finds_every_function(source, expected):
    assert dict(_functions(ast.parse(source))) == expected
