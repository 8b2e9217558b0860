"""
Imported by the process local workers are forked from: the reduction's kernels, loaded once.

A spawned worker spent 1.3 s before its first chunk (imports 0.4 s, numba's cache 0.85 s;
a cold cache: every worker compiled for ~5 s). The forkserver of
:func:`.mapreduce.start_workers` imports this module once, each worker is then a fork of a
warm process. A failed warm-up is no error: the workers then load what they need themselves.
"""

import numpy as np


def _warm() -> None:
    """Reduce two samples of a shipped 2-joint arm: the kernels do not depend on the model."""
    from . import streaming  # noqa: F401 - what the workers unpickle their tasks with
    from .base import base_parameters
    from .normal import normal_equations
    from .normal import Samples
    from ..configs import config_path
    from ..model import RobotModel

    model = RobotModel.from_yaml(config_path('planar_rr'))
    z = np.full((2, model.dof), 0.1)
    samples = Samples(np.arange(2.0), z, z, z, z)
    normal_equations(model, samples, base_parameters(model))


try:
    _warm()
except Exception:  # noqa: BLE001 - the workers then do it themselves
    pass
