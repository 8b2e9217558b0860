"""URDFs built in code for the hardening tests: planar chains of any length, huge trees."""

from __future__ import annotations

ZERO_INERTIA = 'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"'


def planar_chain(n: int, mass: float = 1.0, effort: float = 50.0) -> str:
    """``n`` revolute joints about z, links 1 m apart with point masses ``mass`` at their
    tips, from link ``base`` to link ``tip`` (the same chain ends for every ``n``)."""
    parts = ['<?xml version="1.0"?>', f'<robot name="chain{n}">', '<link name="base"/>']
    parent = 'base'
    for i in range(1, n + 1):
        child = 'tip' if i == n else f'link{i}'
        origin = '0 0 0' if i == 1 else '1 0 0'
        parts.append(
            f'<joint name="joint{i}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{origin}" rpy="0 0 0"/><axis xyz="0 0 1"/>'
            f'<limit effort="{effort}" lower="-3" upper="3" velocity="2"/></joint>'
        )
        parts.append(
            f'<link name="{child}"><inertial><origin xyz="1 0 0"/><mass value="{mass}"/>'
            f'<inertia {ZERO_INERTIA}/></inertial></link>'
        )
        parent = child
    parts.append('</robot>')
    return '\n'.join(parts)


def with_disconnected_chain(urdf: str, links: int) -> str:
    """``urdf`` plus a chain of ``links`` links (fixed joints) attached to nothing."""
    extra = ['<link name="orphan0"/>']
    extra += [
        f'<link name="orphan{i}"/><joint name="orphan_joint{i}" type="fixed">'
        f'<parent link="orphan{i - 1}"/><child link="orphan{i}"/></joint>'
        for i in range(1, links)
    ]
    return urdf.replace('</robot>', '\n'.join(extra) + '\n</robot>')
