"""
A :class:`~newton_euler_ros.symbolic.ClosedForm` as text, LaTeX and a standalone module.

Text and LaTeX write ``c12``/``s2`` for ``cos(q1 + q2)``/``sin q2``; unsimplified entries go
through ``sympy.cse`` (common subexpressions ``x0, x1, ...`` first). The generated Python
module imports ``math`` only.
"""

from __future__ import annotations

from typing import Sequence

import sympy as sp
from sympy.printing.latex import LatexPrinter
from sympy.printing.pycode import PythonCodePrinter
from sympy.printing.str import StrPrinter

from .closed_form import ClosedForm
from .closed_form import SIMPLIFY_MAX_DOF


def _angle_indices(arg, cf: ClosedForm):
    """``q1 + q2`` → "12" (sum of distinct joint angles with coefficient 1), else None."""
    terms = sp.Add.make_args(arg)
    idx = []
    for t in terms:
        if t in cf.q:
            idx.append(cf.q.index(t) + 1)
        else:
            return None
    idx.sort()
    if len(set(idx)) != len(idx):
        return None
    return ('' if max(idx) < 10 else ',').join(str(i) for i in idx)


class _TextPrinter(StrPrinter):

    def __init__(self, cf, settings=None):
        super().__init__(settings or {})
        self.cf = cf

    def _trig(self, letter, expr):
        ix = _angle_indices(expr.args[0], self.cf)
        if ix is None:
            return StrPrinter._print_Function(self, expr)
        return f'{letter}{ix}'

    def _print_cos(self, expr):
        return self._trig('c', expr)

    def _print_sin(self, expr):
        return self._trig('s', expr)


class _LatexPrinter(LatexPrinter):

    def __init__(self, cf, settings=None):
        names = {}
        for i in range(cf.n):
            base = 'd' if cf.prismatic[i] else r'\theta'
            names[cf.q[i]] = f'{base}_{{{i + 1}}}'
            names[cf.qd[i]] = rf'\dot{{{base}}}_{{{i + 1}}}'
            names[cf.qdd[i]] = rf'\ddot{{{base}}}_{{{i + 1}}}'
        super().__init__(dict(settings or {}, symbol_names=names))
        self.cf = cf

    def _trig(self, letter, expr, exp=None):
        ix = _angle_indices(expr.args[0], self.cf)
        if ix is None:
            fn = LatexPrinter._print_Function
            return fn(self, expr, exp) if exp is not None else fn(self, expr)
        s = f'{letter}_{{{ix}}}'
        return f'{s}^{{{exp}}}' if exp is not None else s

    def _print_cos(self, expr, exp=None):
        return self._trig('c', expr, exp)

    def _print_sin(self, expr, exp=None):
        return self._trig('s', expr, exp)


_LABELS = {'tau': 'tau', 'M': 'M', 'V': 'V', 'G': 'G', 'B': 'B', 'C': 'C', 'F': 'F'}
_LATEX_LABELS = {'tau': r'\tau', 'M': 'M', 'V': 'V', 'G': 'G', 'B': 'B', 'C': 'C', 'F': 'F'}


def _blocks(cf: ClosedForm, quantities, extra):
    """(text label, latex label, [(index, expr)]) per quantity, then the ``extra`` matrices."""
    out = []
    items = [(_LABELS[q], _LATEX_LABELS[q], cf.quantity(q)) for q in quantities] + list(
        extra or []
    )
    for lab, llab, m in items:
        ent = []
        vector = lab in ('tau', 'V', 'G', 'F', 'V_X', 'G_X')
        for i in range(m.rows):
            for j in range(m.cols):
                ent.append((f'{i + 1}' if vector else f'{i + 1},{j + 1}', m[i, j]))
        if ent:
            out.append((lab, llab, ent))
    return out


def _header(cf: ClosedForm) -> list[str]:
    lines = [
        f"closed form of {cf.model.name} ({cf.n} joints: {', '.join(cf.joint_names)})",
        'notation: q_i = joint i position, qd_i, qdd_i its velocity, acceleration; '
        'c1 = cos(q1), s12 = sin(q1 + q2)',
    ]
    if cf.values:
        lines.append('parameters: ' + ', '.join(f'{k} = {v:g}' for k, v in cf.values.items()))
    if not cf.simplified:
        lines.append(
            f'(not simplified: dof > {SIMPLIFY_MAX_DOF} or simplify=False; '
            'common subexpressions x0, x1, ... shown)'
        )
    return lines


def _rows(cf: ClosedForm, quantities, extra):
    """
    Yield per block ``(label, latex_label, substitutions, [(index, expr)])``.

    The entries as they are when simplified, else through ``sympy.cse`` (common
    subexpressions x0, x1, ... first).
    """
    for lab, llab, ent in _blocks(cf, quantities, extra):
        if cf.simplified:
            yield lab, llab, [], ent
        else:
            subs, red = sp.cse([e for _, e in ent])
            yield lab, llab, subs, [(idx, e) for (idx, _), e in zip(ent, red)]


