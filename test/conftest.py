"""
Shared test setup: an isolated ROS 2 environment, and ``test/`` on ``sys.path``.

``make test`` runs pytest through ``scripts/ros_env.sh`` (own ROS_DOMAIN_ID, discovery on
localhost only, ROS_LOG_DIR/HOME in a temporary folder); the defaults below give the same
isolation when pytest is started directly. Tests import their shared code from the
``helpers`` package (``test/helpers``), never from this file.

The hooks of :mod:`helpers.processes` stop every process a test left running and fail the run
naming it. :data:`SLOW` marks the tests that ``make check`` leaves out (marker ``slow``; all
of them run in ``make test``).
"""

import os
from pathlib import Path
import sys
import tempfile

import pytest

HERE = Path(__file__).resolve().parent
for path in (HERE.parent, HERE):  # the package under test, and the helpers package
    if str(path) not in sys.path:
        sys.path.insert(0, str(path))

#: one BLAS thread in the tests and in every process they start, as the identification
#: workers get (``newton_euler_ros.identification.mapreduce.ONE_BLAS_THREAD``; set before numpy
#: is first imported): OpenBLAS's default of a thread per core only spins on a 2-core machine
#: that runs anything else. test_regressor.py and test_identification_consistent.py took 15.5 s
#: of CPU (27.8 s of wall time) with it, 4.7 s (9.2 s) with one thread, at load average ~6
for _name in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ.setdefault(_name, '1')

_tmp = tempfile.mkdtemp(prefix='ner_test_')
os.environ.setdefault('ROS_DOMAIN_ID', str(10 + os.getpid() % 90))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
os.environ.setdefault('ROS_LOG_DIR', os.path.join(_tmp, 'log'))
os.makedirs(os.environ['ROS_LOG_DIR'], exist_ok=True)

from helpers.processes import pytest_runtest_call  # noqa: E402, F401, I100
from helpers.processes import pytest_runtest_protocol  # noqa: E402, F401
from helpers.processes import pytest_sessionfinish  # noqa: E402, F401


#: tests ``make check`` leaves out (``-m "not slow"``) to stay under 2 minutes on 2 cores, by
#: function name (test_symbolic, test_cli, test_identification, test_identification_io), each
#: with its wall time in a full check-tier run on a 2-core machine at load average ~8 (about 3x
#: its CPU time): 8 min 5 s for the whole tier, 166 s of CPU, of which these took about half.
#: What is left (make check, numba cache warm, one BLAS thread): 67 s of CPU spread over 1,150
#: tests (the 10 costliest 16 s, start-up and collection 6 s); with a cold cache the numba
#: compile of the kernels adds about 57 s at their first use
SLOW = {
    'test_generated_functions_agree_with_numeric_library': 'sympy code generation: 16-29 s each',
    'test_identify_from_csv_writes_a_model_that_predicts_the_robot': '23 s',
    'test_closed_form_text_latex_python': '16 s',
    'test_worked_example_cartesian_identity': (
        'sympy simplification of the Cartesian closed form: 2.6 s of CPU, the costliest test '
        'left (its numbers stay in make check: test_cartesian_matches_numeric_library)'
    ),
    'test_excitation_writes_a_trajectory_starting_and_ending_at_rest': '11 s',
    'test_excitation_search_lowers_the_condition_number': '11 s',
    'test_excitation_rests_at_both_ends_inside_the_limits': 'its Panda excitation search: 28 s',
    'test_two_workers_identify_what_one_worker_does': 'worker processes: 12 s',
    'test_two_workers_and_dask_equal_this_process': '9 s',
}
#: fixtures whose tests ``make check`` leaves out: the simulated Panda recording of
#: test_identification.py takes 36 s to build (its 8 tests 35 s more)
SLOW_FIXTURES = ('recording',)


#: one more try for a ``timing`` test: it calibrates its bound on what the harness achieves,
#: and on a 2-core machine the load can change between the calibration and the measurement
#: (seen: a 100-call service flood's gap 91 ms against a bound of 58 ms calibrated at 40 ms,
#: 31 ms on the retry); a real stall (seconds, before the fixes) fails both tries
TIMING_RERUNS = 1


def pytest_collection_modifyitems(config, items):
    """Mark :data:`SLOW` and the tests of :data:`SLOW_FIXTURES` ``slow``; timing tests' retry."""
    rerun = config.pluginmanager.hasplugin('rerunfailures')
    for item in items:
        name = getattr(item, 'originalname', item.name)
        if name in SLOW or set(SLOW_FIXTURES) & set(getattr(item, 'fixturenames', ())):
            item.add_marker(pytest.mark.slow)
        if rerun and item.get_closest_marker('timing') and not item.get_closest_marker('flaky'):
            item.add_marker(pytest.mark.flaky(reruns=TIMING_RERUNS, reruns_delay=2))


@pytest.fixture(scope='session')
def config_dir():
    from helpers import CONFIG_DIR

    return CONFIG_DIR


@pytest.fixture(scope='session', params=('planar_rr', 'puma560', 'panda', 'stanford'))
def shipped_model(request):
    """Each shipped config, as a RobotModel."""
    from helpers import load

    return load(request.param)


@pytest.fixture(params=('compiled', 'plain'))
def kernel_path(request, monkeypatch):
    """
    Run a test on the compiled path, then on the plain one; the fixture's value names it.

    The plain path as ``NEWTON_EULER_JIT=0`` selects it (``_backend.compiled()`` returns None);
    the compiled one is skipped where numba is unavailable.
    """
    from newton_euler_ros import _backend

    if request.param == 'plain':
        monkeypatch.setattr(_backend, 'compiled', lambda: None)
    elif _backend.compiled() is None:
        pytest.skip(f'numba path unavailable: {_backend.jit_status()}')
    return request.param
