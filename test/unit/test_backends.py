"""
The three ways the single kernel source runs agree to 1e-12.

The numba-compiled path, the plain-Python path (floats) and the vectorized numpy batch path
(plain path, ``(N, n)`` input).

The plain path is selected in-process by making ``_backend.compiled()`` return ``None`` (what
``NEWTON_EULER_JIT=0`` does), and once in a real subprocess with ``NEWTON_EULER_JIT=0``.
"""

import json
import os
import subprocess
import sys

from helpers import load
from helpers import ROOT
from helpers import SHIPPED
from newton_euler_ros import _backend
from newton_euler_ros import _kernels
from newton_euler_ros import dynamics as dyn
from newton_euler_ros.kernel_inputs import ext_row
import numpy as np
import pytest

TOL = 1e-12
PAYLOAD = {
    'mass': 1.3,
    'com': [0.01, -0.02, 0.05],
    'inertia': [0.011, 0.02, 0.015, 0.001, -0.0005, 0.002],
}
CONTACT = ([3.0, -2.0, 5.0], [0.4, -0.5, 0.6])

jit = _backend.compiled()
needs_jit = pytest.mark.skipif(
    jit is None, reason=f'numba path unavailable: {_backend.jit_status()}'
)


@pytest.fixture(scope='module', params=SHIPPED)
def model(request):
    # friction with a look-ahead, payload, contact and armature: every term of every path runs
    m = load(request.param).with_payload(**PAYLOAD).with_contact(*CONTACT)
    n = m.dof
    m = m.with_armature(np.linspace(0.05, 0.3, n))
    return m.with_friction(
        viscous=np.linspace(0.1, 0.5, n),
        coulomb=np.linspace(1.0, 0.2, n),
        static=np.linspace(1.5, 0.3, n),
        velocity_threshold=0.05,
        breakaway_lookahead=0.01,
    )


#: a hang guard, not a time limit: a child with an empty kernel cache compiles every kernel
#: (75 s alone on a 2-core machine, measured; longer beside another compiling process)
HANG_GUARD_S = 600


def _states(model, count=6, seed=1):
    rng = np.random.default_rng(seed)
    n = model.dof
    q, qd, qdd = (
        rng.uniform(-2, 2, (count, n)),
        rng.uniform(-2, 2, (count, n)),
        rng.uniform(-4, 4, (count, n)),
    )
    qd[0, 0] = 0.01  # inside the friction band
    return q, qd, qdd


