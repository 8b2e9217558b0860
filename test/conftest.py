"""Shared test setup: an isolated ROS 2 environment and the shipped models.

``make test`` runs pytest through ``scripts/ros_env.sh`` (own ROS_DOMAIN_ID, discovery on
localhost only, ROS_LOG_DIR/HOME in a temporary folder); the defaults below give the same
isolation when pytest is started directly.
"""
import os
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

_tmp = tempfile.mkdtemp(prefix="ner_test_")
os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_LOG_DIR", os.path.join(_tmp, "log"))
os.makedirs(os.environ["ROS_LOG_DIR"], exist_ok=True)

CONFIG_DIR = ROOT / "config"
SHIPPED = ("planar_rr", "puma560", "panda", "stanford")


@pytest.fixture(scope="session")
def config_dir():
    return CONFIG_DIR


def load(name):
    from newton_euler_ros.model import RobotModel

    return RobotModel.from_yaml(CONFIG_DIR / f"{name}.yaml")


@pytest.fixture(scope="session", params=SHIPPED)
def shipped_model(request):
    """Each shipped config, as a RobotModel."""
    return load(request.param)
