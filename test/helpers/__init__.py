"""
Code shared by the tests: paths, the shipped models.

Sub-modules: :mod:`helpers.reference` (Pinocchio/KDL models of a RobotModel, random states),
:mod:`helpers.ros` (node processes and a probe node for the real-DDS tests),
:mod:`helpers.strategies` (hypothesis strategies for random robots),
:mod:`helpers.worked_example` (closed forms of the planar RR arm).
"""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CONFIG_DIR = ROOT / 'config'
SHIPPED = ('planar_rr', 'puma560', 'panda', 'stanford')


def load(name):
    """Load the shipped config ``name`` as a RobotModel."""
    from newton_euler_ros.model import RobotModel

    return RobotModel.from_yaml(CONFIG_DIR / f'{name}.yaml')
