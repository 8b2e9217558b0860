"""
The inverse-dynamics node, ROS-free: settings, input validation, logic, diagnostics.

Only :mod:`newton_euler_ros.node.ros` imports rclpy. The names below are the public API of
the node logic (each defined in the module named in its docstring).
"""

from .diagnostics import ERROR
from .diagnostics import mass_matrix_stats
from .diagnostics import MassMatrixStats
from .diagnostics import OK
from .diagnostics import RateLimiter
from .diagnostics import WARN
from .inputs import JointStateMerger
from .inputs import Rejected
from .inputs import REJECTION_REASONS
from .inputs import validate_accelerations
from .inputs import validate_reference
from .inputs import validate_wrench
from .logic import InverseDynamicsLogic
from .logic import Outputs
from .logic import Proposal
from .settings import READONLY_SETTINGS
from .settings import Setting
from .settings import SETTINGS
from .settings import Settings
from .settings import SETTINGS_DEFAULTS
from .settings import settings_from_parameters
from .settings import WRITABLE_SETTINGS

__all__ = [
    'ERROR',
    'OK',
    'WARN',
    'MassMatrixStats',
    'RateLimiter',
    'mass_matrix_stats',
    'REJECTION_REASONS',
    'JointStateMerger',
    'Rejected',
    'validate_accelerations',
    'validate_reference',
    'validate_wrench',
    'InverseDynamicsLogic',
    'Outputs',
    'Proposal',
    'READONLY_SETTINGS',
    'SETTINGS',
    'SETTINGS_DEFAULTS',
    'WRITABLE_SETTINGS',
    'Setting',
    'Settings',
    'settings_from_parameters',
]
