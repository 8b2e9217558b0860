"""
newton_euler_ros: exact recursive Newton-Euler dynamics (Craig's formulation) for ROS 2.

The dynamics library (``model``, ``inertia``, ``dynamics``, loaders) is ROS-free and imports
without rclpy; the ROS 2 nodes are thin adapters around it.
"""

__version__ = '0.1.0'
