"""
Shared test setup: an isolated ROS 2 environment, and ``test/`` on ``sys.path``.

``make test`` runs pytest through ``scripts/ros_env.sh`` (own ROS_DOMAIN_ID, discovery on
localhost only, ROS_LOG_DIR/HOME in a temporary folder); the defaults below give the same
isolation when pytest is started directly. Tests import their shared code from the
``helpers`` package (``test/helpers``), never from this file.

The hooks of :mod:`helpers.processes` stop every process a test left running and fail the run
naming it; the ``hypothesis`` profiles ``check`` (``make check``: fewer examples) and ``full``
(the default) are registered here.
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

_tmp = tempfile.mkdtemp(prefix='ner_test_')
os.environ.setdefault('ROS_DOMAIN_ID', str(10 + os.getpid() % 90))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
os.environ.setdefault('ROS_LOG_DIR', os.path.join(_tmp, 'log'))
os.makedirs(os.environ['ROS_LOG_DIR'], exist_ok=True)

from helpers.processes import pytest_runtest_call  # noqa: E402, F401, I100
from helpers.processes import pytest_runtest_protocol  # noqa: E402, F401
from helpers.processes import pytest_sessionfinish  # noqa: E402, F401


@pytest.fixture(scope='session')
def config_dir():
    from helpers import CONFIG_DIR

    return CONFIG_DIR


@pytest.fixture(scope='session', params=('planar_rr', 'puma560', 'panda', 'stanford'))
def shipped_model(request):
    """Each shipped config, as a RobotModel."""
    from helpers import load

    return load(request.param)
