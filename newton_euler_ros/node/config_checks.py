"""
Loud configuration, without ROS: what the node warns about at startup.

* :func:`params_file_warnings` -- a ``--params-file`` on the command line that has no entry
  for this node (the WARN names the node names it has): without it a misspelt node name
  silently started the embedded default robot.
* :func:`unknown_parameter_warnings` -- parameters that are neither a node setting nor part
  of the model schema, each with the closest valid name (difflib); they are not declared.
"""

from __future__ import annotations

import re
from typing import Iterable, Sequence

from .settings import closest_parameter
from .settings import known_parameter

__all__ = [
    'params_files',
    'entry_matches',
    'params_file_warnings',
    'unknown_parameter_warnings',
]

#: parameter name prefixes rclpy/rcl handle themselves
_ROS_PREFIXES = ('qos_overrides.',)


def params_files(argv: Sequence[str]) -> list[str]:
    """Return the ``--params-file`` paths among the ``--ros-args`` of a command line."""
    files, in_ros = [], False
    for i, arg in enumerate(argv):
        if arg == '--ros-args':
            in_ros = True
        elif arg == '--':
            in_ros = False
        elif in_ros and arg == '--params-file' and i + 1 < len(argv):
            files.append(argv[i + 1])
    return files


def entry_matches(entry: str, node_fqn: str) -> bool:
    """
    Tell whether a params-file entry applies to the node ``node_fqn`` (``/ns/name``).

    Entries (``/**``, ``/ns/*``, ``name``, ...) match as rcl matches them (``*``: one token,
    ``**``: any).
    """
    tokens = [t for t in entry.strip('/').split('/') if t]
    pattern = ''
    for token in tokens:
        if token == '**':
            pattern += '(/[^/]+)*'
        elif token == '*':
            pattern += '/[^/]+'
        else:
            pattern += '/' + re.escape(token)
    return re.fullmatch(pattern or '/', node_fqn) is not None


def params_file_warnings(paths: Iterable[str], node_fqn: str) -> list[str]:
    """One warning per params file that contributes nothing to ``node_fqn``."""
    import yaml

    warnings = []
    for path in paths:
        try:
            with open(path) as f:
                data = yaml.safe_load(f)
        except (OSError, yaml.YAMLError):
            continue  # rcl has already refused an unreadable file
        if not isinstance(data, dict):
            continue
        entries = [
            str(k) for k, v in data.items() if isinstance(v, dict) and 'ros__parameters' in v
        ]
        if not any(entry_matches(e, node_fqn) for e in entries):
            warnings.append(
                f'--params-file {path} has no entry for this node {node_fqn!r} (its entries: '
                f'{entries}); none of its parameters apply. Name the node as in the file '
                "(-r __node:=<name>), or use '/**:' in the file"
            )
    return warnings


def unknown_parameter_warnings(names: Iterable[str], joint_names: Sequence[str]) -> list[str]:
    """Return a warning per parameter the node does not know, with the closest valid name."""
    warnings = []
    for name in sorted(names):
        if name.startswith(_ROS_PREFIXES) or known_parameter(name, joint_names):
            continue
        close = closest_parameter(name, joint_names)
        hint = f"; did you mean '{close}'?" if close else ''
        warnings.append(f"unknown parameter '{name[:200]}' (ignored){hint}")
    return warnings
