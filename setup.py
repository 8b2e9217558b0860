"""ament_python package definition for newton_euler_ros."""

from glob import glob

from setuptools import find_packages
from setuptools import setup

package_name = 'newton_euler_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'benchmarks']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools', 'numpy', 'numba', 'PyYAML'],
    extras_require={
        'urdf': ['urdfdom-py'],
        'xacro': ['xacro'],
        'symbolic': ['sympy'],
        'plot': ['matplotlib'],
        'bag': ['rosbags'],
        'dask': ['dask[distributed]'],
        'identification': ['scipy', 'cvxpy', 'clarabel'],
        'test': ['pytest', 'hypothesis', 'pin', 'mujoco'],
    },
    zip_safe=True,
    maintainer='newton_euler_ros maintainers',
    maintainer_email='maintainers@newton-euler-ros.invalid',
    description='Exact recursive Newton-Euler inverse dynamics with a ROS 2 node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'inverse_dynamics_node = newton_euler_ros.node.ros.inverse_dynamics_node:main',
            'inverse_dynamics_lifecycle_node = newton_euler_ros.node.ros.lifecycle_node:main',
            'trajectory_demo = newton_euler_ros.node.ros.trajectory_demo:main',
            'newton_euler = newton_euler_ros.cli:main',
        ],
    },
)
