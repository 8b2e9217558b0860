"""
The algorithms, written once in scalar arithmetic: one module per algorithm.

Every kernel uses only ``+ - *``, indexing and loops over joints, with the joint angles
entering through precomputed ``c[i] = cos q_i`` and ``s[i] = sin q_i``. The same source
therefore runs

* on Python floats (the plain path),
* compiled by numba (:mod:`newton_euler_ros._backend` loads a second copy of this package and
  ``njit``-s every function in it: the compiled path),
* on numpy arrays of shape ``(N,)`` per joint quantity (the vectorized batch path: each
  "scalar" is a whole batch), and
* on sympy expressions (:mod:`newton_euler_ros.symbolic`: the closed-form path).

Sections cited as ``doc/equations.md §N`` are those of the package's own equation document.

=================  =======================================================================
module             what
=================  =======================================================================
layout             the named columns of a kernel row, an ``ext`` vector, a model pack
spatial            cross products, joint rotations, world-frame spatial vectors
friction           joint friction: viscous, Coulomb, static with the velocity band
newton_euler       RNEA: the outward recursion (forward pass), the inward recursion
                   (backward pass), ``rnea``
mass_matrix        CRBA: composite bodies, ``crba``; the ``L D Lᵀ`` solve, forward dynamics
kinematics         forward kinematics, the Jacobian and its rate
regression         the joint-torque regressor ``τ = Y π``
coriolis_energy    the Coriolis matrix, the kinetic energy
observer           the momentum observer, the tip wrench
tool_load          a wrist force/torque sensor's tool load from the tool frame's motion
imu                a base IMU's differentiator: the least-squares slope of ω
window             the node's payload window ring
node_step          the node's fused per-message step, its output checks
entries            the compiled single-call entry points of the dynamics functions
batch              the compiled batch loops
signature          :func:`~.signature.entry`: an entry point's signature, for the backend
=================  =======================================================================

Every public name of these modules is also a name of this package (``_kernels.rnea``).
Inside the package, modules import each other's public names only.
"""

from . import batch
from . import coriolis_energy
from . import entries
from . import friction
from . import imu
from . import kinematics
from . import layout
from . import mass_matrix
from . import newton_euler
from . import node_step
from . import observer
from . import regression
from . import spatial
from . import tool_load
from . import window

#: the kernel modules, in the order of the table above (``signature`` holds no kernel)
MODULES = (
    layout, spatial, friction, newton_euler, mass_matrix, kinematics, regression,
    coriolis_energy, observer, tool_load, imu, window, node_step, entries, batch,
)


def _public(module) -> dict:
    """The functions a module defines and its constants, by name (public names only)."""
    return {
        name: value for name, value in vars(module).items()
        if not name.startswith('_')
        and (name.isupper() or getattr(value, '__module__', None) == module.__name__)
    }


for _module in MODULES:
    globals().update(_public(_module))
del _module