def evaluate(model, q, qd, qdd):
    """Every public function at every state, single calls and batches (a dict of arrays)."""
    out = {}
    single = {
        'inverse_dynamics': lambda a, b, c: dyn.inverse_dynamics(model, a, b, c),
        'inverse_dynamics_no_gravity': lambda a, b, c: dyn.inverse_dynamics(
            model, a, b, c, gravity=False
        ),
        'inverse_dynamics_no_friction': lambda a, b, c: dyn.inverse_dynamics(
            model, a, b, c, friction=False
        ),
        'inverse_dynamics_contact': lambda a, b, c: dyn.inverse_dynamics(
            model, a, b, c, contact=([1, 0, 0], [0, 0, 1])
        ),
        'gravity_torques': lambda a, b, c: dyn.gravity_torques(model, a),
        'velocity_torques': lambda a, b, c: dyn.velocity_torques(model, a, b),
        'mass_matrix': lambda a, b, c: dyn.mass_matrix(model, a),
        'contact_torques': lambda a, b, c: dyn.contact_torques(model, a),
        'friction_torques': lambda a, b, c: dyn.friction_torques(model, a, b, c),
        'forward_dynamics': lambda a, b, c: dyn.forward_dynamics(model, a, b, 10 * c),
        'forward_kinematics': lambda a, b, c: dyn.forward_kinematics(model, a),
        'jacobian_tool': lambda a, b, c: dyn.jacobian(model, a, frame='tool'),
        'jacobian_base': lambda a, b, c: dyn.jacobian(model, a, frame='base'),
        'jacobian_derivative_tool': lambda a, b, c: dyn.jacobian_derivative(
            model, a, b, frame='tool'
        ),
        'jacobian_derivative_base': lambda a, b, c: dyn.jacobian_derivative(
            model, a, b, frame='base'
        ),
        'forward_dynamics_no_friction': lambda a, b, c: dyn.forward_dynamics(
            model, a, b, 10 * c, friction=False
        ),
        'coriolis_matrix': lambda a, b, c: dyn.coriolis_matrix(model, a, b),
        'coriolis_B': lambda a, b, c: dyn.coriolis_centrifugal(model, a)[0],
        'coriolis_C': lambda a, b, c: dyn.coriolis_centrifugal(model, a)[1],
        'kinetic_energy': lambda a, b, c: dyn.kinetic_energy(model, a, b),
        'potential_energy': lambda a, b, c: dyn.potential_energy(model, a),
    }
    for name, f in single.items():
        out[name] = np.array([f(a, b, c) for a, b, c in zip(q, qd, qdd)])
    # the same through lists and read-only / strided arrays (the compiled entry points' inputs)
    ro = q.copy()
    ro.setflags(write=False)
    wide = np.repeat(q, 2, axis=1)[:, ::2]  # non-contiguous rows
    out['inverse_dynamics_lists'] = np.array(
        [
            dyn.inverse_dynamics(model, a.tolist(), b.tolist(), c.tolist())
            for a, b, c in zip(q, qd, qdd)
        ]
    )
    out['inverse_dynamics_readonly'] = np.array(
        [dyn.inverse_dynamics(model, a, b, c) for a, b, c in zip(ro, qd, qdd)]
    )
    lists = {
        'velocity_torques': lambda a, b, c: dyn.velocity_torques(model, a, b),
        'forward_dynamics_no_friction': lambda a, b, c: dyn.forward_dynamics(
            model, a, b, [10 * x for x in c], friction=False
        ),
        'jacobian_tool': lambda a, b, c: dyn.jacobian(model, a),
        'jacobian_derivative_base': lambda a, b, c: dyn.jacobian_derivative(
            model, tuple(a), tuple(b), frame='base'
        ),
        'coriolis_matrix': lambda a, b, c: dyn.coriolis_matrix(model, a, b),
        'kinetic_energy': lambda a, b, c: dyn.kinetic_energy(model, tuple(a), tuple(b)),
        'kinetic_energy_mixed': lambda a, b, c: dyn.kinetic_energy(model, a, tuple(b)),
    }
    for name, f in lists.items():
        out[f'{name}_lists'] = np.array(
            [f(a.tolist(), b.tolist(), c.tolist()) for a, b, c in zip(q, qd, qdd)]
        )
    out['kinetic_energy_mixed'] = out.pop('kinetic_energy_mixed_lists')  # a list and a tuple
    out['mass_matrix_strided'] = np.array([dyn.mass_matrix(model, a) for a in wide])
    out['coriolis_matrix_strided'] = np.array(
        [dyn.coriolis_matrix(model, a, b) for a, b in zip(wide, qd)]
    )
    out['gravity_torques_strided'] = np.array([dyn.gravity_torques(model, a) for a in wide])
    batch = {
        'inverse_dynamics': dyn.inverse_dynamics(model, q, qd, qdd),
        'inverse_dynamics_no_gravity': dyn.inverse_dynamics(model, q, qd, qdd, gravity=False),
        'gravity_torques': dyn.gravity_torques(model, q),
        'velocity_torques': dyn.velocity_torques(model, q, qd),
        'mass_matrix': dyn.mass_matrix(model, q),
        'contact_torques': dyn.contact_torques(model, q),
        'forward_dynamics': dyn.forward_dynamics(model, q, qd, 10 * qdd),
        'forward_dynamics_no_friction': dyn.forward_dynamics(
            model, q, qd, 10 * qdd, friction=False
        ),
        'kinetic_energy': dyn.kinetic_energy(model, q, qd),
        'coriolis_matrix': dyn.coriolis_matrix(model, q, qd),
        'jacobian_tool': dyn.jacobian(model, q, frame='tool'),
        'jacobian_base': dyn.jacobian(model, q, frame='base'),
        'jacobian_derivative_tool': dyn.jacobian_derivative(model, q, qd, frame='tool'),
        'jacobian_derivative_base': dyn.jacobian_derivative(model, q, qd, frame='base'),
    }
    for name, value in batch.items():
        out[f'batch_{name}'] = value
    return out