def to_text(cf: ClosedForm, quantities: Sequence[str] = ('tau',), extra=None) -> str:
    """
    Plain text of ``quantities`` (names of :data:`QUANTITIES`) and ``extra`` matrices.

    ``extra``: ``(label, latex_label, Matrix)`` triples, e.g. the Cartesian ``M_X``.
    """
    pr = _TextPrinter(cf)
    lines = _header(cf)
    for lab, _, subs, ent in _rows(cf, quantities, extra):
        lines.append('')
        lines += [f'  {s} = {pr.doprint(e)}' for s, e in subs]
        lines += [f'{lab}[{idx}] = {pr.doprint(e)}' for idx, e in ent]
    return '\n'.join(lines) + '\n'


def to_latex(cf: ClosedForm, quantities: Sequence[str] = ('tau',), extra=None) -> str:
    """Return LaTeX ``align*`` of ``quantities`` and ``extra`` matrices (see :func:`to_text`)."""
    pr = _LatexPrinter(cf)
    rows = []
    for _, llab, subs, ent in _rows(cf, quantities, extra):
        rows += [f'{pr.doprint(s)} &= {pr.doprint(e)}' for s, e in subs]
        rows += [f'{llab}_{{{idx}}} &= {pr.doprint(e)}' for idx, e in ent]
    return '\\begin{align*}\n' + ' \\\\\n'.join(rows) + '\n\\end{align*}\n'


# ---------------------------------------------------------------------------- code generation
class _CodePrinter(PythonCodePrinter):

    def _print_Symbol(self, expr):
        return expr.name


_SIGNATURES = {
    'tau': ('tau', 'q, qd, qdd', 'joint torques tau = M qdd + V + G + F (+ contact), list of n'),
    'M': ('mass_matrix', 'q', 'mass matrix M(q), n x n nested list'),
    'V': ('velocity', 'q, qd', 'Coriolis + centrifugal torques V(q, qd), list of n'),
    'G': ('gravity', 'q', 'gravity torques G(q), list of n'),
    'B': ('coriolis', 'q', 'Coriolis matrix B(q), n x n(n-1)/2 nested list'),
    'C': ('centrifugal', 'q', 'centrifugal matrix C(q), n x n nested list'),
    'F': ('friction', 'qd', 'friction torques F(qd) = fc sgn(qd) + fv qd, list of n'),
}


def python_source(cf: ClosedForm, quantities: Sequence[str]) -> str:
    pr = _CodePrinter({'fully_qualified_modules': True, 'standard': 'python3'})
    n = cf.n
    params = list(cf.values)
    kw = ''.join(f', {p.name}={float(cf.values[p])!r}' for p in params)
    lines = [
        f'"""Closed-form dynamics of {cf.model.name}, generated by newton_euler_ros.symbolic '
        f'(sympy {sp.__version__}).',
        '',
        f'Joint order: {list(cf.joint_names)}. Units: SI (rad, m, N·m, N).',
        'Keyword arguments are the model parameters; defaults are the config values.',
        f'Simplified: {cf.simplified}.',
        '"""',
        'import math',
        '',
    ]
    for name in quantities:
        fname, args, doc = _SIGNATURES[name]
        m = cf.quantity(name)
        exprs = list(m)
        subs, red = sp.cse(exprs, symbols=sp.numbered_symbols('_x'))
        used = set()
        for e in list(red) + [e for _, e in subs]:
            used |= e.free_symbols
        lines.append(f'def {fname}({args}{kw}):')
        lines.append(f'    """{doc}."""')
        for vec in args.split(', '):
            syms = {'q': cf.q, 'qd': cf.qd, 'qdd': cf.qdd}[vec]
            lines.append(f"    {', '.join(s.name for s in syms)}{',' if n == 1 else ''} = {vec}")
        for i in range(n):
            if cf.prismatic[i]:
                continue
            if cf.cos_symbols[i] in used:
                lines.append(f'    c{i + 1} = math.cos(q{i + 1})')
            if cf.sin_symbols[i] in used:
                lines.append(f'    s{i + 1} = math.sin(q{i + 1})')
        for s, e in subs:
            lines.append(f'    {s.name} = {pr.doprint(e)}')
        vals = [pr.doprint(e) for e in red]
        if name in ('tau', 'V', 'G', 'F'):
            lines.append(f"    return [{', '.join(vals)}]")
        else:
            rows = [', '.join(vals[i * m.cols:(i + 1) * m.cols]) for i in range(m.rows)]
            lines.append('    return [' + ', '.join(f'[{r}]' for r in rows) + ']')
        lines.append('')
        lines.append('')
    return '\n'.join(lines).rstrip() + '\n'


def numeric_values(cf: ClosedForm) -> dict:
    """Parameter name → value (keyword arguments of the generated functions)."""
    return {k.name: float(v) for k, v in cf.values.items()}
