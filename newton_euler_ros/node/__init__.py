"""The inverse-dynamics node, ROS-free: settings, input validation, logic, diagnostics.

Only :mod:`newton_euler_ros.node.ros` imports rclpy. The names below are the public API of
the node logic (each defined in the module named in its docstring).
"""
from .diagnostics import ERROR, OK, WARN, MassMatrixStats, RateLimiter, mass_matrix_stats
from .inputs import (REJECTION_REASONS, JointStateMerger, Rejected, validate_accelerations,
                     validate_reference, validate_wrench)
from .logic import InverseDynamicsLogic, Outputs, Proposal
from .settings import (READONLY_SETTINGS, SETTINGS, SETTINGS_DEFAULTS, WRITABLE_SETTINGS, Setting,
                       Settings, settings_from_parameters)

__all__ = [
    'ERROR', 'OK', 'WARN', 'MassMatrixStats', 'RateLimiter', 'mass_matrix_stats',
    'REJECTION_REASONS', 'JointStateMerger', 'Rejected', 'validate_accelerations',
    'validate_reference', 'validate_wrench', 'InverseDynamicsLogic', 'Outputs', 'Proposal',
    'READONLY_SETTINGS', 'SETTINGS', 'SETTINGS_DEFAULTS', 'WRITABLE_SETTINGS', 'Setting',
    'Settings', 'settings_from_parameters',
]
