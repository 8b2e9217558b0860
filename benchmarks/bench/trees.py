"""Section "Trees": a 15-joint two-arm torso and a 30-joint humanoid against Pinocchio."""

from __future__ import annotations

import numpy as np

from . import ROOT
from .models import HUMANOID_TIPS
from .models import humanoid_urdf
from .models import N_BATCH
from .models import state
from .report import Report
from .report import table
from .timing import interleaved
from .timing import med
from .timing import ratio
from .timing import us

#: single-call targets (ours / Pinocchio, at most) and the batch target (ours / Pinocchio's
#: rneaInParallel with one thread, at least)
TARGETS = {'inverse_dynamics': 2.0, 'mass_matrix': 3.0}
BATCH_TARGET = 1.0


def tree_models():
    """``[(label, URDF text, RobotModel)]``: the torso fixture of test/urdf and the humanoid."""
    from newton_euler_ros.model import RobotModel

    torso = (ROOT / 'test' / 'urdf' / 'tree_torso.urdf').read_text()
    return [
        ('two-arm torso (15 joints)', torso,
         RobotModel.from_urdf(torso, 'base_link', ['left_tool', 'right_tool'])),
        ('humanoid (30 joints)', humanoid_urdf(),
         RobotModel.from_urdf(humanoid_urdf(), 'pelvis', list(HUMANOID_TIPS))),
    ]


def section_trees(rep: Report, rounds: int):
    from newton_euler_ros import dynamics as dyn
    import pinocchio as pin
    from helpers.reference import PinocchioTree

    rows = []
    for label, xml, m in tree_models():
        ref = PinocchioTree(xml, m)
        pm, pd = ref.pm, ref.pd
        q, qd, qdd = state(m.dof, 3)
        pq, pv, pa = ref.q(q), ref.v(qd), ref.v(qdd)
        want = ref.ours(pin.rnea(pm, pd, pq, pv, pa))
        assert np.allclose(dyn.inverse_dynamics(m, q, qd, qdd), want, atol=1e-9)
        Q, QD, QDD = state(m.dof, 4, N_BATCH)
        order = np.argsort(ref.v_index)  # Pinocchio's joint order (revolute: q = v places)
        qt, qdt, qddt = (np.ascontiguousarray(x[:, order].T) for x in (Q, QD, QDD))
        pool = pin.ModelPool(pm, 1)
        t = interleaved({
            'ours inverse_dynamics': lambda: dyn.inverse_dynamics(m, q, qd, qdd),
            'pin rnea': lambda: pin.rnea(pm, pd, pq, pv, pa),
            'ours mass_matrix': lambda: dyn.mass_matrix(m, q),
            'pin crba': lambda: pin.crba(pm, pd, pq),
        }, rounds)
        b = interleaved({
            'ours batch': lambda: dyn.inverse_dynamics(m, Q, QD, QDD),
            'pin rneaInParallel': lambda: pin.rneaInParallel(1, pool, qt, qdt, qddt),
        }, max(3, rounds // 3), 0.0)
        for name, pin_name in (('inverse_dynamics', 'pin rnea'), ('mass_matrix', 'pin crba')):
            r = ratio(t[f'ours {name}'], t[pin_name])
            ok = r <= TARGETS[name]
            rows.append([label, f'`{name}`', us(med(t[f'ours {name}'])), us(med(t[pin_name])),
                         f'{r:.2f}x', f'<= {TARGETS[name]:g}x', 'PASS' if ok else 'FAIL'])
            rep.target(f'{label} `{name}` / `{pin_name[4:]}`', f'{r:.2f}x',
                       f'<= {TARGETS[name]:g}x', ok)
        rate = N_BATCH / med(b['ours batch'])
        pin_rate = N_BATCH / med(b['pin rneaInParallel'])
        ok = rate / pin_rate >= BATCH_TARGET
        rows.append([label, f'`inverse_dynamics` batch N={N_BATCH:,} [M/s]', f'{rate / 1e6:.2f}',
                     f'{pin_rate / 1e6:.2f}', f'{rate / pin_rate:.2f}x',
                     f'>= {BATCH_TARGET:g}x', 'PASS' if ok else 'FAIL'])
        rep.target(f'{label} batch / rneaInParallel(1 thread)', f'{rate / pin_rate:.2f}x',
                   f'>= {BATCH_TARGET:g}x', ok)
    rep.add('## Kinematic trees against Pinocchio (the same URDF, single calls in us)', '')
    rep.add(*table(['tree', 'function', 'ours (JIT)', 'Pinocchio', 'ours / Pinocchio',
                    'target', 'result'], rows), '')
