# Unimation Puma 560, standard DH, kinematic and dynamic parameters.
#
# Source of every number below unless stated otherwise:
#   Robotics Toolbox for Python (Corke), roboticstoolbox-python 1.5.0 on PyPI,
#   file roboticstoolbox/models/DH/Puma560.py, which cites
#   P. Corke and B. Armstrong-Helouvry, "A search for consensus among model
#   parameters reported for the PUMA 560 robot", Proc. IEEE ICRA 1994,
#   pp. 1608-1613 (kinematic and dynamic parameters).
#
# Conventions:
# - Standard DH (RTB RevoluteDH): ^{i-1}T_i = RotZ(theta_i) TransZ(d_i) TransX(a_i) RotX(alpha_i).
# - com (RTB "r") and inertia (RTB "I") are in the link's own DH frame {i}
#   (distal frame), inertia about the COM with axes parallel to {i}, exactly
#   as RTB uses them.
# - RTB's 6-vector inertia order is [Ixx, Iyy, Izz, Ixy, Iyz, Ixz]; this file
#   uses [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]. All Puma products of inertia are 0
#   in RTB, so the reorder changes nothing here.
# - RTB includes the pedestal: d1 = 26.45 inch = 0.67183 m (mounting surface
#   to shoulder axis); RTB's docstring warns that the MATLAB toolbox model
#   lacks the pedestal ("z-coordinates 26 inches larger").
# - RTB gives m1 = 0 (Armstrong found no value; it does not enter tau1).
# - Motor (armature) inertia Jm is NOT included: this schema has no such field.
#   RTB's rne adds Jm*G^2*qdd per joint; the cross-check data in
#   test/data/rtb_reference.json were made with Jm = 0.
#
# Physical-validity notes (published numbers kept as they are):
# - link 1: I = diag(0, 0.35, 0) violates the triangle inequality
#   (Ixx + Izz = 0 < Iyy = 0.35). Only Iyy (about the joint-1 axis, which is
#   y1 since alpha1 = pi/2) matters dynamically; it is a lumped value.
# - link 3: I = diag(0.066, 0.086, 0.0125) violates the triangle inequality
#   (Ixx + Izz = 0.0785 < Iyy = 0.086). Still positive definite.
#
# Effort limits: no published source found in RTB or Corke/Armstrong 1994:
# left at 0.0 (unknown).
/**:
  ros__parameters:
    robot:
      name: puma560
      convention: standard
      joints: [joint1, joint2, joint3, joint4, joint5, joint6]
      gravity: [0.0, 0.0, -9.81]
      joint1:
        type: revolute
        a: 0.0
        alpha: 1.5707963267948966     # pi/2
        d: 0.67183                    # 26.45 inch (RTB: base = 26.45 * inch)
        theta: 0.0
        mass: 0.0
        com: [0.0, 0.0, 0.0]
        inertia: [0.0, 0.35, 0.0, 0.0, 0.0, 0.0]
        effort_limit: 0.0
      joint2:
        type: revolute
        a: 0.4318
        alpha: 0.0
        d: 0.0
        theta: 0.0
        mass: 17.4
        com: [-0.3638, 0.006, 0.2275]
        inertia: [0.13, 0.524, 0.539, 0.0, 0.0, 0.0]
        effort_limit: 0.0
      joint3:
        type: revolute
        a: 0.0203
        alpha: -1.5707963267948966    # -pi/2
        d: 0.15005
        theta: 0.0
        mass: 4.8
        com: [-0.0203, -0.0141, 0.07]
        inertia: [0.066, 0.086, 0.0125, 0.0, 0.0, 0.0]
        effort_limit: 0.0
      joint4:
        type: revolute
        a: 0.0
        alpha: 1.5707963267948966     # pi/2
        d: 0.4318
        theta: 0.0
        mass: 0.82
        com: [0.0, 0.019, 0.0]
        inertia: [0.0018, 0.0013, 0.0018, 0.0, 0.0, 0.0]
        effort_limit: 0.0
      joint5:
        type: revolute
        a: 0.0
        alpha: -1.5707963267948966    # -pi/2
        d: 0.0
        theta: 0.0
        mass: 0.34
        com: [0.0, 0.0, 0.0]
        inertia: [0.0003, 0.0004, 0.0003, 0.0, 0.0, 0.0]
        effort_limit: 0.0
      joint6:
        type: revolute
        a: 0.0
        alpha: 0.0
        d: 0.0
        theta: 0.0
        mass: 0.09
        com: [0.0, 0.0, 0.032]
        inertia: [0.00015, 0.00015, 0.00004, 0.0, 0.0, 0.0]
        effort_limit: 0.0
      tool: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}   # RTB Puma560 has no tool transform
    # Link-side friction derived from RTB's motor-side parameters
    # (RTB Link.friction: tau = -|G| (B |G| qd + Tc(sign qd))):
    #   viscous = B * G^2                     [N.m.s/rad]
    #   coulomb = |G| * (|Tc+| + |Tc-|) / 2   [N.m]  (RTB's Tc is asymmetric,
    #             [Tc+, Tc-]; this schema has one symmetric value: the mean magnitude)
    # with RTB Puma560.py values
    #   B  = [1.48e-3, 0.817e-3, 1.38e-3, 71.2e-6, 82.6e-6, 36.7e-6]
    #   G  = [-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686]
    #   Tc = [[0.395,-0.435], [0.126,-0.071], [0.132,-0.105],
    #         [11.2e-3,-16.9e-3], [9.26e-3,-14.5e-3], [3.96e-3,-10.5e-3]]
    # (rounded to 6 decimals). RTB models no stiction: static is left out, so it defaults to
    # the Coulomb level (friction then ramps linearly through zero inside the velocity band).
    friction:
      viscous: [5.801822, 9.496869, 3.980426, 0.411645, 0.427283, 0.215823]
      coulomb: [25.983607, 10.619777, 6.364197, 1.068311, 0.854445, 0.55444]
      velocity_threshold: 0.001       # library default (a modelling choice, not a published number)
    payload: {mass: 0.0, com: [0.0, 0.0, 0.0], inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}
    contact: {force: [0.0, 0.0, 0.0], torque: [0.0, 0.0, 0.0]}
