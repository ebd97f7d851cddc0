"""Symbolic derivations of the closed-form model, from first principles, with sympy.

Each derivation starts from the physics (an energy, an integral through the
thickness, a piece of geometry) rather than from the paper's final formula,
so comparing its result with the numeric functions checks both. sympy is
imported only here; ``import kiricalc`` does not load this module.

Examples
--------
>>> d = derive("stress")
>>> d.name, d.label
('stress', 'sigma (FE section)')
>>> d.latex.startswith(r"\\sigma = \\left(C_{1} + C_{2} \\lambda^{2}\\right)")
True
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from ._validate import ArgumentError

__all__ = ["Derivation", "derive", "NAMES", "symbols"]

lam, eps, C1, C2 = sp.symbols("lambda epsilon C_1 C_2", real=True)
E_s, E_k, t_s, t_k = sp.symbols("E_s E_k t_s t_k", positive=True)
n, nu, z, zbar = sp.symbols("n nu z zbar", real=True)
L, H, kappa, phi, R = sp.symbols("L H kappa phi rho", positive=True)
C_s, D, rho = sp.symbols("C_s D varrho", positive=True)
L_bi, L_tri, lam_bi, lam_tri = sp.symbols("L_bi L_tri lambda_bi lambda_tri", positive=True)
D_bi_s, D_tri_s = sp.symbols("D_bi D_tri", positive=True)


def symbols() -> dict:
    """The sympy symbols the derivations use, by name."""
    return {
        s.name: s
        for s in (
            lam,
            eps,
            C1,
            C2,
            E_s,
            E_k,
            t_s,
            t_k,
            n,
            nu,
            L,
            H,
            kappa,
            phi,
            C_s,
            D,
            rho,
            L_bi,
            L_tri,
            lam_bi,
            lam_tri,
        )
    }


@dataclass(frozen=True)
class Derivation:
    """A derived formula: its result, the steps that led there, and LaTeX for both.

    Attributes
    ----------
    name : key for :func:`derive`
    label : the paper's equation label
    lhs : the symbol being derived
    result : sympy expression for it
    steps : list of (explanation, sympy expression or equation)
    """

    name: str
    label: str
    lhs: sp.Expr
    result: sp.Expr
    steps: list = field(default_factory=list)

    @property
    def latex(self) -> str:
        return f"{sp.latex(self.lhs)} = {sp.latex(self.result)}"

    def steps_latex(self) -> list[tuple[str, str]]:
        return [(text, sp.latex(expr)) for text, expr in self.steps]

    def evaluate(self, **values) -> float:
        """The result at numeric values given by symbol name (e.g. ``E_s=1e5``)."""
        free = {s.name: s for s in self.result.free_symbols}
        missing = sorted(set(free) - set(values))
        if missing:
            raise ValueError(f"values needed for {missing}")
        subs = {free[k]: sp.Float(val, 30) for k, val in values.items() if k in free}
        return float(self.result.subs(subs).evalf(30))


def _stress() -> Derivation:
    W = C1 * (2 * lam**2 + lam**-4 - 3) + C2 * (lam**4 + 2 * lam**-2 - 3)
    # incompressible equibiaxial: the work conjugate of λ per current area is σ = (λ/2) dW/dλ
    sigma = sp.factor(sp.simplify(lam / 2 * sp.diff(W, lam)))
    tidy = 2 * (lam**2 - lam**-4) * (C1 + C2 * lam**2)
    assert sp.simplify(sigma - tidy) == 0
    paper = 2 * C1 * (lam**2 - lam**-4) - 2 * C2 * (lam**-2 - lam**4)
    assert sp.simplify(paper - tidy) == 0
    q = sp.symbols("q")
    W_stable = q**2 * (C1 * (2 * lam**2 + 1) / lam**4 + C2 * (lam**2 + 2) / lam**2)
    assert sp.simplify(W_stable.subs(q, lam**2 - 1) - W) == 0
    return Derivation(
        "stress",
        "sigma (FE section)",
        sp.Symbol("sigma"),
        tidy,
        [
            ("equibiaxial Mooney-Rivlin energy, stretches (λ, λ, λ⁻²)", sp.Eq(sp.Symbol("W"), W)),
            ("Cauchy stress σ = (λ/2) dW/dλ", sp.Eq(sp.Symbol("sigma"), sigma)),
            (
                "cancellation-free energy with q = λ² − 1 = ε(2 + ε)",
                sp.Eq(sp.Symbol("W"), W_stable),
            ),
        ],
    )


def _first_moment(layers):
    return sum(sp.integrate(E * z, (z, a, b)) for E, a, b in layers)


def _zeroth_moment(layers):
    return sum(sp.integrate(E, (z, a, b)) for E, a, b in layers)


def _bending(layers, axis):
    return sum(sp.integrate(E * (z - axis) ** 2, (z, a, b)) for E, a, b in layers) / (1 - nu**2)


def _neutral_axis() -> Derivation:
    layers = [(E_s, 0, t_s), (E_k, t_s, t_s + t_k)]
    axis = sp.simplify(_first_moment(layers) / _zeroth_moment(layers))
    paper = (t_k * (t_k / 2 + t_s) + (E_s / E_k) * t_s * (t_s / 2)) / (t_k + (E_s / E_k) * t_s)
    assert sp.simplify(axis - paper) == 0
    return Derivation(
        "neutral_axis",
        "be2",
        sp.Symbol(r"\bar z"),
        axis,
        [
            (
                "substrate on 0 <= z <= t_s, kirigami on t_s <= z <= t_s + t_k",
                sp.Eq(
                    sp.Symbol(r"\bar z"),
                    sp.Integral(sp.Symbol("E") * z, z) / sp.Integral(sp.Symbol("E"), z),
                ),
            ),
            ("the paper's eq. be2 (divided through by E_k)", sp.Eq(sp.Symbol(r"\bar z"), paper)),
        ],
    )


def _bilayer() -> Derivation:
    layers = [(E_s, 0, t_s), (E_k, t_s, t_s + t_k)]
    axis = _first_moment(layers) / _zeroth_moment(layers)
    covered = _bending(layers, axis)
    bare = _bending([(E_s, 0, t_s)], t_s / 2)
    D_mix = sp.simplify(n * covered + (1 - n) * bare)
    a_s, a_k = E_s * t_s, E_k * t_k
    stable = (
        E_s * t_s**3 / 12
        + n * (E_k * t_k**3 / 12 + a_s * a_k / (a_s + a_k) * ((t_s + t_k) / 2) ** 2)
    ) / (1 - nu**2)
    assert sp.simplify(D_mix - stable) == 0
    return Derivation(
        "bilayer",
        "be3",
        sp.Symbol(r"D_\mathrm{bi}"),
        stable,
        [
            (
                "covered region: ∫E(z)(z − z̄)²dz/(1 − ν²) about the neutral axis of be2",
                sp.Eq(sp.Symbol(r"D_\mathrm{cov}"), sp.factor(covered)),
            ),
            (
                "Voigt mix with the bare substrate, area fractions n and 1 − n",
                sp.Eq(
                    sp.Symbol(r"D_\mathrm{bi}"),
                    n * sp.Symbol(r"D_\mathrm{cov}") + (1 - n) * E_s * t_s**3 / (12 * (1 - nu**2)),
                ),
            ),
            ("pairwise (cancellation-free) form", sp.Eq(sp.Symbol(r"D_\mathrm{bi}"), stable)),
        ],
    )


def _trilayer() -> Derivation:
    layers = [
        (E_k, -t_s / 2 - t_k, -t_s / 2),
        (E_s, -t_s / 2, t_s / 2),
        (E_k, t_s / 2, t_s / 2 + t_k),
    ]
    axis = sp.simplify(_first_moment(layers) / _zeroth_moment(layers))
    assert axis == 0
    covered = _bending(layers, axis)
    bare = _bending([(E_s, -t_s / 2, t_s / 2)], 0)
    D_mix = sp.simplify(n * covered + (1 - n) * bare)
    paper = (
        n * (2 * E_k * (t_k**3 / 12 + t_k * (t_k / 2 + t_s / 2) ** 2) + E_s * t_s**3 / 12)
        + (1 - n) * E_s * t_s**3 / 12
    ) / (1 - nu**2)
    assert sp.simplify(D_mix - paper) == 0
    result = sp.Mul(sp.expand(sp.simplify(D_mix * (1 - nu**2))), 1 / (1 - nu**2), evaluate=False)
    return Derivation(
        "trilayer",
        "be1",
        sp.Symbol(r"D_\mathrm{tri}"),
        result,
        [
            (
                "symmetric stack: the neutral axis is the substrate mid-plane",
                sp.Eq(sp.Symbol(r"\bar z"), axis),
            ),
            (
                "∫E(z)z²dz/(1 − ν²), Voigt mix with the bare substrate",
                sp.Eq(sp.Symbol(r"D_\mathrm{tri}"), paper),
            ),
        ],
    )


def _balance() -> Derivation:
    e = sp.symbols("epsilon", positive=True)
    s = e / (1 + e)
    k = sp.symbols("kappa", positive=True)
    sol = sp.solve(sp.Eq(sp.Rational(1, 2) * C_s * s**2, sp.Rational(1, 2) * D * k**2), k)
    result = sp.simplify(sol[0])
    return Derivation(
        "balance",
        "part1",
        sp.Symbol("kappa"),
        result,
        [
            (
                "stretching energy ½C_s s² with s = ε/(1+ε) equals bending energy ½Dκ² on the same "
                "area",
                sp.Eq(sp.Rational(1, 2) * C_s * s**2, sp.Rational(1, 2) * D * kappa**2),
            ),
        ],
    )


def _pyramid() -> Derivation:
    x = sp.symbols("x", positive=True)  # κL
    # two flat faces meeting at angle φ over the half-length L/2: κ = 4 tan(φ/2)/L, H = L sin(φ/2)/2
    half = sp.atan(x / 4)
    hl = sp.sin(half) / 2
    closed = x / (2 * sp.sqrt(x**2 + 16))
    assert sp.simplify(hl - closed) == 0
    h = sp.symbols("h", positive=True)
    inverse = sp.solve(sp.Eq(closed, h), x)
    return Derivation(
        "pyramid",
        "eq50",
        sp.Symbol("H/L"),
        closed.subs(x, kappa * L),
        [
            (
                "κ = 4 tan(φ/2)/L (part1) and H = L sin(φ/2)/2 (part2)",
                sp.Eq(phi / 2, half.subs(x, kappa * L)),
            ),
            (
                "so H/L = sin(φ/2)/2 (eq50's middle term lacks the ½)",
                sp.Eq(sp.Symbol("H/L"), hl.subs(x, kappa * L)),
            ),
            ("inverse, for 0 <= H/L < ½", sp.Eq(kappa * L, inverse[0])),
        ],
    )


def _cap() -> Derivation:
    hh = sp.solve(sp.Eq((L / 2) ** 2, R**2 - (R - H) ** 2 + H**2), H)
    result = sp.simplify(hh[0] / L).subs(R, 1 / kappa)
    return Derivation(
        "cap",
        "rel",
        sp.Symbol("H/L"),
        sp.simplify(result),
        [
            (
                "chord from pole to rim of a sphere of radius ρ = 1/κ",
                sp.Eq((L / 2) ** 2, R**2 - (R - H) ** 2 + H**2),
            ),
            ("valid only while H <= ρ, i.e. κL <= 4", sp.Eq(sp.Symbol("H/L"), sp.simplify(result))),
        ],
    )


def _rescale() -> Derivation:
    s_bi, s_tri = 1 - 1 / lam_bi, 1 - 1 / lam_tri
    # same H/L <=> same κL: √(C_s/D_tri)·s_tri·L_tri = √(C_s/D_bi)·s_bi·L_bi, ρ = √(D_tri/D_bi)
    same_L = sp.solve(sp.Eq(s_tri, rho * s_bi), lam_tri)[0]
    same_lam = sp.solve(sp.Eq(L_tri, rho * L_bi), L_tri)[0]
    bound = sp.solve(sp.Eq(rho * s_bi, 1), lam_bi)[0]
    return Derivation(
        "rescale",
        "eq5 (design step)",
        lam_tri,
        sp.simplify(same_L),
        [
            (
                "same κL with the same substrate: s_tri·L_tri = ρ·s_bi·L_bi, ρ = √(D_tri/D_bi)",
                sp.Eq(s_tri * L_tri, rho * s_bi * L_bi),
            ),
            ("keep L", sp.Eq(lam_tri, sp.simplify(same_L))),
            ("keep λ", sp.Eq(L_tri, same_lam)),
            ("same-L feasibility: s_tri < 1 needs λ_bi below", sp.Eq(lam_bi, bound)),
        ],
    )


def _threshold() -> Derivation:
    r, a, Y, K0, k2, beta, chi_A = sp.symbols("r a Y K_0 kappa_sq beta A", positive=True)
    dK = sp.Symbol(r"\Delta K")
    # a free disc of radius a whose natural metric has a uniform Gaussian curvature K0 (the bare
    # substrate shrinking more toward the rim), bent into a spherical cap of curvature κ: the
    # in-plane stress holds the rest, ∇⁴χ = −Y (K0 − κ²), axisymmetric, regular at r = 0
    chi = -Y * dK * r**4 / 64 + chi_A * r**2
    lap = lambda f: sp.diff(r * sp.diff(f, r), r) / r  # noqa: E731
    assert sp.simplify(lap(lap(chi)) + Y * dK) == 0
    s_rr, s_tt = sp.diff(chi, r) / r, sp.diff(chi, r, 2)
    A_free = sp.solve(sp.Eq(s_rr.subs(r, a), 0), chi_A)[0]  # a free rim
    s_rr, s_tt = s_rr.subs(chi_A, A_free), s_tt.subs(chi_A, A_free)
    density = ((s_rr + s_tt) ** 2 - 2 * (1 + nu) * s_rr * s_tt) / (2 * Y)
    U_s = sp.simplify(sp.integrate(density * 2 * sp.pi * r, (r, 0, a)))
    assert sp.simplify(U_s - sp.pi * Y * dK**2 * a**6 / 384) == 0
    # bending into a sphere: energy density (D/2)[(2κ)² − 2(1 − ν)κ²] = D(1 + ν)κ²
    U_b = sp.pi * a**2 * D * (1 + nu) * k2
    U = U_s.subs(dK, K0 - k2) + U_b
    k2_min = sp.solve(sp.diff(U, k2), k2)[0]
    K0_c = sp.solve(sp.Eq(k2_min, 0), K0)[0]
    assert sp.simplify(K0_c - 192 * (1 + nu) * D / (Y * a**4)) == 0
    # K0 = 4β s/a²: the curvature a mismatch s spread over the disc as −β s (r/a)² implies
    # (β, the pattern's share, is what the FE fit sets); a = L/2
    s_c = sp.simplify((K0_c * a**2 / (4 * beta)).subs(a, L / 2))
    return Derivation(
        "threshold",
        "(not in the paper)",
        sp.Symbol("s_c"),
        s_c,
        [
            (
                "flat state: Airy stress function of a free disc with target Gaussian curvature ΔK",
                sp.Eq(sp.Symbol("chi"), chi.subs(chi_A, A_free)),
            ),
            ("its stretching energy", sp.Eq(sp.Symbol("U_s"), sp.pi * Y * dK**2 * a**6 / 384)),
            (
                "bent into a sphere of curvature κ: ΔK = K_0 − κ², bending energy πa²D(1 + ν)κ²",
                sp.Eq(sp.Symbol("U"), U),
            ),
            (
                "least energy: κ² = K_0 − K_0c above the threshold (a supercritical pitchfork)",
                sp.Eq(k2, sp.simplify(k2_min)),
            ),
            ("the threshold", sp.Eq(sp.Symbol("K_0c"), K0_c)),
            (
                "with K_0 = 4βs/a² and a = L/2: the critical mismatch strain",
                sp.Eq(sp.Symbol("s_c"), s_c),
            ),
        ],
    )


def _pitchfork() -> Derivation:
    th = _threshold()
    k2_min = th.steps[3][1].rhs
    K0, beta = sp.symbols("K_0 beta", positive=True)
    s, s_c = sp.symbols("s s_c", positive=True)
    a = L / 2
    # the same disc past its threshold, with K_0 = 4βs/a² (the threshold's own assumption)
    x2 = sp.expand(
        k2_min.subs(K0, 4 * beta * s / a**2).subs(sp.Symbol("a", positive=True), a) * L**2
    )
    shaped = 16 * beta * (s - s_c)
    assert sp.simplify(x2 - shaped.subs(s_c, th.result)) == 0
    return Derivation(
        "pitchfork",
        "(not in the paper)",
        sp.Symbol(r"(\kappa L)^2"),
        shaped,
        [
            (
                "above the threshold the least-energy curvature of the disc",
                sp.Eq(sp.Symbol("kappa_sq"), k2_min),
            ),
            ("with K_0 = 4βs/a² and a = L/2", sp.Eq(sp.Symbol(r"(\kappa L)^2"), x2)),
            (
                "in the excess over the threshold s_c: the stiffnesses and L are gone",
                sp.Eq(sp.Symbol(r"(\kappa L)^2"), shaped),
            ),
        ],
    )


def _snap() -> Derivation:
    th = _threshold()
    U = th.steps[2][1].rhs  # the disc's energy in κ² (stretching + bending)
    k2 = sp.Symbol("kappa_sq", positive=True)
    K0 = sp.Symbol("K_0", positive=True)
    a, Y = sp.symbols("a Y", positive=True)
    delta, d_star = sp.symbols("delta delta_star", positive=True)
    # the symmetric path: the cap is held at a curvature κ, i.e. its apex at δ = κa²/2 above
    # its rim, by a force at the apex; κ² = K_0 − K_0c is the buckled state, κ = 0 the flat one
    K0_c = th.steps[4][1].rhs
    U_delta = U.subs(k2, (2 * delta / a**2) ** 2)
    force = sp.diff(U_delta, delta)
    k_star = sp.sqrt(K0 - K0_c)
    star = sp.simplify(k_star * a**2 / 2)
    # the force is a cubic in δ with roots 0 and ±δ*: F = (4ΔE/δ*⁴) δ(δ² − δ*²)
    barrier = sp.simplify(U.subs(k2, 0) - U.subs(k2, k_star**2))
    assert sp.simplify(barrier - sp.pi * Y * a**6 * (K0 - K0_c) ** 2 / 384) == 0
    assert sp.simplify(sp.expand(force - 4 * barrier / star**4 * delta * (delta**2 - star**2))) == 0
    # the largest push lies between the buckled state and the flat one, at δ*/√3
    dE, F_max = sp.symbols("Delta_E F_max", positive=True)
    cubic = 4 * dE / d_star**4 * delta * (delta**2 - d_star**2)
    peak_at = [p for p in sp.solve(sp.diff(cubic, delta), delta) if p.is_positive]
    assert len(peak_at) == 1 and sp.simplify(peak_at[0] - d_star / sp.sqrt(3)) == 0
    per_height = sp.simplify(-cubic.subs(delta, peak_at[0]))
    assert sp.simplify(per_height - 8 * dE / (3 * sp.sqrt(3) * d_star)) == 0
    return Derivation(
        "snap",
        "(not in the paper)",
        F_max,
        per_height,
        [
            (
                "the threshold's disc held at the curvature κ by a push at its apex, which then "
                "lies δ = κa²/2 above the rim: its energy",
                sp.Eq(sp.Symbol("U"), U_delta),
            ),
            ("the push F = dU/dδ: a cubic with roots 0 and ±δ*", sp.Eq(sp.Symbol("F"), force)),
            ("the buckled state's apex height", sp.Eq(d_star, star)),
            (
                "the barrier: the flat state's energy (δ = 0) minus the buckled one's",
                sp.Eq(dE, sp.pi * Y * a**6 * (K0 - K0_c) ** 2 / 384),
            ),
            ("so F = (4ΔE/δ*⁴) δ (δ² − δ*²)", sp.Eq(sp.Symbol("F"), cubic)),
            ("the largest push, at δ = δ*/√3", sp.Eq(F_max, per_height)),
        ],
    )


_BUILDERS = {
    "stress": _stress,
    "neutral_axis": _neutral_axis,
    "bilayer": _bilayer,
    "trilayer": _trilayer,
    "balance": _balance,
    "pyramid": _pyramid,
    "cap": _cap,
    "rescale": _rescale,
    "threshold": _threshold,
    "pitchfork": _pitchfork,
    "snap": _snap,
}
NAMES = tuple(_BUILDERS)


def derive(name: str) -> Derivation:
    """Derive the named formula; ``NAMES`` lists them.

    Raises
    ------
    ValueError
        for an unknown name.
    """
    if name not in _BUILDERS:
        raise ArgumentError("name", f"must be one of {list(NAMES)}; got {name!r}")
    return _BUILDERS[name]()
