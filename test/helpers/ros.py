"""
Helpers for the real-DDS node tests: start/stop node processes, a probe node.

Every test gives its node a name of its own (``unique_name``), so topics never collide; the
ROS environment (domain id, localhost discovery, log dir) comes from ``scripts/ros_env.sh``
or ``test/conftest.py``.
"""

from __future__ import annotations

from collections import defaultdict
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time

from helpers.processes import track
from newton_euler_ros.node.processes import stop_process_group

ROOT = Path(__file__).resolve().parents[2]
PYTHON = sys.executable
_counter = [0]

#: what the node logs once its dynamics path is settled (node/backend_switch.py, _backend)
BACKEND_SETTLED = (
    'dynamics: compiled path in use', 'dynamics: the plain path stays', 'plain-Python path serves'
)


def unique_name(prefix: str) -> str:
    _counter[0] += 1
    return f'{prefix}_{os.getpid()}_{_counter[0]}'


class NodeProcess:
    """
    A node (or any command) started as a subprocess; output goes to a file (no pipe can fill up).

    It leads a process group of its own (``start_new_session``): :meth:`stop` and :meth:`close`
    end the whole group, SIGKILL after the timeout. Tracked by :mod:`helpers.processes`, which
    stops it after the test and fails the run if a test body left it running.
    """

    def __init__(self, argv: list[str], *, env: dict | None = None, cwd: str | None = None):
        self.log = tempfile.NamedTemporaryFile(prefix='ner_node_', suffix='.log', delete=False)
        self.argv = argv
        self.proc = track(
            subprocess.Popen(
                argv,
                stdout=self.log,
                stderr=subprocess.STDOUT,
                env=env,
                cwd=cwd,
                start_new_session=True,
            ),
            argv,
            new_session=True,
        )

    @classmethod
    def module(cls, module: str, name: str, *ros_args: str, **kw) -> 'NodeProcess':
        """
        Start the node module.

        ``python -m newton_euler_ros.node.ros.<module> --ros-args -r __node:=<name> <ros_args>``.
        """
        return cls(
            [
                PYTHON,
                '-m',
                f'newton_euler_ros.node.ros.{module}',
                '--ros-args',
                '-r',
                f'__node:={name}',
                *ros_args,
            ],
            **kw,
        )

    @classmethod
    def inverse_dynamics(
        cls,
        name: str,
        params_file=None,
        params: tuple[str, ...] = (),
        joint_states: str = 'joint_states',
        *ros_args: str,
        **kw,
    ) -> 'NodeProcess':
        """
        Start ``inverse_dynamics_node`` as ``name``.

        With ``--params-file params_file``, ``-p`` each of ``params`` (``'key:=value'``), its
        ``joint_states`` remapped to ``/<name>/<joint_states>``, then ``ros_args``.
        """
        args = ['--params-file', str(params_file)] if params_file is not None else []
        for param in params:
            args += ['-p', param]
        args += ['-r', f'joint_states:=/{name}/{joint_states}', *ros_args]
        return cls.module('inverse_dynamics_node', name, *args, **kw)

    def run_to_end(self, timeout: float) -> tuple[int | None, str]:
        """
        Wait up to ``timeout`` s for it to end by itself; return (exit code, its output).

        Stopped (SIGTERM, then SIGKILL) and its log removed whatever happens; the exit code is
        None when it did not end in time.
        """
        try:
            try:
                rc = self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                rc = None
            out = self.output()
        finally:
            self.close()
        return rc, out

    def output(self) -> str:
        return Path(self.log.name).read_text(errors='replace')

    def wait_for_output(self, text: str, timeout: float = 20.0) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if text in self.output():
                return True
            if self.proc.poll() is not None:
                return text in self.output()
            time.sleep(0.05)
        return False

    def alive(self) -> bool:
        return self.proc.poll() is None

    def wait_for_backend(self, timeout: float = 120.0) -> bool:
        """
        Wait until the node's dynamics path is settled: compiled, or plain for good.

        The node serves on the plain path at once and loads the compiled kernels on a thread
        (about 75 MB): a memory baseline is taken after that, not during it.
        """
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if any(text in self.output() for text in BACKEND_SETTLED):
                return True
            time.sleep(0.1)
        return False

    def stop(self, sig=signal.SIGINT, timeout: float = 5.0) -> tuple[int | None, float]:
        """
        Send ``sig`` (default: what Ctrl-C sends) to its group; return (exit code, seconds).

        SIGKILL after ``timeout`` s (exit code None then); what is left of its group goes too.
        """
        return stop_process_group(self.proc, sig, timeout, new_session=True)

    def finish(self, sig=signal.SIGINT) -> tuple[int | None, str]:
        """Stop with ``sig`` and clean up; return (exit code, everything the process printed)."""
        rc, _ = self.stop(sig)
        out = self.output()
        self.close()
        return rc, out

    def close(self):
        """Stop it (SIGTERM, SIGKILL after 5 s) if it still runs; remove its log."""
        self.stop(signal.SIGTERM)
        try:
            os.unlink(self.log.name)
        except OSError:
            pass


