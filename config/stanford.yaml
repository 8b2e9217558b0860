# Stanford arm (Scheinman), standard DH, prismatic joint 3.
#
# Source of every number below unless stated otherwise:
#   Robotics Toolbox for Python (Corke), roboticstoolbox-python 1.5.0 on PyPI,
#   file roboticstoolbox/models/DH/Stanford.py, which cites
#   - kinematics: "Modelling, Trajectory calculation and Servoing of a computer
#     controlled arm", Stanford AIM-177, Figure 2.3;
#   - dynamics: R. P. Paul, "Robot manipulators: mathematics, programming and
#     control", MIT Press 1981, Tables 6.5, 6.6;
#   - Dobrotin & Scheinman, "Design of a computer controlled manipulator for
#     robot research", IJCAI 1973.
#
# Conventions:
# - Standard DH (RTB RevoluteDH / PrismaticDH):
#   ^{i-1}T_i = RotZ(theta_i) TransZ(d_i) TransX(a_i) RotX(alpha_i).
#   Joint 3 is prismatic: q3 is added to d3 (RTB d = 0 constant part) and
#   theta3 = -pi/2 is constant.
# - com (RTB "r") and inertia (RTB "I") are in the link's own DH frame {i},
#   inertia about the COM with axes parallel to {i}, as RTB uses them.
# - RTB's inertia 6-vector order is [Ixx, Iyy, Izz, Ixy, Iyz, Ixz]; this
#   file's is [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]. All products are 0 in RTB.
# - Motor (armature) inertia Jm (RTB: 0.953, 2.193, 0.782, 0.106, 0.097,
#   0.020 with G = 1) is NOT included: this schema has no such field. The
#   cross-check data in test/data/rtb_reference.json were made with Jm = 0.
# - RTB gives no friction (B = Tc = 0) and no effort limits: zero here.
#
# DOUBTS about the published (RTB) numbers, kept as they are:
# - Several COM offsets are implausibly large for this arm if read as metres
#   (link 2: y = -1.054, link 3: z = -6.447, link 5: y = 0.566,
#   link 6: z = 1.554, while d2 = 0.154 m and the whole arm is ~1 m); they may
#   be centimetres in Paul's table. RTB (and its MATLAB mdl_stanford) use them
#   as metres, and so does this file, so that results match RTB.
# - link 5: I = diag(0.003, 0.0004, 0) violates the triangle inequality
#   (Iyy + Izz = 0.0004 < Ixx = 0.003) and is only positive SEMI-definite
#   (Izz = 0).
# - link 4: I = diag(0.002, 0.001, 0.001) meets the triangle inequality with
#   equality (Iyy + Izz = Ixx), i.e. a thin rod/disc limit.
/**:
  ros__parameters:
    robot:
      name: stanford
      convention: standard
      joints: [joint1, joint2, joint3, joint4, joint5, joint6]
      gravity: [0.0, 0.0, -9.81]
      joint1:
        type: revolute
        a: 0.0
        alpha: -1.5707963267948966    # -pi/2
        d: 0.412
        theta: 0.0
        mass: 9.29
        com: [0.0, 0.0175, -0.1105]
        inertia: [0.276, 0.255, 0.071, 0.0, 0.0, 0.0]
        effort_limit: 0.0
      joint2:
        type: revolute
        a: 0.0
        alpha: 1.5707963267948966     # pi/2
        d: 0.154
        theta: 0.0
        mass: 5.01
        com: [0.0, -1.054, 0.0]
        inertia: [0.108, 0.018, 0.1, 0.0, 0.0, 0.0]
        effort_limit: 0.0
      joint3:
        type: prismatic
        a: 0.0203
        alpha: 0.0
        d: 0.0                        # q3 is added; RTB qlim = [12, 50] inch
        theta: -1.5707963267948966    # -pi/2, constant
        mass: 4.25
        com: [0.0, 0.0, -6.447]
        inertia: [2.51, 2.51, 0.006, 0.0, 0.0, 0.0]
        effort_limit: 0.0
      joint4:
        type: revolute
        a: 0.0
        alpha: -1.5707963267948966    # -pi/2
        d: 0.0
        theta: 0.0
        mass: 1.08
        com: [0.0, 0.092, -0.054]
        inertia: [0.002, 0.001, 0.001, 0.0, 0.0, 0.0]
        effort_limit: 0.0
      joint5:
        type: revolute
        a: 0.0
        alpha: 1.5707963267948966     # pi/2
        d: 0.0
        theta: 0.0
        mass: 0.63
        com: [0.0, 0.566, 0.003]
        inertia: [0.003, 0.0004, 0.0, 0.0, 0.0, 0.0]
        effort_limit: 0.0
      joint6:
        type: revolute
        a: 0.0
        alpha: 0.0
        d: 0.0
        theta: 0.0
        mass: 0.51
        com: [0.0, 0.0, 1.554]
        inertia: [0.013, 0.013, 0.0003, 0.0, 0.0, 0.0]
        effort_limit: 0.0
      tool: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}   # RTB Stanford has no tool transform
    friction:                         # RTB Stanford: no friction parameters
      viscous: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      coulomb: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      static: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      velocity_threshold: 0.001       # library default (a modelling choice, not a published number)
    payload: {mass: 0.0, com: [0.0, 0.0, 0.0], inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}
    contact: {force: [0.0, 0.0, 0.0], torque: [0.0, 0.0, 0.0]}
