"""ROS 2's docstring rules (ament_pep257) on the whole package, as ``ros2 pkg create`` sets up."""

from ament_pep257.main import main
import pytest


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    rc = main(argv=['.', 'test'])
    assert rc == 0, 'Found code style errors / warnings'
