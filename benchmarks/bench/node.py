"""Sections run from their own scripts: node latency and measured effort."""

from __future__ import annotations

from .report import Report


def section_node(rep: Report, quick: bool):
    try:
        import node_latency
    except Exception as exc:  # noqa: BLE001
        rep.add('## Node latency', '', f'node latency benchmark not importable: {exc}', '')
        rep.target('node p99 / echo p99 at 1 kHz', 'n/a', '<= 1.2x', None)
        rep.target('node lost messages at 2 kHz <= echo', 'n/a', '<=', None)
        return
    node_latency.section(rep, quick=quick)


def section_no_node(rep: Report):
    """Add the node-level observer and CPU rows as n/a (``--no-node``)."""
    import node_latency

    from . import node_cpu

    node_latency.observer_targets(rep, None)
    for rate in node_cpu.RATES:
        rep.target(node_cpu.row_name(rate), 'not measured', f'<= {node_cpu.LIMIT:g}x', None)


def section_effort(rep: Report, quick: bool):
    import effort  # benchmarks/effort.py: observer cost and collision latency

    effort.section(rep, quick=quick)
