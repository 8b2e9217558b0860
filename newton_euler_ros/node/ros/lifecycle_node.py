"""
Managed (lifecycle) variant ``inverse_dynamics_lifecycle_node``.

Same parameters, topics and behaviour as :mod:`newton_euler_ros.node.ros.inverse_dynamics_node` (it
uses the same :class:`~newton_euler_ros.node.ros.core.InverseDynamicsCore`):

* ``configure``: builds and validates the model from the parameters; it succeeds only with a
  valid model: a bad configuration fails the transition (reason in the log) and the node stays
  *unconfigured*. With ``robot.source: urdf`` and the ``robot_description`` topic it waits up
  to ``robot_description_timeout`` for a valid description. While unconfigured every
  parameter, ``robot.*`` included, may be changed (so these are not ``read_only`` here; a
  configured node refuses new values of them, with the hint: cleanup, set, configure);
  configure validates. Except ``robot.description_file`` and ``robot.xacro_args``: read-only
  from startup in every state, because a xacro file is code and without SROS2 any DDS peer
  may call ``set_parameters`` (``doc/failure_behaviour.md``, trust model).
* ``activate``: starts publishing (torques and ``/diagnostics``); inputs are already merged
  while inactive, so the first output after activation uses the current state.
* ``deactivate``: stops publishing (with ``stale_command: zero`` after one all-zero
  ``~/effort_command``). ``cleanup``: drops the model, subscriptions, publishers.
"""

from __future__ import annotations

import sys

from rclpy.lifecycle import LifecycleNode
from rclpy.lifecycle import State
from rclpy.lifecycle import TransitionCallbackReturn

from .core import InverseDynamicsCore
from .core import NODE_NAME
from .spin import run


class InverseDynamicsLifecycleNode(LifecycleNode):

    def __init__(self, node_name: str = NODE_NAME, **kwargs):
        super().__init__(
            node_name,
            allow_undeclared_parameters=True,
            automatically_declare_parameters_from_overrides=False,
            **kwargs,
        )
        self.core = InverseDynamicsCore(self, structure_read_only=False)
        self.get_logger().info('unconfigured: waiting for the configure transition')

    def destroy_node(self):
        self.core.close()  # the control-path thread and its auxiliary node first
        return super().destroy_node()

    def on_configure(self, state: State) -> TransitionCallbackReturn:
        error = self.core.configure(wait_for_description=True)
        if error is not None:
            self.get_logger().error(f'configure failed: {error}')
            return TransitionCallbackReturn.FAILURE
        self.get_logger().info('configured')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: State) -> TransitionCallbackReturn:
        self.core.active = True
        self.get_logger().info('active: publishing')
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: State) -> TransitionCallbackReturn:
        self.core.active = False
        self.core.check_stale()  # stale_command: zero -> one all-zero command now
        self.get_logger().info('inactive: not publishing')
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state: State) -> TransitionCallbackReturn:
        self.core.cleanup()
        self.get_logger().info('cleaned up: unconfigured')
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: State) -> TransitionCallbackReturn:
        self.core.cleanup()
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state: State) -> TransitionCallbackReturn:
        self.core.cleanup()
        return TransitionCallbackReturn.SUCCESS


def main(args=None) -> int:
    return run(InverseDynamicsLifecycleNode, args)


if __name__ == '__main__':
    sys.exit(main())