def _counting(mp):
    """Wrap the plain kernels so a test can see which path ran."""
    calls = {'n': 0}
    for name in (
        'rnea',
        'crba',
        'forward_kinematics',
        'jacobian',
        'forward_dynamics',
        'kinetic_energy',
        'coriolis',
        'jacobian_to_tool',
    ):
        original = getattr(_kernels, name)

        def wrapper(*args, _f=original):
            calls['n'] += 1
            return _f(*args)

        mp.setattr(_kernels, name, wrapper)
    return calls


def _plain_results(model, *state):
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(_backend, 'compiled', lambda: None)
        calls = _counting(mp)
        out = evaluate(model, *state)
        assert calls['n'] > 0  # the plain kernels really ran
        return out


def _compiled_results(model, *state):
    with pytest.MonkeyPatch.context() as mp:
        calls = _counting(mp)
        out = evaluate(model, *state)
        assert calls['n'] == 0  # the compiled copy never calls the Python kernels
        return out


def _compare(a, b, what):
    assert a.keys() == b.keys()
    worst = 0.0
    for key in a:
        x, y = np.asarray(a[key]), np.asarray(b[key])
        assert x.shape == y.shape, key
        diff = float(np.max(np.abs(x - y))) if x.size else 0.0
        scale = max(1.0, float(np.max(np.abs(y)))) if y.size else 1.0
        assert diff <= TOL * scale, f'{what}: {key} differs by {diff:.3g}'
        worst = max(worst, diff / scale)
    return worst


@needs_jit
def test_compiled_and_plain_paths_agree(model):
    state = _states(model)
    compiled = _compiled_results(model, *state)
    plain_ = _plain_results(model, *state)
    worst = _compare(compiled, plain_, 'compiled vs plain')
    print(f'\n{model.name}: compiled vs plain max relative difference {worst:.3g}')


def test_vectorized_batch_equals_plain_single_calls(model):
    """
    Plain path only: the numpy-vectorized kernels on (N, n) equal the float kernels.

    Row by row.
    """
    state = _states(model, seed=2)
    res = _plain_results(model, *state)
    for name in (
        'inverse_dynamics',
        'inverse_dynamics_no_gravity',
        'gravity_torques',
        'velocity_torques',
        'mass_matrix',
        'contact_torques',
        'forward_dynamics',
        'forward_dynamics_no_friction',
        'kinetic_energy',
        'coriolis_matrix',
        'jacobian_tool',
        'jacobian_base',
        'jacobian_derivative_tool',
        'jacobian_derivative_base',
    ):
        np.testing.assert_allclose(
            res[f'batch_{name}'],
            res[name],
            rtol=0,
            atol=TOL * max(1.0, np.abs(res[name]).max()),
            err_msg=name,
        )


@needs_jit
def test_compiled_batch_equals_compiled_single_calls(model):
    res = evaluate(model, *_states(model, seed=3))
    for name in (
        'inverse_dynamics',
        'gravity_torques',
        'velocity_torques',
        'mass_matrix',
        'forward_dynamics',
        'forward_dynamics_no_friction',
        'kinetic_energy',
        'coriolis_matrix',
        'jacobian_tool',
        'jacobian_base',
        'jacobian_derivative_tool',
        'jacobian_derivative_base',
    ):
        np.testing.assert_allclose(
            res[f'batch_{name}'],
            res[name],
            rtol=0,
            atol=TOL * max(1.0, np.abs(res[name]).max()),
            err_msg=name,
        )


def test_lists_and_tuples_give_the_array_results(model):
    """The fast paths convert lists/tuples once; the numbers are those of the arrays."""
    res = evaluate(model, *_states(model, seed=5))
    for name in (
        'velocity_torques',
        'forward_dynamics_no_friction',
        'jacobian_tool',
        'jacobian_derivative_base',
        'coriolis_matrix',
        'kinetic_energy',
        'inverse_dynamics',
    ):
        np.testing.assert_array_equal(res[f'{name}_lists'], res[name], err_msg=name)
    np.testing.assert_allclose(res['kinetic_energy_mixed'], res['kinetic_energy'], rtol=1e-15)


