#!/usr/bin/env python3
"""
Measured-effort figures (doc/effort.md): cost per message, payload service, collision latency.

* cost: :class:`MomentumObserver.update` alone, the tip wrench, everything the node adds per
  JointState with effort (:meth:`EffortPipeline.update`: observer, wrench, collision, payload
  window), and :meth:`InverseDynamicsLogic.on_joint_state` with effort (observer on) against
  the same messages with ``external_torque.enabled`` false, on the Panda; median over
  interleaved rounds of the best of 25 blocks of 20 calls.
* payload service: :meth:`EffortPipeline.estimate_payload` on a full 5 s window at 1 kHz
  (its executor time), against :func:`identify_payload` on the same samples (what it cost
  when it built every row itself); best of 5.
* latency: the node (subprocess, K = 100 1/s, thresholds 1 N·m) fed a 1 kHz Panda motion
  with exact effort, a 20 N / 2 N·m tip wrench switched on and off five times; the time from
  the stamp of the first contact sample to the arrival of the first ``~/collision`` true.

Run alone: ``bash scripts/ros_env.sh .venv/bin/python benchmarks/effort.py``; ``make bench``
includes it.
"""

from __future__ import annotations

from pathlib import Path
import sys
import threading
import time
import timeit

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
if str(ROOT / 'test') not in sys.path:
    sys.path.append(str(ROOT / 'test'))

COST_TARGET_US = 20.0
SERVICE_TARGET_MS = 10.0
LATENCY_TARGET_MS = 10.0
RATE = 1000.0


def _best(f, number: int = 20, repeat: int = 25) -> float:
    """
    Return the best of ``repeat`` blocks of ``number`` calls [s per call].

    Blocks of ~1 ms, shorter than a scheduler time slice, so that the best block is one no
    other process interrupted.
    """
    return min(timeit.repeat(f, number=number, repeat=repeat)) / number


def _panda_logic(**changes):
    from helpers import CONFIG_DIR
    from newton_euler_ros.node import InverseDynamicsLogic
    from newton_euler_ros.parameters import flatten
    from newton_euler_ros.parameters import load_params_file

    flat = flatten(load_params_file(CONFIG_DIR / 'panda.yaml'))
    flat.update(changes)
    return InverseDynamicsLogic(flat)


def _node_cases(clock: list) -> dict:
    """``on_joint_state`` with effort, observer on and off (rclpy's array.array fields)."""
    import array

    rng = np.random.default_rng(1)
    q, qd, tau = (array.array('d', x) for x in rng.uniform(-1.0, 1.0, (3, 7)))
    cases = {}
    for key, enabled in (('node_on', True), ('node_off', False)):
        logic = _panda_logic(**{'external_torque.enabled': enabled})
        names = list(logic.model.joint_names)

        def step(logic=logic, names=names):
            clock[0] += 1e-3
            logic.on_joint_state(names, q, qd, clock[0], clock[0], None, tau)

        for _ in range(6000):  # a full payload window
            step()
        assert (logic.effort_estimate is not None) == enabled
        cases[key] = step
    return cases


def cost(rounds: int = 15) -> dict:
    """Median µs per call of the observer, the wrench, the effort step, the node on - off."""
    from newton_euler_ros import dynamics
    from newton_euler_ros.observer import external_wrench
    from newton_euler_ros.observer import MomentumObserver

    dynamics.warmup()
    logic = _panda_logic()
    model = logic.model
    rng = np.random.default_rng(0)
    q, qd, tau = rng.uniform(-1.0, 1.0, (3, model.dof))
    obs = MomentumObserver(model, 50.0)
    clock = [0.0]

    def observer():
        clock[0] += 1e-3
        obs.update(clock[0], q, qd, tau)

    def pipeline():
        clock[0] += 1e-3
        logic.effort.update(tau, q, qd, clock[0], clock[0])

    for _ in range(6000):  # a full payload window (its rows are computed as samples arrive)
        pipeline()
    cases = {
        'gravity_torques': lambda: dynamics.gravity_torques(model, q),  # load reference
        'observer': observer,
        'wrench': lambda: external_wrench(model, q, tau, damping=0.005),
        'pipeline': pipeline,
        **_node_cases(clock),
    }
    times = {k: [] for k in cases}
    for _ in range(rounds):
        for k, f in cases.items():
            times[k].append(_best(f) * 1e6)
    out = {k: float(np.median(v)) for k, v in times.items()}
    out['node_extra'] = float(np.median(np.subtract(times['node_on'], times['node_off'])))
    return out


