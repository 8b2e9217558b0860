"""
The parameters that name a model's tips: ``robot.tip_link(s)``, ``payload.link``.

A chain has one tip (``robot.tip_link``, or ``tool`` for the DH schema); a tree
(``robot.tip_links``) several, and a payload parameter then names the tip it sits on.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from . import inertia as _inertia
from .bounded_text import clip
from .model import finite_float
from .model import finite_vec
from .model import ModelError
from .model import RobotModel

__all__ = ['urdf_tips', 'payload_tip', 'plain_list', 'with_tip_payload']


def plain_list(v):
    """Return a parameter's array value (a tuple, an ``array.array``) as a list; a string as is."""
    return list(v) if not isinstance(v, (str, bytes)) else v


def urdf_tips(flat: Mapping[str, Any]):
    """
    Return the tip of a URDF model: ``robot.tip_link`` (a chain) or ``robot.tip_links``.

    :class:`ModelError` naming the parameter when neither or both are set, or a tip link
    is not a non-empty string.
    """
    tip, tips = flat.get('robot.tip_link', ''), plain_list(flat.get('robot.tip_links', []))
    if isinstance(tips, (str, bytes)):
        raise ModelError('robot.tip_links', 'expected a list of link names')
    if tip and tips:
        raise ModelError(
            'robot.tip_links', 'set either robot.tip_link (a chain) or robot.tip_links, not both'
        )
    if tips:
        bad = [t for t in tips if not isinstance(t, str) or not t]
        if bad:
            raise ModelError('robot.tip_links', 'expected non-empty link names')
        return list(tips)
    if not isinstance(tip, str) or not tip:
        raise ModelError(
            'robot.tip_link', 'required with robot.source: urdf (or robot.tip_links for a tree)'
        )
    return tip


def payload_tip(model: RobotModel, link) -> str | None:
    """
    Return the tip ``payload.link`` names (``''``: the only tip; None: a tree's, not named).

    :class:`ModelError` naming ``payload.link`` when it is not one of the model's tips.
    """
    if not isinstance(link, str):
        raise ModelError('payload.link', 'expected a link name')
    if link == '':
        return model.tips[0] if len(model.tips) == 1 else None
    if link not in model.tips:
        raise ModelError(
            'payload.link',
            f'{clip(link, 80)!r} is not a tip of the model (tips: {list(model.tips)})',
        )
    return link


def with_tip_payload(model: RobotModel, pay: Mapping[str, Any]) -> RobotModel:
    """Put the ``payload`` parameters on the tip ``payload.link`` names."""
    tip = payload_tip(model, pay.get('link', ''))
    t = 0 if tip is None else model.tips.index(tip)
    p = model.tip_frames()[t][3]
    mass = pay.get('mass', p.mass)
    com = plain_list(pay.get('com', p.com))
    inertia = plain_list(pay.get('inertia', _inertia.entries(p.inertia)))
    if tip is None:
        if finite_float('payload.mass', mass) == 0.0 and not np.any(
            finite_vec('payload.inertia', inertia, 6)
        ):
            return model  # no payload: nothing to put on a tip
        raise ModelError(
            'payload.link', f'the model has several tips {list(model.tips)}: name one'
        )
    return model.with_payload(mass, com, inertia, tip=tip)
