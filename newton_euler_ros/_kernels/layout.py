"""
The kernels' packed layouts: the named columns of a kernel row, an ``ext`` vector, a regressor
block and a model pack.

``K`` is :attr:`RobotModel.kernel_data` (or its nested-list form): row ``i < n`` describes
joint ``i+1`` and the link it moves, rows ``n .. n + T − 1`` the tool frames of the model's
``T`` tips (one for a chain). Joints come parents before children; each row names the row of
the joint it hangs from in its PARENT column (:func:`~.spatial.parent_of`). numba freezes
module globals into the compiled code, so a name costs no more than a literal index.
"""

#: joint row: ``^{i-1}R_i`` at ``q_i = 0``, row-major (the tool row: ``^nR_{n+1}``)
R00, R01, R02, R10, R11, R12, R20, R21, R22 = range(9)
#: joint row: ``^{i-1}P_i`` at ``q_i = 0`` [m] (the tool row: ``^nP_{n+1}``)
PX, PY, PZ = 9, 10, 11
#: link mass [kg], centre of mass ``^iP_Ci`` [m], inertia about the centre of mass, axes of {i}
MASS = 12
CX, CY, CZ = 13, 14, 15
IXX, IYY, IZZ, IXY, IXZ, IYZ = 16, 17, 18, 19, 20, 21
#: 1.0 for a prismatic joint, 0.0 for a revolute one (compared with ``> 0.5``)
PRISMATIC = 22
#: reflected rotor inertia ("armature") of the joint [kg·m² | kg]: adds ``armature·q̈`` to
#: ``τ`` and to the diagonal of ``M`` (doc/equations.md §11.1)
ARMATURE = 23
#: joint friction (doc/equations.md §9): viscous coefficient [N·m·s/rad | N·s/m], dynamic
#: Coulomb level and static (breakaway) level [N·m | N]
VISCOUS, COULOMB, STATIC = 24, 25, 26
#: where the row's parent is: ``λ(i) = i − 1 − K[i][PARENT]`` (joint rows: the parent joint's
#: row, −1 for the base; tool rows: the joint the tip hangs from). 0 for the row just above,
#: so a zero column is a serial chain with its tool on the last joint
PARENT = 27
#: number of columns of a kernel row
KERNEL_WIDTH = 28
#: entries of a frame row of :func:`forward_kinematics`: ``R`` (R00..R22) then the origin
FRAME_WIDTH = 12
#: columns of an ``ext`` vector: gravity in {0} [m/s²], then Craig's ``f_{n+1}`` [N] and
#: ``n_{n+1}`` [N·m] in the tool frame
G_X, G_Y, G_Z, F_X, F_Y, F_Z, N_X, N_Y, N_Z = range(9)
#: then the motion of the base {0}, components in {0} (doc/equations.md §4.5): its angular
#: velocity ``ω_0`` [rad/s], angular acceleration ``ω̇_0`` [rad/s²] and the linear
#: acceleration of its origin with gravity excluded [m/s²] (all zero: a fixed base)
W0_X, W0_Y, W0_Z, DW0_X, DW0_Y, DW0_Z, A0_X, A0_Y, A0_Z = range(9, 18)
#: then the joint friction ``rnea`` adds (doc/equations.md §9): the velocity band's half-width
#: ε [rad/s | m/s] (``velocity_threshold``; 0.0: no friction) and the breakaway look-ahead λ
#: [s]. A model constant, as gravity is: the same in every row of a batch
FRICTION_BAND, FRICTION_LOOKAHEAD = 18, 19
EXT_WIDTH = 20
#: the wrench of tip ``t >= 1`` (the tips after the first) follows at
#: ``EXT_WIDTH + TIP_WRENCH·(t−1)``: ``f`` then ``n``, as F_X..N_Z for the first tip
TIP_WRENCH = 6
#: columns of one link's block of the regressor (:func:`regressor`): mass, first moment
#: ``m·c`` and the inertia about the origin of {i} (the order of Pinocchio's
#: ``Inertia.toDynamicParameters``)
P_M, P_MCX, P_MCY, P_MCZ, P_IXX, P_IXY, P_IYY, P_IXZ, P_IYZ, P_IZZ = range(10)
LINK_PARAMETERS = 10
#: column blocks of the joint terms after the ``n`` link blocks: joint i's armature, viscous
#: and Coulomb entries are ``Y[i][n·J_ARMATURE + i]``, ``Y[i][n·J_VISCOUS + i]``, ...
J_ARMATURE, J_VISCOUS, J_COULOMB = 10, 11, 12
JOINT_PARAMETERS = 3
#: rows of a model pack (:attr:`RobotModel.kernel_pack`) after the ``n + T`` kernel rows,
#: each an ``ext`` vector (columns G_X..N_Z): inverse dynamics with gravity, inverse dynamics
#: without gravity (both with the model's contact wrench), gravity torques (gravity only);
#: then the two inverse dynamics rows again with the model's friction (FRICTION_BAND,
#: FRICTION_LOOKAHEAD; a band of 0.0 when the model has none)
PACK_ID = 1
PACK_ID_NO_GRAVITY = 2
PACK_GRAVITY = 3
PACK_FRICTION_ID = 4
PACK_FRICTION_ID_NO_GRAVITY = 5
PACK_EXTRA = 5
#: a wrist force/torque sensor's tool (:func:`~.tool_load.sensor_load`): ``^TR_S`` (the
#: sensor frame in the tool frame, row-major), the sensor origin from the tool origin in sensor
#: axes [m], the tool's mass [kg], centre of mass [m] and inertia about it [kg·m²], sensor axes
S_R00, S_R01, S_R02, S_R10, S_R11, S_R12, S_R20, S_R21, S_R22 = range(9)
S_RX, S_RY, S_RZ = 9, 10, 11
S_MASS = 12
S_CX, S_CY, S_CZ = 13, 14, 15
S_IXX, S_IYY, S_IZZ, S_IXY, S_IXZ, S_IYZ = 16, 17, 18, 19, 20, 21
SENSOR_WIDTH = 22
