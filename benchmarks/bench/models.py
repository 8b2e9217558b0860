"""The robots and states the sections time: the Panda, the Puma and random chains."""

from __future__ import annotations

import numpy as np


N_BATCH = 10_000
SIZES = (2, 3, 5, 7, 10, 15, 20, 25, 30)


def panda():
    from newton_euler_ros import configs
    from newton_euler_ros.model import RobotModel

    return RobotModel.from_yaml(configs.config_path('panda'))


def random_chain(n: int, seed: int = 0):
    """
    Return a random serial chain of ``n`` joints, physically valid inertias.

    Every 4th joint is prismatic.
    """
    from newton_euler_ros import inertia
    from newton_euler_ros.model import Joint
    from newton_euler_ros.model import RobotModel
    from newton_euler_ros.transforms import rpy_matrix

    rng = np.random.default_rng(seed + 1000 * n)
    joints = []
    for i in range(n):
        m = rng.uniform(0.5, 3.0)
        r = rpy_matrix(rng.uniform(-np.pi, np.pi, 3))
        box = inertia.box(m, *rng.uniform(0.05, 0.3, 3))
        joints.append(
            Joint(
                name=f'j{i + 1}',
                type='prismatic' if i % 4 == 3 else 'revolute',
                rotation=rpy_matrix(rng.uniform(-np.pi, np.pi, 3)),
                translation=rng.uniform(-0.2, 0.2, 3),
                mass=m,
                com=rng.uniform(-0.05, 0.05, 3),
                inertia=r @ box @ r.T,
            )
        )
    return RobotModel(
        joints=tuple(joints), name=f'random{n}', tool_translation=np.array([0.0, 0.0, 0.1])
    )


def state(n: int, seed: int = 1, count: int | None = None):
    rng = np.random.default_rng(seed)
    shape = (n,) if count is None else (count, n)
    return (
        rng.uniform(-1.5, 1.5, shape),
        rng.uniform(-1.0, 1.0, shape),
        rng.uniform(-2.0, 2.0, shape),
    )


def puma():
    from newton_euler_ros import configs
    from newton_euler_ros.model import RobotModel

    return RobotModel.from_yaml(configs.config_path('puma560'))