#: the functions whose lists and tuples take a ``*_packed_entry``: (entry, names of the
#: arguments, the call)
PACKED = {
    'inverse_dynamics': (
        'rnea_packed_entry',
        ('q', 'qd', 'qdd'),
        lambda m, a, b, c: dyn.inverse_dynamics(m, a, b, c),
    ),
    'velocity_torques': (
        'velocity_packed_entry',
        ('q', 'qd'),
        lambda m, a, b, c: dyn.velocity_torques(m, a, b),
    ),
    'forward_dynamics': (
        'forward_dynamics_packed_entry',
        ('q', 'qd', 'tau'),
        lambda m, a, b, c: dyn.forward_dynamics(m, a, b, c, friction=False),
    ),
    'jacobian_derivative': (
        'jacobian_packed_entry',
        ('q', 'qd'),
        lambda m, a, b, c: dyn.jacobian_derivative(m, a, b, frame='base'),
    ),
    'coriolis_matrix': (
        'coriolis_packed_entry',
        ('q', 'qd'),
        lambda m, a, b, c: dyn.coriolis_matrix(m, a, b),
    ),
    'kinetic_energy': (
        'kinetic_energy_packed_entry',
        ('q', 'qd'),
        lambda m, a, b, c: dyn.kinetic_energy(m, a, b),
    ),
}


@needs_jit
@pytest.mark.parametrize('name', PACKED)
def test_lists_take_the_packed_entry_and_bad_lists_are_named(model, name):
    entry, args, f = PACKED[name]
    q, qd, qdd = (x[0] for x in _states(model, seed=6))
    lists = [q.tolist(), qd.tolist(), qdd.tolist()]
    with pytest.MonkeyPatch.context() as mp:
        calls = []
        original = getattr(jit, entry)

        def spy(*a):
            calls.append(original(*a))
            return calls[-1]

        mp.setattr(jit, entry, spy)
        arrays = f(model, q, qd, qdd)
        np.testing.assert_array_equal(f(model, *lists), arrays)
        np.testing.assert_array_equal(f(model, tuple(q), lists[1], tuple(qdd)), arrays)
        ints = [int(round(x)) for x in lists[0]]
        np.testing.assert_array_equal(
            f(model, ints, *lists[1:]), f(model, np.array(ints, dtype=float), qd, qdd)
        )
        assert len(calls) == 3 and all(c is True or c == c for c in calls)  # ke: a float
        # the packed entry sees only the total count: the lengths are checked per argument
        with pytest.raises(ValueError, match=r'q: expected shape'):
            f(model, lists[0] + [0.0], lists[1][:-1], lists[2])
        bad = list(lists[1])
        bad[-1] = float('nan')
        with pytest.raises(
            ValueError, match=rf"qd: non-finite value for joint '{model.joint_names[-1]}'"
        ):
            f(model, lists[0], bad, lists[2])
        words = [list(x) for x in lists]
        words[len(args) - 1] = ['x'] * model.dof
        with pytest.raises(ValueError, match=rf'{args[-1]}: expected numbers'):
            f(model, *words)
        with pytest.raises(ValueError, match=r'q: expected numbers'):
            f(model, set(lists[0]), *lists[1:])


@needs_jit
def test_kernel_functions_directly(model):
    """_kernels on Python floats vs the compiled copy on arrays, same inputs."""
    q, qd, qdd = (x[0] for x in _states(model, seed=4))
    n = model.dof
    k = model.kernel_data()
    rows = model.kernel_rows()
    c, s = np.cos(q), np.sin(q)
    ext = ext_row([0.0, 0.0, -9.81], [1.0, 2.0, 3.0], [0.1, 0.2, 0.3])  # a fixed base
    tau_p = [0.0] * n
    _kernels.rnea(
        rows, c.tolist(), s.tolist(), q.tolist(), qd.tolist(), qdd.tolist(), ext.tolist(), tau_p
    )
    tau_c = np.empty(n)
    jit.rnea(k, c, s, q, qd, qdd, ext, tau_c)
    np.testing.assert_allclose(tau_c, tau_p, rtol=0, atol=TOL * max(1.0, np.abs(tau_c).max()))
    m_p = [[0.0] * n for _ in range(n)]
    _kernels.crba(rows, c.tolist(), s.tolist(), q.tolist(), m_p)
    m_c = np.empty((n, n))
    jit.crba(k, c, s, q, m_c)
    np.testing.assert_allclose(m_c, m_p, rtol=0, atol=TOL * max(1.0, np.abs(m_c).max()))


