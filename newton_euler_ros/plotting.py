"""
Torque plots over a trajectory (optional extra ``plot``: matplotlib).

:func:`plot_torques` draws one panel per joint: the total feed-forward torque (thick black)
and its parts — inertial ``M(Θ)Θ̈``, velocity ``V(Θ,Θ̇)`` (Coriolis + centrifugal),
gravity ``G(Θ)``, friction ``F(Θ̇)`` (and contact ``Jᵀ F`` when present) — with the effort
limit ``±τ_max`` drawn as dashed red lines when known and the samples beyond it marked
(red shading and crosses, count and peak in the panel title). It uses the object-oriented
API on an Agg canvas (no pyplot, no display needed) and returns the ``Figure``.
"""

from __future__ import annotations

import math

try:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
except ImportError as exc:  # optional extra
    raise ImportError(
        "newton_euler_ros.plotting needs the optional extra 'plot' (matplotlib): "
        "pip install 'newton_euler_ros[plot]' (or apt install python3-matplotlib)"
    ) from exc

import numpy as np

__all__ = ['plot_torques', 'plot_fit', 'save_figure', 'PART_STYLE']

#: label, colour and line style of each part
PART_STYLE = {
    'inertial': ('inertial M(q) qdd', 'tab:blue', '-'),
    'velocity': ('velocity V(q, qd) (Coriolis + centrifugal)', 'tab:orange', '-'),
    'gravity': ('gravity G(q)', 'tab:green', '-'),
    'friction': ('friction F(qd)', 'tab:purple', '-'),
    'contact': ('contact Jᵀ F', 'tab:brown', '-'),
}


def _runs(mask: np.ndarray):
    """(start, end) index pairs of the True runs of a boolean array."""
    idx = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    return list(zip(idx[::2], idx[1::2] - 1))


def plot_torques(
    t,
    parts: dict,
    joint_names,
    *,
    joint_types=None,
    limits=None,
    title: str = '',
    ncols: int | None = None,
) -> Figure:
    """
    One panel per joint (see the module docstring).

    ``parts``: :func:`torque_breakdown`
    output; ``limits``: effort limits per joint (``inf``/0/None = unknown).
    """
    t = np.asarray(t, dtype=float)
    names = list(joint_names)
    n = len(names)
    types = list(joint_types) if joint_types is not None else ['revolute'] * n
    lim = (
        np.full(n, np.inf)
        if limits is None
        else np.array([np.inf if (x is None or not x > 0.0) else float(x) for x in limits])
    )
    ncols = ncols or (1 if n <= 3 else 2)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(6.4 * ncols, 2.5 * nrows + 1.2), layout='constrained')
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(nrows, ncols, i + 1) for i in range(n)]
    total = np.asarray(parts['total'])
    present = [p for p in PART_STYLE if p in parts and (p != 'contact' or np.any(parts[p]))]
    shown = [
        p for p in present if np.any(parts[p])
    ]  # an all-zero part is only named in the legend
    zero = [p for p in present if p not in shown]
    any_limit = False
    any_exceed = False
    for i, ax in enumerate(axes):
        unit = 'N' if types[i] == 'prismatic' else 'N·m'
        for p in shown:
            label, colour, style = PART_STYLE[p]
            ax.plot(t, parts[p][:, i], color=colour, ls=style, lw=1.2)
        tot = total[:, i]
        ax.plot(t, tot, color='black', lw=2.2)
        peak = float(np.max(np.abs(tot))) if tot.size else 0.0
        head = f'{names[i]}: peak |τ| = {peak:.3g} {unit}'
        if math.isfinite(lim[i]):
            any_limit = True
            part_peak = max([peak] + [float(np.max(np.abs(parts[p][:, i]))) for p in shown])
            any_exceed |= _limit_lines(ax, t, tot, lim[i], head, peak, part_peak, unit)
        else:
            ax.set_title(head + ' (no effort limit known)', fontsize=9.5, loc='left')
        ax.set_ylabel(f'τ [{unit}]')
        ax.grid(True, alpha=0.3)
        ax.axhline(0.0, color='grey', lw=0.6)
        if i >= n - ncols:
            ax.set_xlabel('time [s]')
    handles = _torque_legend(shown, zero, any_limit, any_exceed)
    fig.legend(handles=handles, loc='outside lower center', ncol=min(4, len(handles)), fontsize=9)
    fig.suptitle(title or 'feed-forward joint torques', fontsize=12)
    return fig


