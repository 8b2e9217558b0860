"""
Locate the shipped robot configs (``config/*.yaml``).

Installed with colcon they live in ``share/newton_euler_ros/config`` (found through the ament
index, or ``AMENT_PREFIX_PATH``); from a source checkout or an editable install, in the
repository's ``config/`` folder.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ['config_dir', 'config_path', 'DEFAULT_ROBOT']

#: the embedded default robot the node starts on without a params file
DEFAULT_ROBOT = 'panda'


def _candidates():
    here = Path(__file__).resolve().parent
    yield here.parent / 'config'  # source checkout / editable install
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            yield Path(prefix) / 'share' / 'newton_euler_ros' / 'config'
    # installed layout: <prefix>/lib/pythonX.Y/site-packages/newton_euler_ros -> <prefix>/share
    for parent in here.parents:
        yield parent / 'share' / 'newton_euler_ros' / 'config'


def config_dir() -> Path:
    """Return the folder holding the shipped configs."""
    for c in _candidates():
        if (c / f'{DEFAULT_ROBOT}.yaml').is_file():
            return c
    raise FileNotFoundError('newton_euler_ros: shipped config/ folder not found')


def config_path(name: str) -> Path:
    """Path of a shipped config by robot name (``"panda"``) or file name (``"panda.yaml"``)."""
    p = Path(name)
    if p.suffix != '.yaml':
        p = p.with_suffix('.yaml')
    path = config_dir() / p.name
    if not path.is_file():
        available = sorted(x.stem for x in config_dir().glob('*.yaml'))
        raise FileNotFoundError(f'no shipped config {name!r} (available: {available})')
    return path
