"""
Simplification of the closed-form entries: monomial by monomial, trigonometry combined.

Entries are expanded, split into monomials of ``θ̇, θ̈`` and each coefficient
``trigsimp``-ed (``c1 c2 − s1 s2`` becomes ``cos(q1 + q2)``); Cartesian entries, rational
in ``c_i, s_i``, are first reduced modulo ``c_i² + s_i² = 1``.
"""

from __future__ import annotations

from typing import Sequence

import sympy as sp


def simplify_polynomial(expr, dyn: Sequence, trig: dict):
    """
    Expand, trigsimp and factor ``expr`` monomial by monomial.

    Splits into monomials of the dynamic variables ``dyn`` (θ̇, θ̈), trigsimps each
    coefficient (combining ``c1 c2 − s1 s2`` into ``cos(θ1+θ2)``) and factors it.
    """
    e = sp.expand(integer_floats(expr)).xreplace(trig)
    if e == 0:
        return sp.Integer(0)
    if not dyn:
        return sp.factor(sp.trigsimp(e))
    poly = sp.Poly(e, *dyn)
    out = sp.Integer(0)
    for mon, coef in poly.terms():
        c = sp.factor(sp.trigsimp(coef))
        out += c * sp.Mul(*[v**p for v, p in zip(dyn, mon)])
    return out


def integer_floats(expr):
    """
    Turn ``2.0 → 2`` (kernel constants such as ``2.0 *`` and ``1.0``).

    So that symbolic results are exact. Rebuilds the expression DAG once per distinct node.
    """
    memo: dict = {}

    def rec(e):  # keyed by id (hash(Float(2.0)) == hash(Integer(2)))
        if id(e) in memo:
            return memo[id(e)]
        if e.is_Float:
            out = sp.Integer(int(e)) if float(e).is_integer() else e
        elif not e.args:
            out = e
        else:
            args = [rec(a) for a in e.args]
            out = e.func(*args) if any(a is not b for a, b in zip(args, e.args)) else e
        memo[id(e)] = out
        return out

    return rec(sp.sympify(expr))


def simplify_rational(expr, dyn: Sequence, trig: dict):
    """
    Simplify a Cartesian entry, rational in ``c_i, s_i``.

    Reduces the numerator modulo ``c_i² + s_i² = 1`` (Gröbner reduction, ``c_i² → 1 − s_i²``),
    splits it into terms over their own reduced denominators (``m2 + m1/s2²`` rather than one
    fraction), then simplifies every group like :func:`simplify_polynomial`.
    """
    e = sp.cancel(sp.together(sp.expand(integer_floats(expr))))
    if e == 0:
        return sp.Integer(0)
    num, den = sp.fraction(e)
    present = num.free_symbols | den.free_symbols
    cs = [c for c in trig if c.name.startswith('c') and c in present]
    ss = {c: sp.Symbol('s' + c.name[1:], real=True) for c in cs}
    idents = [c**2 + ss[c] ** 2 - 1 for c in cs]
    if idents:
        gens = sorted(present | set(ss.values()), key=lambda x: (x not in cs, x.name))
        _, num = sp.reduced(sp.expand(num), idents, *gens, order='lex')
        _, den = sp.reduced(sp.expand(den), idents, *gens, order='lex')
        num, den = sp.fraction(sp.cancel(num / den))
    groups: dict = {}
    for term in sp.Add.make_args(sp.expand(num)):
        t = sp.cancel(term / den)
        tn, td = sp.fraction(t)
        groups[td] = groups.get(td, 0) + tn
    out = sp.Integer(0)
    for td, tn in groups.items():
        out += simplify_polynomial(tn, dyn, trig) / sp.factor(td.xreplace(trig))
    return out