def test_jit_status_and_disable_flag_in_a_subprocess():
    """NEWTON_EULER_JIT=0 really selects the plain path, and it gives the compiled numbers."""
    code = (
        'import json, sys, numpy as np\n'
        "sys.path.insert(0, 'test')\n"
        'from helpers import load\n'
        'from newton_euler_ros import dynamics as dyn, _backend\n'
        "m = load('panda').with_payload(mass=1.3, com=[0.01, -0.02, 0.05])"
        '.with_contact([3, -2, 5], [0.4, -0.5, 0.6])\n'
        'rng = np.random.default_rng(9)\n'
        'q, qd, qdd = rng.uniform(-2, 2, (3, 7))\n'
        "print(json.dumps({'status': dyn.jit_status(),\n"
        "  'compiled': _backend.compiled() is not None,\n"
        "  'tau': dyn.inverse_dynamics(m, q, qd, qdd).tolist(),\n"
        "  'M': dyn.mass_matrix(m, q).tolist(),\n"
        "  'G': dyn.gravity_torques(m, q).tolist(),\n"
        "  'J': dyn.jacobian_derivative(m, q, qd).tolist()}))\n"
    )
    results = {}
    for flag in ('0', '1'):
        env = dict(os.environ, NEWTON_EULER_JIT=flag)
        proc = subprocess.run(
            [sys.executable, '-c', code],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
            timeout=HANG_GUARD_S,
        )
        assert proc.returncode == 0, proc.stderr
        results[flag] = json.loads(proc.stdout.strip().splitlines()[-1])
    assert results['0']['compiled'] is False and 'NEWTON_EULER_JIT=0' in results['0']['status']
    if jit is not None:
        assert results['1']['compiled'] is True and results['1']['status'] == 'compiled (numba)'
    for key in ('tau', 'M', 'G', 'J'):
        np.testing.assert_allclose(results['0'][key], results['1'][key], rtol=0, atol=TOL * 100)