def finish_after(proc: NodeProcess, *others) -> tuple[int | None, str]:
    """
    Close each of ``others`` (probes), then stop ``proc``, whatever raises on the way.

    Return ``proc.finish()`` (exit code, everything it printed); the first error a close
    raised is raised again once ``proc`` is stopped.
    """
    error = None
    for other in others:
        try:
            other.close()
        except Exception as exc:  # raised again below, once the process is stopped
            error = error or exc
    result = proc.finish()
    if error is not None:
        raise error
    return result


class Probe:
    """A test-side rclpy node in its own context: publish, collect, call services."""

    def __init__(self, name: str):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.received: dict[str, list] = defaultdict(list)
        self._pubs = {}

    def subscribe(self, topic: str, msg_type, qos=10):
        self.node.create_subscription(
            msg_type, topic, lambda m, t=topic: self.received[t].append(m), qos
        )

    def publisher(self, topic: str, msg_type, qos=10):
        key = (topic, msg_type)
        if key not in self._pubs:
            self._pubs[key] = self.node.create_publisher(msg_type, topic, qos)
        return self._pubs[key]

    def publish(self, topic: str, msg, qos=10):
        self.publisher(topic, type(msg), qos).publish(msg)

    def spin_for(self, seconds: float):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.02, max(0.0, end - time.monotonic())))

    def wait_for(self, predicate, timeout: float = 5.0) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.02)
        return bool(predicate())

    def wait_connected(self, topic: str, msg_type, timeout: float = 10.0, qos=10) -> bool:
        """Wait until the node subscribed to ``topic`` is matched with our publisher."""
        pub = self.publisher(topic, msg_type, qos)
        return self.wait_for(lambda: pub.get_subscription_count() > 0, timeout)

    def call(self, srv_type, name: str, request, timeout: float = 5.0):
        client = self.node.create_client(srv_type, name)
        try:
            if not client.wait_for_service(timeout_sec=timeout):
                raise TimeoutError(f'service {name} not available')
            future = client.call_async(request)
            if not self.wait_for(future.done, timeout):
                raise TimeoutError(f'service {name} did not answer')
            return future.result()
        finally:
            self.node.destroy_client(client)

    def set_parameters(self, node: str, params: dict, *, atomic: bool = True):
        """
        Set parameters through the node's real ``~/set_parameters[_atomically]`` service.

        Like ``ros2 param set``.
        """
        from rcl_interfaces.srv import SetParameters
        from rcl_interfaces.srv import SetParametersAtomically
        from rclpy.parameter import Parameter

        msgs = [Parameter(k, value=v).to_parameter_msg() for k, v in params.items()]
        if atomic:
            req = SetParametersAtomically.Request(parameters=msgs)
            return self.call(
                SetParametersAtomically, f'/{node}/set_parameters_atomically', req
            ).result
        req = SetParameters.Request(parameters=msgs)
        return self.call(SetParameters, f'/{node}/set_parameters', req).results

    def close(self):
        import rclpy

        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def rss(pid: int) -> int:
    """Resident set size of process ``pid`` in bytes (VmRSS)."""
    with open(f'/proc/{pid}/status') as f:
        for line in f:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) * 1024
    raise RuntimeError('no VmRSS')


def cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` so far."""
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def joint_state(names, q, qd=None, stamp: float | None = None):
    from sensor_msgs.msg import JointState

    msg = JointState()
    msg.name = list(names)
    msg.position = [float(x) for x in q]
    msg.velocity = [float(x) for x in qd] if qd is not None else []
    if stamp is not None:
        msg.header.stamp.sec = int(stamp)
        msg.header.stamp.nanosec = int(round((stamp - int(stamp)) * 1e9))
    return msg


def stamp_of(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def fastdds_segments() -> set[str]:
    """Fast DDS shared-memory files in /dev/shm (port lock files excluded)."""
    try:
        return {f for f in os.listdir('/dev/shm') if f.startswith('fastrtps_') and 'port' not in f}
    except OSError:
        return set()


def segments_of(pid: int) -> set[str]:
    """Fast DDS shared-memory files (port files excluded) process ``pid`` has mapped."""
    try:
        maps = Path(f'/proc/{pid}/maps').read_text()
    except OSError:
        return set()
    return {
        Path(line.split()[-1]).name
        for line in maps.splitlines()
        if '/dev/shm/fastrtps_' in line and 'port' not in line
    }


def mapped_by_live_process(files: set[str]) -> set[str]:
    """Those of ``files`` some running process still maps (so they are not leftovers)."""
    live = set()
    for pid in os.listdir('/proc'):
        if not pid.isdigit():
            continue
        try:
            maps = Path(f'/proc/{pid}/maps').read_text()
        except OSError:
            continue
        for f in files:
            if f in maps:
                live.add(f)
    return live
