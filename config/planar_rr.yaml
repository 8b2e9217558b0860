# Planar RR arm of the worked example (doc/equations.md §10: planar RR arm, point
# masses at the link tips; the two-link RR planar manipulator of Craig,
# Introduction to Robotics, ch. 6).
#
# Point masses m1, m2 at the distal ends of links l1, l2, zero inertia,
# gravity along -Y0. Modified DH (Craig): a_{i-1} of joint 2 is l1, the tool
# frame {3} sits at the tip of link 2 (l2 along X2).
#
# l1, l2, m1, m2 are not published values: they are the numbers chosen for
# this test model (l1 != l2 on purpose, so swapped lengths show up in tests):
#   l1 = 1.0 m, l2 = 0.8 m, m1 = 2.0 kg, m2 = 1.5 kg.
# The example has neither friction nor effort limits: all zero here.
/**:
  ros__parameters:
    robot:
      name: planar_rr
      convention: modified
      joints: [joint1, joint2]
      gravity: [0.0, -9.81, 0.0]      # worked example: g along -Y0
      joint1:
        type: revolute
        a: 0.0                        # a_0 = 0
        alpha: 0.0                    # alpha_0 = 0 (planar)
        d: 0.0
        theta: 0.0
        mass: 2.0                     # m1 (chosen)
        com: [1.0, 0.0, 0.0]          # ^1P_C1 = l1 X1
        inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # point mass: ^C1 I_1 = 0
        effort_limit: 0.0             # unknown
      joint2:
        type: revolute
        a: 1.0                        # a_1 = l1 (chosen)
        alpha: 0.0                    # alpha_1 = 0 (planar)
        d: 0.0
        theta: 0.0
        mass: 1.5                     # m2 (chosen)
        com: [0.8, 0.0, 0.0]          # ^2P_C2 = l2 X2
        inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # point mass: ^C2 I_2 = 0
        effort_limit: 0.0             # unknown
      tool: {xyz: [0.8, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}   # {3} at the tip: l2 along X2
    friction:                         # the worked example has no friction
      viscous: [0.0, 0.0]
      coulomb: [0.0, 0.0]
      static: [0.0, 0.0]
      velocity_threshold: 0.001       # library default (a modelling choice, not a published number)
    payload: {mass: 0.0, com: [0.0, 0.0, 0.0], inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}
    contact: {force: [0.0, 0.0, 0.0], torque: [0.0, 0.0, 0.0]}
