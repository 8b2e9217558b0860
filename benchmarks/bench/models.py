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


def humanoid_urdf(seed: int = 30) -> str:
    """
    Return a 30-joint humanoid-like tree's URDF: waist 2, arms 2 x 7, head 2, legs 2 x 6.

    Random link inertias and joint placements (seeded); tips ``left_hand``, ``right_hand``,
    ``head``, ``left_foot``, ``right_foot`` (:data:`HUMANOID_TIPS`).
    """
    rng = np.random.default_rng(seed)
    lines = ['<robot name="humanoid30">', '  <link name="pelvis"/>']

    def limb(prefix, parent, n, tip):
        for i in range(n):
            link = f'{prefix}_link{i + 1}'
            a = rng.uniform(0.002, 0.02, 3)
            xyz = ' '.join(f'{v:.4g}' for v in rng.uniform(-0.15, 0.15, 3))
            rpy = ' '.join(f'{v:.4g}' for v in rng.uniform(-0.8, 0.8, 3))
            com = ' '.join(f'{v:.4g}' for v in rng.uniform(-0.05, 0.05, 3))
            lines.extend([
                f'  <link name="{link}"><inertial><origin xyz="{com}"/>'
                f'<mass value="{rng.uniform(0.3, 3.0):.4g}"/><inertia ixx="{a[1] + a[2]:.4g}" '
                f'iyy="{a[0] + a[2]:.4g}" izz="{a[0] + a[1]:.4g}" ixy="0" ixz="0" iyz="0"/>'
                '</inertial></link>',
                f'  <joint name="{prefix}_joint{i + 1}" type="revolute"><parent link="{parent}"/>'
                f'<child link="{link}"/><origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="0 0 1"/>'
                '<limit effort="100" velocity="2" lower="-3" upper="3"/></joint>',
            ])
            parent = link
        lines.extend([f'  <link name="{tip}"/>', f'  <joint name="{tip}_fixed" type="fixed">'
                      f'<parent link="{parent}"/><child link="{tip}"/></joint>'])
        return parent

    chest = limb('waist', 'pelvis', 2, 'chest')
    limb('left_arm', chest, 7, 'left_hand')
    limb('right_arm', chest, 7, 'right_hand')
    limb('neck', chest, 2, 'head')
    limb('left_leg', 'pelvis', 6, 'left_foot')
    limb('right_leg', 'pelvis', 6, 'right_foot')
    return '\n'.join(lines + ['</robot>', ''])


#: the tips of :func:`humanoid_urdf`
HUMANOID_TIPS = ('left_hand', 'right_hand', 'head', 'left_foot', 'right_foot')