@pytest.mark.skipif(jit is None, reason='numba not installed')
def test_loading_the_jit_does_not_import_scipy_linalg_and_leaves_it_importable():
    """Keep numba's BLAS probe from importing scipy.linalg (0.25 s); nothing else changes."""
    code = (
        'import json, sys, numpy as np, numba\n'
        'from newton_euler_ros import dynamics as dyn\n'
        'dyn.warmup()\n'
        "hidden = 'scipy.linalg' not in sys.modules\n"
        'import scipy.linalg\n'
        'dot = numba.njit(lambda a, b: np.dot(a, b))\n'
        "print(json.dumps({'hidden': hidden, 'status': dyn.jit_status(),\n"
        "  'solve': scipy.linalg.solve([[2.0]], [1.0]).tolist(),\n"
        "  'dot': float(dot(np.ones(3), np.arange(3.0)))}))\n"
    )
    proc = subprocess.run(
        [sys.executable, '-c', code], cwd=ROOT, capture_output=True, text=True,
        timeout=HANG_GUARD_S,
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out['status'].startswith('compiled (numba)'), out
    assert (out['hidden'], out['solve'], out['dot']) == (True, [0.5], 3.0), out


#: drives every control path of the node's logic after ``warmup('control')``; prints what was
#: not loaded before and what loaded meanwhile (entries, and overloads of any kernel)
_CONTROL_PATHS = """
import array, json, sys
from types import SimpleNamespace
sys.path.insert(0, 'test')
import numpy as np
from helpers import CONFIG_DIR
from newton_euler_ros import _backend, dynamics
from newton_euler_ros.node import InverseDynamicsLogic
from newton_euler_ros.parameters import flatten, load_params_file
dynamics.warmup('control')
mod = _backend.compiled()
def loaded():
    return {name: len(kernel.overloads) for name, kernel in mod.KERNELS.items()} | {
        name: name not in mod.PENDING_ENTRIES for name in mod.ENTRIES}
pending, before = sorted(mod.PENDING_ENTRIES), loaded()
flat = flatten(load_params_file(CONFIG_DIR / 'panda.yaml'))
logic = InverseDynamicsLogic(flat)
names = list(logic.model.joint_names)
rng = np.random.default_rng(3)
t = 1.0
def state(effort=True, kind=np.asarray):
    global t
    t += 1e-3
    q, qd, e = rng.uniform(-1.0, 1.0, (3, 7))
    logic.on_joint_state(names, kind(q), kind(qd), t, t, effort=kind(e) if effort else ())
for _ in range(40):
    state()
for _ in range(3):
    state(effort=False)
    state(kind=lambda x: array.array('d', x))
logic.on_accelerations(list(rng.uniform(-1, 1, 7)), t)
state()
ref = SimpleNamespace(positions=[0.1] * 7, velocities=[0.2] * 7, accelerations=[0.3] * 7)
logic.on_reference(names, [ref], t)
state()
logic.on_wrench([1.0, 2.0, 3.0], [0.1, 0.2, 0.3], '', t, t)
state()
logic.annotate(names, [ref] * 5)
logic.diagnostics(t)
after = loaded()
print(json.dumps({'pending': pending, 'new': sorted(k for k in after if after[k] != before[k]),
                  'outputs': logic.outputs, 'estimates': logic.effort.observer.samples}))
"""


@pytest.mark.skipif(jit is None, reason='numba not installed')
def test_control_warmup_loads_all_the_node_control_path_calls():
    """
    After ``warmup('control')`` no control path of the node loads or compiles a kernel.

    Joint states with and without effort, as arrays and as array.array, accelerations, a
    reference, a contact wrench, a trajectory; the other entries stay unloaded.
    """
    proc = subprocess.run(
        [sys.executable, '-c', _CONTROL_PATHS], cwd=ROOT, capture_output=True, text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out['new'] == [], out
    assert out['outputs'] >= 45 and out['estimates'] > 30, out
    assert 'regressor_entry' in out['pending'] and 'coriolis_entry' in out['pending'], out


@needs_jit
def test_the_compiled_cache_is_keyed_on_every_kernel_file(tmp_path):
    """
    Every compiled kernel's cache index carries the hash of all the kernel files.

    numba stamps an index with the defining file alone, but a compiled kernel holds the code of
    the kernels it calls from other files: a change in any file must make every index stale.
    """
    stamp = _backend.kernel_stamp()
    jit.rnea_entry  # loads the entry (and its cache)
    kernels = [*jit.KERNELS.values(), jit.rnea_entry]
    assert len(jit.KERNELS) > 50
    assert {k._cache._cache_file._source_stamp for k in kernels} == {stamp}
    folder = os.path.dirname(_kernels.__file__)
    copy = tmp_path / 'kernels'
    copy.mkdir()
    for name in os.listdir(folder):
        if name.endswith('.py'):
            (copy / name).write_bytes(open(os.path.join(folder, name), 'rb').read())
    assert _backend.kernel_stamp(str(copy)) == stamp
    layout = copy / 'layout.py'
    layout.write_text(layout.read_text() + '\n')
    assert _backend.kernel_stamp(str(copy)) != stamp


def test_plain_path_validates_input_like_the_compiled_path(model):
    n = model.dof
    z = np.zeros(n)
    bad = z.copy()
    bad[-1] = np.nan
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(_backend, 'compiled', lambda: None)
        with pytest.raises(
            ValueError, match=rf"q: non-finite value for joint '{model.joint_names[-1]}'"
        ):
            dyn.inverse_dynamics(model, bad, z, z)
        with pytest.raises(ValueError, match=r'qd: expected shape'):
            dyn.inverse_dynamics(model, z, np.zeros(n + 1), z)
    with pytest.raises(
        ValueError, match=rf"q: non-finite value for joint '{model.joint_names[-1]}'"
    ):
        dyn.inverse_dynamics(model, bad, z, z)
    with pytest.raises(
        ValueError, match=rf"q: non-finite value for joint '{model.joint_names[-1]}'"
    ):
        dyn.mass_matrix(model, bad)
    with pytest.raises(
        ValueError, match=rf"q: non-finite value for joint '{model.joint_names[-1]}'"
    ):
        dyn.gravity_torques(model, bad)
    with pytest.raises(ValueError, match=r'qdd: expected shape'):
        dyn.inverse_dynamics(model, z, z, np.zeros(n - 1))
