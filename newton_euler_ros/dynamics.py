"""
Public dynamics API: the reference's equations of motion for a :class:`RobotModel`.

Units: joint positions [rad | m], velocities [rad/s | m/s], accelerations [rad/s² | m/s²],
torques/forces [N·m | N] (revolute | prismatic), in the model's joint order
(``model.joint_names``). Sections cited as ``doc/equations.md §N`` are those of the
package's own equation document.

Every dynamics function accepts one state (arrays of shape ``(n,)``, lists too) or a batch
(shape ``(N, n)``) and returns the matching shape. Wrong shapes or non-finite values raise
``ValueError`` naming the argument and the joint.

The functions live in :mod:`~newton_euler_ros.joint_space` (``τ``, ``M``, ``G``, ``V``, friction,
Coriolis, forward dynamics, energies), :mod:`~newton_euler_ros.kinematics` (forward kinematics,
Jacobians), :mod:`~newton_euler_ros.cartesian` (Cartesian dynamics), with their input checks in
:mod:`~newton_euler_ros.kernel_inputs`; this module is the one to import.

Structure (doc/equations.md §6)::

    τ = M(Θ) Θ̈ + V(Θ, Θ̇) + G(Θ) + F(Θ, Θ̇) + Jᵀ(Θ) F_contact
"""

from __future__ import annotations

from . import _backend
from . import _kernels  # noqa: F401 (benchmarks/run.py reads dynamics._kernels)
from .cartesian import cartesian_dynamics
from .joint_space import contact_torques
from .joint_space import coriolis_centrifugal
from .joint_space import coriolis_matrix
from .joint_space import forward_dynamics
from .joint_space import friction_of  # noqa: F401 (called as dynamics.<name>)
from .joint_space import friction_torques
from .joint_space import gravity_torques
from .joint_space import inverse_dynamics
from .joint_space import kinetic_energy
from .joint_space import mass_matrix
from .joint_space import potential_energy
from .joint_space import velocity_torques
from .kernel_inputs import checked_array  # noqa: F401 (called as dynamics.<name>)
from .kernel_inputs import checked_state  # noqa: F401 (called as dynamics.<name>)
from .kernel_inputs import compiled_batch_args  # noqa: F401 (called as dynamics.<name>)
from .kernel_inputs import FRICTION_ID_ROW  # noqa: F401 (called as dynamics.<name>)
from .kernel_inputs import ID_ROW  # noqa: F401 (called as dynamics.<name>)
from .kernel_inputs import plain_args  # noqa: F401 (called as dynamics.<name>)
from .kernel_inputs import vector_args  # noqa: F401 (called as dynamics.<name>)
from .kinematics import forward_kinematics
from .kinematics import frames  # noqa: F401 (called as dynamics.<name>)
from .kinematics import jacobian
from .kinematics import jacobian_derivative

__all__ = [
    'inverse_dynamics',
    'gravity_torques',
    'velocity_torques',
    'mass_matrix',
    'friction_torques',
    'contact_torques',
    'coriolis_centrifugal',
    'coriolis_matrix',
    'forward_dynamics',
    'forward_kinematics',
    'jacobian',
    'jacobian_derivative',
    'cartesian_dynamics',
    'kinetic_energy',
    'potential_energy',
    'warmup',
    'jit_status',
]

warmup = _backend.warmup
jit_status = _backend.jit_status