def _limit_lines(ax, t, tot, limit: float, head: str, peak: float, part_peak: float,
                 unit: str) -> bool:
    """
    Draw a panel's effort limit ``±limit``, the samples beyond it, and the panel's title.

    Returns whether the total torque ``tot`` exceeds the limit anywhere. The scale shows the
    limit lines where the torques reach a quarter of it; otherwise it zooms on the torques
    and says that the limit is off scale.
    """
    ax.axhline(limit, color='red', ls='--', lw=1.2)
    ax.axhline(-limit, color='red', ls='--', lw=1.2)
    over = np.abs(tot) > limit
    head += f' ({100.0 * peak / limit:.0f} % of limit {limit:g})'
    exceeded = bool(np.any(over))
    if exceeded:
        for a, b in _runs(over):
            ax.axvspan(t[a], t[b] if b > a else t[a] + 1e-9, color='red', alpha=0.15, lw=0)
        ax.plot(t[over], tot[over], 'x', color='red', ms=4, mew=1.2)
        head += f' — EXCEEDED at {int(over.sum())} samples'
        ax.set_title(head, fontsize=9.5, color='darkred', loc='left')
    else:
        ax.set_title(head, fontsize=9.5, loc='left')
    if part_peak >= 0.25 * limit:
        top = max(part_peak, limit) * 1.12
    else:  # zoom on the torques; the limit lines are off scale
        top = max(part_peak, 1e-9) * 1.25
        ax.text(
            0.99,
            0.04,
            f'limit ±{limit:g} {unit} off scale',
            transform=ax.transAxes,
            ha='right',
            va='bottom',
            fontsize=8,
            color='red',
        )
    ax.set_ylim(-top, top)
    return exceeded


def _torque_legend(shown, zero, any_limit: bool, any_exceed: bool) -> list:
    """Return the legend of :func:`plot_torques`: the total, each part, the limit marks."""
    handles = [Line2D([], [], color='black', lw=2.2, label='total feed-forward τ')]
    for p in shown:
        label, colour, style = PART_STYLE[p]
        handles.append(Line2D([], [], color=colour, ls=style, lw=1.2, label=label))
    for p in zero:
        label, colour, style = PART_STYLE[p]
        handles.append(
            Line2D([], [], color=colour, ls=':', lw=1.0, label=f'{label}: zero, not drawn')
        )
    if any_limit:
        handles.append(Line2D([], [], color='red', ls='--', lw=1.2, label='effort limit ±τ_max'))
    if any_exceed:
        handles.append(Line2D([], [], color='red', marker='x', ls='none', label='limit exceeded'))
    return handles


def save_figure(fig: Figure, path, dpi: int = 100) -> None:
    fig.savefig(path, dpi=dpi)


def plot_fit(
    t,
    measured,
    predicted,
    joint_names,
    *,
    joint_types=None,
    nrmse=None,
    title: str = '',
    ncols: int | None = None,
) -> Figure:
    """
    Plot measured against predicted effort, one panel per joint.

    Measured (grey) against predicted (black) effort, one panel per joint, with the
    residual (red, thin); ``nrmse`` (per joint) goes into each panel's title.
    """
    t = np.asarray(t, dtype=float)
    measured, predicted = np.asarray(measured), np.asarray(predicted)
    names = list(joint_names)
    n = len(names)
    types = list(joint_types) if joint_types is not None else ['revolute'] * n
    ncols = ncols or (1 if n <= 3 else 2)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(6.4 * ncols, 2.5 * nrows + 1.2), layout='constrained')
    FigureCanvasAgg(fig)
    for i in range(n):
        ax = fig.add_subplot(nrows, ncols, i + 1)
        unit = 'N' if types[i] == 'prismatic' else 'N·m'
        ax.plot(t, measured[:, i], color='0.6', lw=1.0)
        ax.plot(t, predicted[:, i], color='black', lw=1.4)
        ax.plot(t, measured[:, i] - predicted[:, i], color='tab:red', lw=0.6)
        head = names[i] + (f': NRMSE {100.0 * nrmse[i]:.2f} %' if nrmse is not None else '')
        ax.set_title(head, fontsize=9.5, loc='left')
        ax.set_ylabel(f'τ [{unit}]')
        ax.grid(True, alpha=0.3)
        if i >= n - ncols:
            ax.set_xlabel('time [s]')
    handles = [
        Line2D([], [], color='0.6', lw=1.0, label='measured effort'),
        Line2D([], [], color='black', lw=1.4, label='identified model'),
        Line2D([], [], color='tab:red', lw=0.6, label='residual'),
    ]
    fig.legend(handles=handles, loc='outside lower center', ncol=3, fontsize=9)
    fig.suptitle(title or 'identified model on the held-out data', fontsize=12)
    return fig