def payload_service(repeat: int = 5) -> dict:
    """Executor time of ``~/estimate_payload`` on a full 5 s window at 1 kHz [ms]."""
    from newton_euler_ros import dynamics
    from newton_euler_ros.identification.payload import identify_payload

    logic = _panda_logic(**{'payload_estimation.window': 5.0})
    model = logic.model
    truth = model.with_payload(1.7, [0.02, -0.03, 0.06])
    rng = np.random.default_rng(5)
    t = np.arange(0.0, 5.0, 1e-3) + 10.0
    q = np.repeat(rng.uniform(-1.0, 1.0, (10, model.dof)), len(t) // 10, axis=0)
    zero = np.zeros_like(q)
    effort = dynamics.inverse_dynamics(truth, q, zero, zero) + rng.normal(0.0, 0.05, q.shape)
    names = model.joint_names
    for k in range(len(t)):
        logic.on_joint_state(names, q[k], zero[k], t[k], t[k], effort=effort[k])
    samples = {'t': t, 'q': q, 'qd': zero, 'qdd': zero, 'effort': effort}

    def best(f):
        out = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            est = f()
            out.append(time.perf_counter() - t0)
        return 1e3 * min(out), est

    window_ms, est = best(logic.effort.estimate_payload)
    library_ms, ref = best(lambda: identify_payload(model, samples))
    return {
        'window_ms': window_ms,
        'library_ms': library_ms,
        'samples': len(logic.effort.window),
        'mass': est.mass,
        'mass_difference': abs(est.mass - ref.mass),
    }


def latency(cycles: int = 5) -> dict:
    """Collision latency over DDS [ms] per contact onset (see the module docstring)."""
    import rclpy  # noqa: F401 - fail early without ROS
    from helpers import CONFIG_DIR
    from helpers import load
    from helpers.effort import CENTRES
    from helpers.effort import exact_effort
    from helpers.effort import sine_motion
    from helpers.ros import joint_state
    from helpers.ros import NodeProcess
    from helpers.ros import Probe
    from helpers.ros import unique_name
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Bool

    model = load('panda')
    name = unique_name('bench_effort')
    proc = NodeProcess.module(
        'inverse_dynamics_node',
        name,
        '--params-file',
        str(CONFIG_DIR / 'panda.yaml'),
        '-p',
        'external_torque.gain:=100.0',
        '-p',
        'external_torque.threshold:=[1.0,1.0,1.0,1.0,1.0,1.0,1.0]',
        '-r',
        f'joint_states:=/{name}/joint_states',
    )
    probe = Probe(unique_name('bench_probe'))
    arrivals = []
    probe.node.create_subscription(
        Bool, f'/{name}/collision', lambda m: arrivals.append((time.time(), m.data)), 1000
    )
    try:
        if not proc.wait_for_output('ready', 30):
            return {'error': 'node did not start: ' + proc.output()[-300:]}
        pub = probe.publisher(f'/{name}/joint_states', JointState)
        if not probe.wait_connected(f'/{name}/joint_states', JointState):
            return {'error': 'node never subscribed joint_states'}
        period, on_at = 1.0, 0.6  # contact from 0.6 s to 1.0 s of every cycle
        t = np.arange(0.0, cycles * period, 1.0 / RATE)
        q, qd, qdd = sine_motion(CENTRES['panda'], t)
        contact = (t % period) >= on_at
        free = exact_effort(model, q, qd, qdd, t)
        pushed = exact_effort(model, q, qd, qdd, t, t_step=0.0)
        effort = np.where(contact[:, None], pushed, free)
        start = float(np.ceil(time.time())) + 1.0
        msgs = []
        for k in range(len(t)):
            msg = joint_state(model.joint_names, q[k], qd[k], start + t[k])
            msg.effort = effort[k].tolist()
            msgs.append(msg)

        def play():
            for k, msg in enumerate(msgs):
                while time.time() < start + t[k]:
                    time.sleep(0.0002)
                pub.publish(msg)

        thread = threading.Thread(target=play)
        thread.start()
        while thread.is_alive():
            probe.executor.spin_once(timeout_sec=0.01)
        probe.spin_for(0.3)
        onsets = [start + c * period + on_at for c in range(cycles)]
        out = []
        for onset in onsets:
            first = next((at for at, flag in arrivals if flag and at >= onset), None)
            if first is not None and first < onset + 0.5 * period:
                out.append(1e3 * (first - onset))
        early = any(flag for at, flag in arrivals if at < onsets[0])
        return {'latency_ms': out, 'received': len(arrivals), 'sent': len(t), 'early': early}
    finally:
        probe.close()
        proc.close()


def section(rep, quick: bool = False) -> None:
    """Add the ``make bench`` section to ``rep`` (benchmarks/run.py's Report)."""
    c = cost(5 if quick else 15)
    rep.add(
        '## Measured effort (benchmarks/effort.py)',
        '',
        f"Per JointState with effort, Panda: observer update {c['observer']:.1f} us, tip wrench "
        f"(`external_wrench`, its own Jacobian) {c['wrench']:.1f} us, the node's whole effort "
        f"step (`EffortPipeline.update`: observer, wrench from the observer's Jacobian, "
        f"collision, payload window) {c['pipeline']:.1f} us; the node's logic "
        f"(`on_joint_state`, array.array fields as rclpy gives them) {c['node_on']:.1f} us "
        f"with the observer on, {c['node_off']:.1f} us with `external_torque.enabled` false: "
        f"{c['node_extra']:.1f} us more (median of the per-round differences; the calls evict "
        f"each other's code and data, so this is more than the step alone). In the same rounds "
        f"one `gravity_torques` call took {c['gravity_torques']:.2f} us (1.11 us in the "
        'quiet-machine table above).',
        '',
    )
    rep.target(
        'effort step per message (observer, wrench, collision, payload window)',
        f"{c['pipeline']:.1f} us",
        f'<= {COST_TARGET_US:g} us',
        c['pipeline'] <= COST_TARGET_US,
    )
    p = payload_service()
    rep.add(
        f"`~/estimate_payload` on a full window ({p['samples']} samples, 5 s at 1 kHz, static "
        f"poses): {p['window_ms']:.2f} ms of executor time (the rows are accumulated as the "
        f"samples arrive), against {p['library_ms']:.1f} ms for `identify_payload` on the same "
        f"samples; the masses differ by {p['mass_difference']:.2g} kg (of {p['mass']:.4g}).",
        '',
    )
    rep.target(
        '`~/estimate_payload` executor time, 5 s window at 1 kHz',
        f"{p['window_ms']:.2f} ms",
        f'<= {SERVICE_TARGET_MS:g} ms',
        p['window_ms'] <= SERVICE_TARGET_MS,
    )
    try:
        lat = latency(3 if quick else 5)
    except Exception as exc:  # noqa: BLE001 - no ROS: the section says so
        lat = {'error': repr(exc)}
    if 'error' in lat or not lat['latency_ms']:
        rep.add(f"collision latency: not measured ({lat.get('error', 'no true received')})", '')
        limit = f'<= {LATENCY_TARGET_MS:g} ms'
        rep.target('collision latency (K = 100, 1 kHz)', 'n/a', limit, None)
        return
    ms = lat['latency_ms']
    rep.add(
        'Collision latency over DDS at K = 100 1/s, 1 kHz input, thresholds 1 N·m: '
        f"{', '.join(f'{x:.2f}' for x in ms)} ms (stamp of the first contact sample to the "
        f"arrival of the first true); {lat['received']} of {lat['sent']} estimates received, "
        f"false alarm before the first contact: {lat['early']}.",
        '',
    )
    worst = max(ms)
    rep.target(
        'collision latency (K = 100, 1 kHz), worst of the onsets',
        f'{worst:.2f} ms',
        f'<= {LATENCY_TARGET_MS:g} ms',
        worst <= LATENCY_TARGET_MS and not lat['early'],
    )


class _Print:
    """Report stand-in for a run of this file alone."""

    def add(self, *lines):
        for line in lines:
            print(line)

    def target(self, *row):
        print(' | '.join(str(x) for x in row))


if __name__ == '__main__':
    section(_Print(), quick='--quick' in sys.argv)
