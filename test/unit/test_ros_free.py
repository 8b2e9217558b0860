"""
The dynamics library, the node logic and the CLI run without ROS.

They import and run without rclpy or any ROS message package (the node is the only rclpy
user).
"""

import subprocess
import sys
import textwrap

from helpers import ROOT

LIBRARY = [
    'model',
    'parameters',
    'inertia',
    'transforms',
    'dynamics',
    '_kernels',
    '_backend',
    'urdf',
    'symbolic',
    'configs',
    'node',
    'node.settings',
    'node.inputs',
    'node.logic',
    'node.output_rules',
    'node.proposal',
    'node.sensor_inputs',
    'node.base_imu',
    'node.ft_input',
    'node.diagnostics',
    'node.stack',
    'node.trajectory',
    'node.config_checks',
    'joint_states',
    'bounded_text',
    'cli',
    'trajectory_io',
    'identification',
]
ROS_PACKAGES = [
    'rclpy',
    'sensor_msgs',
    'std_msgs',
    'geometry_msgs',
    'trajectory_msgs',
    'diagnostic_msgs',
    'rcl_interfaces',
    'lifecycle_msgs',
    'builtin_interfaces',
]


def test_library_imports_and_computes_with_ros_blocked():
    code = textwrap.dedent(f"""
        import sys
        for name in {ROS_PACKAGES!r}:
            sys.modules[name] = None          # any 'import rclpy' now raises ImportError
        import importlib
        for mod in {LIBRARY!r}:
            importlib.import_module("newton_euler_ros." + mod)
        from newton_euler_ros.model import RobotModel
        from newton_euler_ros.configs import config_path
        from newton_euler_ros import dynamics
        m = RobotModel.from_yaml(config_path("planar_rr"))
        print(dynamics.gravity_torques(m, [0.0, 0.0]).round(6).tolist())
        loaded = sorted(k for k in sys.modules
                        if k.split(".")[0] in {ROS_PACKAGES!r} and sys.modules[k] is not None)
        print(loaded)
    """)
    out = subprocess.run(
        [sys.executable, '-c', code], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    # G(0) of the worked example: [m2 l2 g + (m1+m2) l1 g, m2 l2 g]
    # with l1=1, l2=0.8, m1=2, m2=1.5, g=9.81
    assert lines[0] == str(
        [round(1.5 * 0.8 * 9.81 + 3.5 * 1.0 * 9.81, 6), round(1.5 * 0.8 * 9.81, 6)]
    )
    assert lines[1] == '[]'
