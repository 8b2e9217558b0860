# Franka Emika Panda (FER), 7-DoF, modified DH (Craig).
#
# Kinematics: Franka Control Interface documentation, "Robot and interface
#   specifications" / control_parameters (frankaemika.github.io/docs/
#   control_parameters.html), Denavit-Hartenberg table (Craig convention):
#     a     = [0, 0, 0, 0.0825, -0.0825, 0, 0.088]      (a_{i-1})
#     d     = [0.333, 0, 0.316, 0, 0.384, 0, 0]
#     alpha = [0, -pi/2, pi/2, pi/2, -pi/2, pi/2, pi/2] (alpha_{i-1})
#     flange: d = 0.107 along z7, no rotation.
#   The same table is in marcocognetti/FrankaEmikaPandaDynModel,
#   matlab/utils/Load_Franka_DH.m (Convention = 'modified', 8th fixed row =
#   flange) and in roboticstoolbox-python 1.5.0 models/DH/Panda.py.
#
# Dynamics (mass, com, inertia per link): C. Gaz, M. Cognetti, A. Oliva,
#   P. Robuffo Giordano, A. De Luca, "Dynamic Identification of the Franka
#   Emika Panda Robot With Retrieval of Feasible Parameters Using
#   Penalty-Based Optimization", IEEE RA-L 4(4):4147-4154, 2019,
#   supplementary material Tables VIII and IX, as typed in the authors' repo
#   marcocognetti/FrankaEmikaPandaDynModel,
#   matlab/ConvertDynPars2VREP/DynPars2VREP.m (arrays m, CoM_l, Il).
#   - com (CoM_l) is in the Craig link frame {i} of the DH table above; for
#     link 7 it is in frame {7}, NOT in the flange frame (Gaz et al. model the
#     flange as a separate fixed 8th frame; RTB's Panda.py folds the flange
#     into link 7 and therefore lists link-7 com z = 0.061597 - 0.107 =
#     -0.045403; here joint7.d = 0 and the flange is the tool, so the
#     published 0.061597 applies unchanged).
#   - inertia (Il) is the tensor about the link COM with axes parallel to {i}
#     (DynPars2VREP.m shifts it to the link frame with the parallel-axis
#     theorem, "Barycentral Inertia tensor in link frame (are parallels)").
#     Il rows are ordered [Ixx, Ixy, Ixz, Iyy, Iyz, Izz]; reordered here to
#     [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]. Cross-checked entry by entry against
#     RTB 1.5.0 models/DH/Panda.py (RTB order [Ixx, Iyy, Izz, Ixy, Iyz, Ixz]),
#     which uses the same published values.
#   - link 1: Gaz et al. give com z = 0 (not identifiable: link 1 only
#     rotates about the vertical z1 axis). franka_description's URDF uses
#     z = -0.04762 instead; this file keeps the published Gaz value.
#   - Whether link 7 includes a mounted Franka Hand is not stated in the
#     sources read (DynPars2VREP.m): the payload defaults to zero here.
#
# Effort limits: Franka datasheet / control_parameters "tau_max"
#   [87, 87, 87, 87, 12, 12, 12] N.m.
#
# Friction: Gaz et al. identify a sigmoid model
#   phi1/(1+exp(-phi2 (qd+phi3))) - phi1/(1+exp(-phi2 phi3)),
#   which is not viscous/Coulomb; it is deliberately not converted: zero here.
/**:
  ros__parameters:
    robot:
      name: panda
      convention: modified
      joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
      gravity: [0.0, 0.0, -9.81]
      panda_joint1:
        type: revolute
        a: 0.0
        alpha: 0.0
        d: 0.333
        theta: 0.0
        mass: 4.970684
        com: [0.003875, 0.002081, 0.0]
        inertia: [0.70337, 0.70661, 0.009117, -0.000139, 0.006772, 0.019169]
        effort_limit: 87.0
      panda_joint2:
        type: revolute
        a: 0.0
        alpha: -1.5707963267948966    # -pi/2
        d: 0.0
        theta: 0.0
        mass: 0.646926
        com: [-0.003141, -0.02872, 0.003495]
        inertia: [0.007962, 0.02811, 0.025995, -0.003925, 0.010254, 0.000704]
        effort_limit: 87.0
      panda_joint3:
        type: revolute
        a: 0.0
        alpha: 1.5707963267948966     # pi/2
        d: 0.316
        theta: 0.0
        mass: 3.228604
        com: [0.027518, 0.039252, -0.066502]
        inertia: [0.037242, 0.036155, 0.01083, -0.004761, -0.011396, -0.012805]
        effort_limit: 87.0
      panda_joint4:
        type: revolute
        a: 0.0825
        alpha: 1.5707963267948966     # pi/2
        d: 0.0
        theta: 0.0
        mass: 3.587895
        com: [-0.05317, 0.104419, 0.027454]
        inertia: [0.025853, 0.019552, 0.028323, 0.007796, -0.001332, 0.008641]
        effort_limit: 87.0
      panda_joint5:
        type: revolute
        a: -0.0825
        alpha: -1.5707963267948966    # -pi/2
        d: 0.384
        theta: 0.0
        mass: 1.225946
        com: [-0.011953, 0.041065, -0.038437]
        inertia: [0.035549, 0.029474, 0.008627, -0.002117, -0.004037, 0.000229]
        effort_limit: 12.0
      panda_joint6:
        type: revolute
        a: 0.0
        alpha: 1.5707963267948966     # pi/2
        d: 0.0
        theta: 0.0
        mass: 1.666555
        com: [0.060149, -0.014117, -0.010517]
        inertia: [0.001964, 0.004354, 0.005433, 0.000109, -0.001158, 0.000341]
        effort_limit: 12.0
      panda_joint7:
        type: revolute
        a: 0.088
        alpha: 1.5707963267948966     # pi/2
        d: 0.0
        theta: 0.0
        mass: 0.735522
        com: [0.010517, -0.004252, 0.061597]
        inertia: [0.012516, 0.010027, 0.004815, -0.000428, -0.001196, -0.000741]
        effort_limit: 12.0
      tool: {xyz: [0.0, 0.0, 0.107], rpy: [0.0, 0.0, 0.0]}   # flange frame {F}: d = 0.107 along z7
    friction:                         # see header: Gaz et al. sigmoid model not converted
      viscous: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      coulomb: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      static: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      velocity_threshold: 0.001       # library default (a modelling choice, not a published number)
    payload: {mass: 0.0, com: [0.0, 0.0, 0.0], inertia: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}
    contact: {force: [0.0, 0.0, 0.0], torque: [0.0, 0.0, 0.0]}
