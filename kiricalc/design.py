"""A kirigami laminate design, its prediction, the bilayer → trilayer rescaling and inverse design.

A :class:`Design` bundles everything the closed-form model needs. Every
numeric field may be an array: the fields broadcast, and one
:meth:`Design.predict` call evaluates them all.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from . import _validate as v
from .laminate import rho_minus_one, stack_stiffnesses
from .materials import Material, mr_energy
from .shapes import HEIGHT_LAWS, SHAPES, curvature_length_for_height

__all__ = [
    "Design",
    "Prediction",
    "Solution",
    "Rescale",
    "rescale_to_trilayer",
    "prestretch_for_height",
    "size_for_height",
    "STACKS",
    "ENERGIES",
    "MODELS",
]

STACKS = ("trilayer", "bilayer")
#: "linear": the paper's ½C_sε²; "exact": the Mooney-Rivlin W·t_s.
ENERGIES = ("linear", "exact")
#: "paper": the paper's closed form; "calibrated": the height law fitted to the FE
#: (:mod:`kiricalc.calibration`); "auto": calibrated inside its fitted range, else the paper's.
MODELS = ("paper", "calibrated", "auto")
#: the calibrated law evaluated without range checks (internal: "auto" resolves to it)
_INTERNAL = ("_calibrated",)
#: Largest pre-strain the root searches consider (λ up to 1e6).
EPS_SEARCH_MAX = 1e6
_GRID = 241


@dataclass(frozen=True)
class Prediction:
    """Closed-form prediction for a :class:`Design` (arrays broadcast like its fields).

    Attributes
    ----------
    D : bending stiffness of the design's stack [N·m]
    D_bi, D_tri : bending stiffness of the bilayer and of the trilayer [N·m]
    rho : √(D_tri/D_bi), the bilayer → trilayer size factor [-]
    C_s : substrate membrane stiffness [N/m]
    t_s : substrate thickness the model used (t_s/λ² with thinning) [m]
    kappa : curvature [1/m]
    kL : κL [-]
    hl : H/L [-]
    H : height [m]
    shape_valid : False where the cap law is used past κL = 4 (geometrically impossible)
    model : the closed form that answered, "paper" or "calibrated" (per design for "auto")
    """

    D: object
    D_bi: object
    D_tri: object
    rho: object
    C_s: object
    t_s: object
    kappa: object
    kL: object
    hl: object
    H: object
    shape_valid: object
    model: object = "paper"

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


@dataclass(frozen=True)
class Design:
    """A substrate with kirigami on one face (bilayer) or both faces (trilayer).

    Parameters
    ----------
    substrate, kirigami : Material
        The sheets (Mooney-Rivlin constants and thickness, SI).
    L : float or array_like
        Tip-to-tip size of the pattern [m], > 0.
    lam, eps : float or array_like
        Pre-stretch λ >= 1 or pre-strain ε = λ − 1 >= 0; exactly one. Both
        attributes are set afterwards (ε is the one computed with).
    n : float or array_like
        Area fraction covered by kirigami, in [0, 1].
    nu : float or array_like
        Poisson's ratio of the plate model, in (−1, ½].
    shape : {"pyramid", "cap"}
        Height law (eq50 or rel).
    stack : {"trilayer", "bilayer"}
    thinning : bool
        Use the stretched substrate thickness t_s/λ² in C_s and D (as the
        paper's FE input does). Off by default, as in the paper's formulas.
    energy : {"linear", "exact"}
        Stretching energy in the balance: the paper's ½C_sε² (default) or the
        exact Mooney-Rivlin W·t_s.
    model : {"paper", "calibrated", "auto"}
        The paper's closed form (default), the height law calibrated on the FE
        (:mod:`kiricalc.calibration`: a buckling threshold, pitchfork growth, the
        substrate thinned; ``thinning`` and ``energy`` are the paper model's options
        and do not change it), or "auto": calibrated where the design lies in the
        range the law was fitted on, the paper's elsewhere.

    Examples
    --------
    >>> from kiricalc import preset
    >>> d = Design(preset("substrate"), preset("kg"), L=0.04, lam=1.4)
    >>> p = d.predict()
    >>> round(p.hl, 12), round(p.rho, 9)
    (0.245920269674, 2.916612623)
    """

    substrate: Material
    kirigami: Material
    L: object = 0.04
    lam: object = None
    eps: object = None
    n: object = 1.0
    nu: object = 0.5
    shape: str = "pyramid"
    stack: str = "trilayer"
    thinning: bool = False
    energy: str = "linear"
    model: str = "paper"

    def __post_init__(self):
        for name, cls in (("substrate", Material), ("kirigami", Material)):
            if not isinstance(getattr(self, name), cls):
                raise v.ArgumentError(
                    name, f"must be a kiricalc.Material; got {getattr(self, name)!r}"
                )
        if self.shape not in SHAPES:
            raise v.ArgumentError("shape", f"must be one of {tuple(SHAPES)}; got {self.shape!r}")
        if self.stack not in STACKS:
            raise v.ArgumentError("stack", f"must be one of {STACKS}; got {self.stack!r}")
        if self.energy not in ENERGIES:
            raise v.ArgumentError("energy", f"must be one of {ENERGIES}; got {self.energy!r}")
        if self.model not in MODELS + _INTERNAL:
            raise v.ArgumentError("model", f"must be one of {MODELS}; got {self.model!r}")
        if not isinstance(self.thinning, (bool, np.bool_)):
            raise v.ArgumentError("thinning", f"must be True or False; got {self.thinning!r}")
        e = v.prestrain(self.lam, self.eps)
        set_ = object.__setattr__
        set_(self, "eps", v.scalar_or_array(e))
        set_(self, "lam", v.scalar_or_array(1.0 + e))
        set_(self, "L", v.scalar_or_array(v.positive("L", self.L, "m")))
        set_(self, "n", v.scalar_or_array(v.fraction("n", self.n)))
        set_(self, "nu", v.scalar_or_array(v.poisson(self.nu)))

    def with_prestretch(self, *, lam=None, eps=None) -> "Design":
        """A copy with another pre-stretch (``dataclasses.replace`` would carry both)."""
        return dataclasses.replace(self, lam=lam, eps=eps)

    def replace(self, **changes) -> "Design":
        """A copy with ``changes``; a new ``lam`` or ``eps`` replaces the pre-stretch."""
        if "lam" in changes or "eps" in changes:
            changes.setdefault("lam", None)
            changes.setdefault("eps", None)
        else:
            changes["eps"], changes["lam"] = self.eps, None
        return dataclasses.replace(self, **changes)

    # -- the model, as functions of the pre-strain (used by predict and by the root solves)

    def _substrate_thickness(self, e):
        t = np.asarray(self.substrate.thickness, dtype=float)
        return t / ((1.0 + e) * (1.0 + e)) if self.thinning else t + 0.0 * e

    def _stiffnesses(self, e):
        t_s = self._substrate_thickness(e)
        E_s, E_k = self.substrate.E, self.kirigami.E
        D_bi, dD, D_tri = stack_stiffnesses(
            E_s, t_s, E_k, self.kirigami.thickness, np.asarray(self.n), np.asarray(self.nu)
        )
        nu = np.asarray(self.nu)
        C_s = E_s * t_s / ((1.0 - nu) * (1.0 + nu))
        return t_s, C_s, D_bi, dD, D_tri

    def _calibrated(self, e, stack, L):
        """κL and H/L of the calibrated law (:mod:`kiricalc.calibration`)."""
        from .calibration import calibrated

        return calibrated(self, e, stack, L)

    def _curvature(self, e, stack, parts=None):
        """κ of the paper's model at pre-strain e for ``stack`` [1/m]."""
        t_s, C_s, D_bi, dD, D_tri = self._stiffnesses(e) if parts is None else parts
        D = D_tri if stack == "trilayer" else D_bi
        if self.energy == "linear":
            return np.sqrt(C_s / D) * (e / (1.0 + e))
        W = mr_energy(self.substrate.C1, self.substrate.C2, eps=e)
        U = np.asarray(W) * t_s
        if np.any(U < 0):
            raise ValueError(
                "the exact Mooney-Rivlin energy of the substrate is negative at "
                "this pre-stretch (C2 < 0 makes it non-convex); argument 'energy' "
                "must be 'linear' for it"
            )
        return np.sqrt(2.0 * U / D) / (1.0 + e)

    def _height(self, kL):
        return HEIGHT_LAWS[self.shape].height(kL)

    def predict(self) -> Prediction:
        """Stiffnesses, curvature and height (eqs. be1-be3, part1, eq50 or rel).

        With ``model="calibrated"`` the curvature and height are the calibrated law's (a
        :class:`kiricalc.calibration.CalibrationWarning` where the design lies outside its
        fitted range); with "auto" the calibrated law's inside that range and the paper's
        outside it (warned). D, C_s and ρ are the paper model's in every case.

        Returns
        -------
        Prediction
            Floats for scalar designs, arrays where any field is an array.
        """
        if self.model in ("calibrated", "auto"):
            return _resolved(self, lambda d: d.predict())
        e = np.asarray(self.eps)
        parts = self._stiffnesses(e)
        t_s, C_s, D_bi, dD, D_tri = parts
        if self.model == "paper":
            kappa = self._curvature(e, self.stack, parts)
            kL = kappa * self.L
            hl = self._height(kL)
        else:
            kL, hl = self._calibrated(e, self.stack, self.L)
            kappa = kL / np.asarray(self.L)
        valid = np.asarray(kL) <= HEIGHT_LAWS[self.shape].kl_max
        out = dict(
            D=D_tri if self.stack == "trilayer" else D_bi,
            D_bi=D_bi,
            D_tri=D_tri,
            rho=1.0 + rho_minus_one(D_bi, dD),
            C_s=C_s,
            t_s=t_s,
            kappa=kappa,
            kL=kL,
            hl=hl,
            H=hl * self.L,
            shape_valid=valid,
        )
        return Prediction(
            **{
                k: (bool(x) if k == "shape_valid" and np.ndim(x) == 0 else v.scalar_or_array(x))
                for k, x in out.items()
            }
        )

    # -- closed-form shortcut: κ = k0·s with k0 independent of ε

    @property
    def _linear_unthinned(self) -> bool:
        return self.model == "paper" and self.energy == "linear" and not self.thinning

    def _k0(self, stack):
        _, C_s, D_bi, _, D_tri = self._stiffnesses(np.zeros(()))
        return np.sqrt(C_s / (D_tri if stack == "trilayer" else D_bi))


def _resolved(design: Design, answer, design_of_answer=None, solved=None):
    """``answer(d)`` under ``design``'s model, its ``model`` field saying which law answered.

    "auto" takes the calibrated law where the design's given quantities lie in the fitted range
    (``solved``: the key an inverse design solves for, not checked) and the paper's elsewhere.
    A calibrated answer whose design (``design_of_answer(d, result)``) lies outside the range
    is kept and warned about (:class:`kiricalc.calibration.CalibrationWarning`), as is a
    fallback to the paper's."""
    from . import calibration

    keys = tuple(k for k in calibration.RANGE_KEYS if k != solved)
    cal = answer(design.replace(model="_calibrated"))
    cal = dataclasses.replace(
        cal, model=_fill(np.shape(getattr(cal, _SHAPED[type(cal).__name__])), "calibrated")
    )
    if design.model == "calibrated":
        inside = True
    else:
        inside, _ = calibration.in_range(design, keys=keys)
    if not np.all(inside):
        calibration.warn_outside(design.replace(model="auto"), keys=keys)
        paper = answer(design.replace(model="paper"))
        if np.ndim(inside) == 0:
            return paper
        cal = _select(inside, cal, paper)
    if design_of_answer is not None:
        # the answer itself (a solved λ or L) may lie outside: kept, and said
        calibration.warn_outside(
            design_of_answer(design, cal).replace(model="calibrated"), where=inside
        )
    elif design.model == "calibrated":
        calibration.warn_outside(design, keys=keys)
    return cal


#: the field whose shape is the answer's
_SHAPED = {"Prediction": "hl", "Solution": "feasible", "Rescale": "hl"}


def _fill(shape, value):
    return value if shape == () else np.full(shape, value, dtype=object)


def _select(mask, a, b):
    """Field by field: ``a`` where ``mask``, ``b`` elsewhere (dataclasses of arrays)."""
    if dataclasses.is_dataclass(a):
        return type(a)(
            **{
                f.name: _select(mask, getattr(a, f.name), getattr(b, f.name))
                for f in dataclasses.fields(a)
            }
        )
    if a is None or b is None:
        return a if a is not None else b
    if isinstance(a, np.ma.MaskedArray) or isinstance(b, np.ma.MaskedArray):
        return np.ma.where(mask, a, b)
    if isinstance(a, str) or isinstance(b, str) or np.asarray(a).dtype == object:
        return np.where(mask, np.asarray(a, dtype=object), np.asarray(b, dtype=object))
    return np.where(mask, a, b)


@dataclass(frozen=True)
class Solution:
    """An answer of inverse design or rescaling: feasible or explained why not.

    Attributes
    ----------
    feasible : bool or ndarray of bool
    reason : str or ndarray of str
        Why an entry is infeasible ("" where feasible).
    L : size [m]; lam, eps : pre-stretch and pre-strain [-]; kL : κL reached [-]
        Floats for scalar problems (None where infeasible); masked arrays for
        array problems, infeasible entries masked.
    model : the closed form that answered, "paper" or "calibrated"
    """

    feasible: object
    reason: object
    L: object
    lam: object
    eps: object
    kL: object
    model: object = "paper"

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


def _solution(feasible, reason, L, eps, kL) -> Solution:
    feasible = np.asarray(feasible, dtype=bool)
    shape = np.broadcast_shapes(feasible.shape, np.shape(L), np.shape(eps), np.shape(kL))
    feasible = np.broadcast_to(feasible, shape)
    reason = np.broadcast_to(np.asarray(reason, dtype=object), shape)

    def pack(x):
        x = np.broadcast_to(np.asarray(x, dtype=float), shape)
        if x.ndim == 0:
            return float(x) if bool(feasible) else None
        return np.ma.masked_array(np.where(feasible, x, 0.0), mask=~feasible)

    eps = np.where(feasible, eps, 0.0)
    if feasible.ndim == 0:
        return Solution(bool(feasible), str(reason), pack(L), pack(1.0 + eps), pack(eps), pack(kL))
    return Solution(feasible.copy(), reason.copy(), pack(L), pack(1.0 + eps), pack(eps), pack(kL))


def _bisect_log(f, lo, hi, iterations=72):
    """Vectorised bisection of f(ε) = 0 in log ε on [lo, hi], f(lo) < 0 <= f(hi)."""
    for _ in range(iterations):
        mid = np.sqrt(lo * hi)
        neg = f(mid) < 0
        lo = np.where(neg, mid, lo)
        hi = np.where(neg, hi, mid)
    return hi


def _first_crossing(kL_of, target):
    """Smallest ε with κL(ε) = target, searched on λ <= 1e6; also sup κL and where.

    κL(ε) is increasing in the paper's model but not with thinning (C_s falls
    as t_s/λ² while D tends to the kirigami's), so the search is a log-spaced
    scan for the first sign change, bisection inside it, and a golden-section
    refinement of the maximum where no sign change was found.
    """
    target = np.asarray(target, dtype=float)
    grid = np.logspace(-14, np.log10(EPS_SEARCH_MAX), _GRID)
    shape = target.shape
    values = np.stack([np.broadcast_to(kL_of(np.full(shape, g)), shape) for g in grid])
    above = values >= target
    found = above.any(axis=0)
    first = np.argmax(above, axis=0)
    # below the first grid point κL ∝ ε, so a floor of 1e-30 loses nothing
    lo = np.where(first > 0, grid[np.maximum(first - 1, 0)], 1e-30)
    hi = grid[first]
    eps = np.where(target > 0, _bisect_log(lambda e: kL_of(e) - target, lo, hi), 0.0)
    best = np.argmax(values, axis=0)
    a = grid[np.maximum(best - 1, 0)]
    b = grid[np.minimum(best + 1, _GRID - 1)]
    g = 0.5 * (np.sqrt(5.0) - 1.0)
    for _ in range(80):
        c, d = b - g * (b - a), a + g * (b - a)
        left = kL_of(c) > kL_of(d)
        a, b = np.where(left, a, c), np.where(left, d, b)
    eps_max = 0.5 * (a + b)
    kL_max = np.maximum(kL_of(eps_max), values.max(axis=0))
    refine = ~found & (kL_max >= target)
    if refine.any():
        # the target lies under a maximum between grid points: bisect on its rising side
        lo2 = grid[np.maximum(best - 1, 0)]
        eps2 = _bisect_log(lambda e: kL_of(e) - target, np.minimum(lo2, eps_max), eps_max)
        eps = np.where(refine, eps2, eps)
        found = found | refine
    return eps, found, kL_max, eps_max


def _prestrain_for_kL(design: Design, stack: str, L, target):
    """ε that makes κL = target at size L; feasibility, an explanation, and sup κL at this L."""
    L = np.asarray(L, dtype=float)
    target = np.asarray(target, dtype=float)
    if design._linear_unthinned:
        # κL = k0 L s with s = ε/(1 + ε) < 1: closed form, feasible iff s < 1
        s = target / (design._k0(stack) * L)
        ok = s < 1.0
        eps = np.where(ok, s / np.where(ok, 1.0 - s, 1.0), 0.0)
        reason = np.where(ok, "", "needs eps/(1+eps) = %s >= 1: no pre-stretch is enough at this L")
        reason = _format_each(reason, s)
        return eps, ok, reason, design._k0(stack) * L  # s -> 1 as λ -> ∞
    eps, ok, kL_max, eps_max = _first_crossing(lambda e: design._curvature(e, stack) * L, target)
    reason = _format_each(
        np.where(
            ok,
            "",
            "the largest kL reachable at this L is %s (near lam = %s); the target needs more",
        ),
        kL_max,
        1.0 + eps_max,
    )
    return eps, ok, reason, kL_max


def _format_each(template, *values):
    template = np.asarray(template, dtype=object)
    vals = [np.broadcast_to(np.asarray(x, dtype=float), template.shape) for x in values]
    out = np.empty(template.shape, dtype=object)
    for idx in np.ndindex(template.shape):
        t = template[idx]
        out[idx] = t % tuple(f"{x[idx]:.6g}" for x in vals) if t else ""
    return out


def _join(*parts):
    """Element-wise concatenation of string arrays (object arrays of str)."""
    out = np.asarray(parts[0], dtype=object)
    for p in parts[1:]:
        out = out + np.asarray(p, dtype=object)
    return np.asarray(out, dtype=object)


def _size_hint(tri: Design, hl, L_min, ok):
    """What an infeasible same-L route should try instead: the trilayer size that reaches ``hl``
    at the top of the substrate's fitted stretch range (near the bare bound ``L_min`` the root
    exists but at impractical stretches); only the bare bound when the range is not known."""
    from .validity import stretch_limit

    top = stretch_limit(tri)
    bare = _format_each(np.where(ok, "", "use L > %s m"), L_min)
    if top is None:
        return bare
    fit = size_for_height(tri.with_prestretch(lam=top), hl=hl)
    practical = _format_each(
        np.where(
            ok | ~np.asarray(fit.feasible),
            "",
            "use L >= %s m, where "
            "lambda_tri = %s, the top of the substrate's fitted stretch "
            "range (every L > %s m has a pre-stretch, impractically "
            "large near that bound)",
        ),
        fit.L,
        top,
        L_min,
    )
    return np.where(practical != "", practical, bare)


def _one_target(hl, height):
    if (hl is None) == (height is None):
        raise ValueError(
            f"give exactly one of 'hl' (target H/L) or 'height' (target H, m); "
            f"got hl={hl!r}, height={height!r}"
        )


def _target_kL(design: Design, hl, height, L):
    """κL for a target H/L (or H at size L); infeasible targets flagged, not raised."""
    _one_target(hl, height)
    if hl is None:
        hl = v.positive("height", height, "m") / np.asarray(L)
    h = v.nonnegative("hl" if height is None else "height", hl)
    law = HEIGHT_LAWS[design.shape]
    limit_ok = h <= law.hl_max if law.reaches_max else h < law.hl_max
    safe = np.where(limit_ok, h, 0.0)
    x = law.curvature(safe)
    top = "1/2" if law.hl_max == 0.5 else f"{law.hl_max:g}"
    why = (
        f"H/L must be <= {top} for the {law.name} (kL <= {law.kl_max:g}); got %s"
        if law.reaches_max
        else f"H/L must be < {top} for the {law.name} (its law saturates at {top}); got %s"
    )
    return x, limit_ok, _format_each(np.where(limit_ok, "", why), h)


def prestretch_for_height(design: Design, *, hl=None, height=None) -> Solution:
    """Inverse design at fixed size: the pre-stretch that gives a target H/L (or H).

    Uses the design's materials, stack, shape, n, ν, L and model options; its
    own pre-stretch is ignored.

    Parameters
    ----------
    design : Design
    hl : float or array_like, optional
        Target H/L [-].
    height : float or array_like, optional
        Target height H [m] (H/L = H/design.L). Exactly one of ``hl``, ``height``.

    Returns
    -------
    Solution
        ``lam``/``eps`` where feasible; infeasible targets (pyramid H/L >= ½,
        required ε/(1+ε) >= 1, or beyond the reachable maximum with thinning)
        explained in ``reason``.

    Examples
    --------
    >>> from kiricalc import preset
    >>> d = Design(preset("substrate"), preset("kg"), L=0.04, lam=1.0)
    >>> round(prestretch_for_height(d, hl=0.3).lam, 12)
    1.611191416685
    >>> prestretch_for_height(d, hl=0.5).reason
    'H/L must be < 1/2 for the pyramid (its law saturates at 1/2); got 0.5'
    """
    if design.model in ("calibrated", "auto"):
        return _resolved(
            design,
            lambda d: prestretch_for_height(d, hl=hl, height=height),
            lambda d, sol: d.replace(lam=_answer_or_inside(sol, sol.lam, "lam")),
            "lam",
        )
    if design.model != "paper":
        return _prestretch_calibrated(
            design, design.stack, design.L, _target_hl(hl, height, design.L)
        )
    x, ok_h, reason_h = _target_kL(design, hl, height, design.L)
    eps, ok_e, reason_e, _ = _prestrain_for_kL(design, design.stack, design.L, x)
    ok = ok_h & ok_e
    reason = np.where(ok_h, reason_e, reason_h)
    return _solution(ok, reason, np.broadcast_to(design.L, np.shape(eps)), eps, x)


def size_for_height(design: Design, *, hl=None, height=None) -> Solution:
    """Inverse design at fixed pre-stretch: the size L that gives a target H/L (or H).

    Parameters
    ----------
    design : Design
        Its pre-stretch is kept; its L is ignored.
    hl : float or array_like, optional
        Target H/L [-].
    height : float or array_like, optional
        Target height H [m]. Exactly one of ``hl``, ``height``.

    Returns
    -------
    Solution
        ``L`` where feasible; a flat design (ε = 0), pyramid H/L >= ½ or a
        cap past κL = 4 come back infeasible with the reason.

    Examples
    --------
    >>> from kiricalc import preset
    >>> d = Design(preset("substrate"), preset("kg"), lam=1.4)
    >>> round(size_for_height(d, hl=0.3).L * 1e3, 9)  # mm
    53.107779405
    """
    if design.model in ("calibrated", "auto"):
        return _resolved(
            design,
            lambda d: size_for_height(d, hl=hl, height=height),
            lambda d, sol: d.replace(L=_answer_or_inside(sol, sol.L, "L")),
            "L",
        )
    e = np.asarray(design.eps)
    if design.model != "paper":
        return _size_calibrated(design, design.stack, design.eps, hl, height)
    kappa = design._curvature(e, design.stack)
    flat = kappa <= 0
    k_safe = np.where(flat, 1.0, kappa)
    if height is not None and hl is None:
        H = v.positive("height", height, "m")
        x = curvature_length_for_height(k_safe * H, design.shape)
        kl_max = HEIGHT_LAWS[design.shape].kl_max
        ok_h = np.asarray(x) <= kl_max
        why = f"a {design.shape} this tall needs kL = %s > {kl_max:g}"
        reason_h = _format_each(np.where(ok_h, "", why), x)
    else:
        x, ok_h, reason_h = _target_kL(design, hl, height, 1.0)
    ok = ok_h & ~flat
    reason = np.where(flat, "no pre-strain (lam = 1): the design stays flat at any L", reason_h)
    return _solution(ok, reason, x / k_safe, np.broadcast_to(e, np.shape(x)), x)


def _answer_or_inside(sol: Solution, value, key: str):
    """The solved quantity where feasible; where not, a value inside the calibrated range, so
    that the range check of an infeasible answer looks at the design's given quantities only
    (an infeasible calibrated answer is an answer: the paper's is not put in its place)."""
    from .calibration import calibration

    inside = calibration()["range"][key][0]
    if np.ndim(sol.feasible):
        return np.ma.filled(value, inside)
    return value if sol.feasible else inside


def _target_hl(hl, height, L):
    """The target H/L of an inverse design (given as H/L or as H at size L)."""
    _one_target(hl, height)
    if hl is None:
        return v.positive("height", height, "m") / np.asarray(L, dtype=float)
    return v.nonnegative("hl", hl)


def _prestretch_calibrated(design: Design, stack: str, L, target) -> Solution:
    """The smallest pre-stretch at which the calibrated law's H/L at size L is ``target``
    (a scan in log ε and bisection: the bilayer's H/L has a maximum, the trilayer's a plateau)."""
    L = np.asarray(L, dtype=float)
    eps, ok, hl_max, eps_max = _first_crossing(lambda e: design._calibrated(e, stack, L)[1], target)
    reason = _format_each(
        np.where(
            ok,
            "",
            "the largest H/L the calibrated law reaches at this L is %s "
            "(near lam = %s); the target needs more",
        ),
        hl_max,
        1.0 + eps_max,
    )
    from .validity import stretch_limit

    top = stretch_limit(design)
    if top is not None:
        # what is reachable in practice: at the top of the substrate's fitted stretches
        hl_top = design._calibrated(np.asarray(top - 1.0), stack, L)[1]
        reason = _join(
            reason,
            _format_each(
                np.where(
                    ok,
                    "",
                    " (%s at lam = %s, the top of the substrate's "
                    "fitted stretch range; a larger L reaches more)",
                ),
                hl_top,
                top,
            ),
        )
    kL = design._calibrated(np.where(ok, eps, 0.0), stack, L)[0]
    return _solution(ok, reason, np.broadcast_to(L, np.shape(eps)), eps, kL)


def _size_calibrated(design: Design, stack: str, e, hl=None, height=None) -> Solution:
    """The smallest size at which the calibrated law gives H/L = hl (or H = height) at
    pre-strain e: a scan in log L from 10 µm to 1 km, then bisection (the trilayer's H/L grows
    with L as its threshold falls; the bilayer's rises to its arms' maximum and falls)."""
    e = np.asarray(e, dtype=float)
    _one_target(hl, height)
    if height is not None:
        target = np.asarray(v.positive("height", height, "m"), dtype=float)

        def value(L):
            return L * design._calibrated(e, stack, L)[1]
    else:
        target = np.asarray(v.nonnegative("hl", hl), dtype=float)

        def value(L):
            return design._calibrated(e, stack, L)[1]

    shape = np.broadcast_shapes(np.shape(e), np.shape(target))
    grid = np.logspace(-5.0, 3.0, 321)
    values = np.stack([np.broadcast_to(value(np.full(shape, g)), shape) for g in grid])
    above = values >= target
    found = above.any(axis=0)
    first = np.argmax(above, axis=0)
    L = _bisect_log(lambda L: value(L) - target, grid[np.maximum(first - 1, 0)], grid[first], 80)
    flat = np.broadcast_to(e <= 0, shape)
    ok = found & ~flat
    best = values.max(axis=0)
    reason = np.where(
        flat,
        "no pre-strain (lam = 1): the design stays flat at any L",
        _format_each(
            np.where(
                found,
                "",
                "the calibrated law does not reach the target at "
                "this pre-stretch at any size (at most %s)",
            ),
            best,
        ),
    )
    kL = design._calibrated(e, stack, L)[0]
    return _solution(ok, reason, L, np.broadcast_to(e, shape), kL)


def _rescale_calibrated(bi: Design, L=None, lam=None, eps=None) -> "Rescale":
    """rescale_to_trilayer under the calibrated law: every route keeps the bilayer's H/L (the
    two stacks' laws differ, so the same H/L is not the same κL)."""
    from .calibration import _law, _threshold_s, calibration

    tri = bi.replace(stack="trilayer")
    e = np.asarray(bi.eps, dtype=float)
    parts = bi._stiffnesses(e)
    _, _, D_bi, dD, _ = parts
    rho = 1.0 + rho_minus_one(D_bi, dD)
    x_bi, hl = bi._calibrated(e, "bilayer", bi.L)
    same_lam = _size_calibrated(tri, "trilayer", e, hl=hl)
    same_L = _prestretch_calibrated(tri, "trilayer", bi.L, hl)
    # the smallest size at which some pre-stretch reaches hl: as λ → ∞ (s → 1) the trilayer's
    # (κL)² tends to its value at s = 1, β_t n^p_t (L/t_k)^r_t (1 − s_c(L)), which grows with
    # L; L_min is where it equals x², x the pyramid's κL for hl (inf where no size reaches it)
    c = calibration()["constants"]
    x_h = 8.0 * hl / np.sqrt((1.0 - 2.0 * hl) * (1.0 + 2.0 * hl))
    t_k = np.asarray(tri.kirigami.thickness, dtype=float)

    def excess(L):
        x, _ = _law("trilayer", 1.0, _threshold_s(tri, L, c), c, L / t_k, tri.n)
        return x * x - x_h * x_h

    shape = np.broadcast_shapes(np.shape(x_h), np.shape(excess(1.0)))
    lo, hi = np.full(shape, 1e-7), np.full(shape, 1e4)
    reached = excess(hi) >= 0
    L_min = np.where(reached, _bisect_log(excess, lo, hi, 90), np.inf)
    reason = _join(
        same_L.reason,
        np.where(same_L.feasible, "", "; "),
        _size_hint(tri, hl, L_min, same_L.feasible),
    )
    same_L = dataclasses.replace(same_L, reason=str(reason[()]) if reason.ndim == 0 else reason)
    general = None
    if L is not None:
        general = _prestretch_calibrated(tri, "trilayer", v.positive("L", L, "m"), hl)
    elif lam is not None or eps is not None:
        general = _size_calibrated(tri, "trilayer", v.prestrain(lam, eps), hl=hl)

    def stamped(sol):
        return (
            None
            if sol is None
            else dataclasses.replace(sol, model=_fill(np.shape(sol.feasible), "calibrated"))
        )

    return Rescale(
        rho=v.scalar_or_array(rho),
        kL=v.scalar_or_array(x_bi),
        hl=v.scalar_or_array(hl),
        same_L=stamped(same_L),
        same_lam=stamped(same_lam),
        lam_bound=None,
        L_min=v.scalar_or_array(L_min),
        condition=None,
        general=stamped(general),
    )


@dataclass(frozen=True)
class Rescale:
    """A bilayer design moved to a trilayer of the same materials, pattern and shape.

    Attributes
    ----------
    rho : √(D_tri/D_bi) at the bilayer's pre-stretch [-]
    kL, hl : the bilayer's κL and H/L, kept by every route [-]
    same_L : Solution
        Keep L, change λ: λ_tri = λ_bi/(ρ − (ρ−1)λ_bi) in the paper's model.
    same_lam : Solution
        Keep λ, change L: L_tri = ρ·L_bi in the paper's model (always feasible).
    lam_bound : λ_bi must be below ρ/(ρ−1) for the same-L route (paper's model;
        None with thinning or exact energy, where L_min says it instead)
    L_min : the infimum of sizes at which some pre-stretch reaches the bilayer's κL [m]
    condition : relative condition number of λ_tri in ρ on the same-L route (≈ λ_tri)
    general : Solution or None
        The route asked for with ``L=`` or ``lam=``/``eps=``.
    model : the closed form that answered, "paper" or "calibrated"
    """

    rho: object
    kL: object
    hl: object
    same_L: Solution
    same_lam: Solution
    lam_bound: object
    L_min: object
    condition: object
    general: Solution | None = None
    model: object = "paper"


def rescale_to_trilayer(design_bilayer: Design, *, L=None, lam=None, eps=None) -> Rescale:
    """Move a bilayer design to a trilayer with the same H/L (so the same κL).

    The paper's design step (its Fig. 4): with s = ε/(1+ε), s_tri·L_tri = ρ·s_bi·L_bi.

    Parameters
    ----------
    design_bilayer : Design
        A design with ``stack="bilayer"`` (a trilayer is read as its bilayer counterpart).
    L : float or array_like, optional
        Trilayer size to use [m]: solve for its pre-stretch (general route).
    lam, eps : float or array_like, optional
        Trilayer pre-stretch to use: solve for its size (general route).

    Returns
    -------
    Rescale

    Examples
    --------
    >>> from kiricalc import preset
    >>> bi = Design(preset("substrate"), preset("kg"), L=0.04, lam=1.2, n=0.5, stack="bilayer")
    >>> r = rescale_to_trilayer(bi)
    >>> round(r.same_L.lam, 9), round(r.same_lam.L * 1e3, 9), round(r.lam_bound, 9)
    (1.919730509, 114.98245258, 1.533458144)
    """
    if L is not None and (lam is not None or eps is not None):
        raise ValueError(
            "give either 'L' (solve the pre-stretch) or 'lam'/'eps' (solve the "
            "size) for the general route, not both"
        )
    if design_bilayer.model in ("calibrated", "auto"):
        return _resolved(
            design_bilayer.replace(stack="bilayer"),
            lambda d: rescale_to_trilayer(d, L=L, lam=lam, eps=eps),
        )
    bi = design_bilayer.replace(stack="bilayer")
    if bi.model != "paper":
        return _rescale_calibrated(bi, L=L, lam=lam, eps=eps)
    tri = bi.replace(stack="trilayer")
    e = np.asarray(bi.eps)
    parts = bi._stiffnesses(e)
    _, _, D_bi, dD, _ = parts
    rm1 = rho_minus_one(D_bi, dD)
    rho = 1.0 + rm1
    x_bi = bi._curvature(e, "bilayer", parts) * bi.L
    hl = bi._height(x_bi)
    kappa_tri_same = tri._curvature(e, "trilayer")
    flat = x_bi <= 0
    # same λ: L_tri = κL_bi / κ_tri(ε_bi)
    L_same = x_bi / np.where(flat, 1.0, kappa_tri_same)
    same_lam = _solution(
        ~flat,
        np.where(flat, "the bilayer is flat (lam = 1)", ""),
        np.where(flat, 0.0, L_same),
        e,
        x_bi,
    )
    if bi._linear_unthinned:
        # ε_tri = ρε/(1 − (ρ−1)ε): its denominator vanishes at λ_bi = ρ/(ρ−1)
        denom = 1.0 - rm1 * e
        ok = denom > 0
        eps_tri = np.where(ok, rho * e / np.where(ok, denom, 1.0), 0.0)
        lam_bound = np.where(rm1 > 0, 1.0 + 1.0 / np.where(rm1 > 0, rm1, 1.0), np.inf)
        L_min = rho * (e / (1.0 + e)) * bi.L
        reason = _format_each(
            np.where(ok, "", "same L is infeasible: lam_bi must be < rho/(rho-1) = %s; "), lam_bound
        )
        reason = _join(
            reason,
            _size_hint(tri, hl, L_min, ok),
            _format_each(np.where(ok, "", "; the same-lam route gives L = %s m"), L_same),
        )
        same_L = _solution(ok, reason, np.broadcast_to(bi.L, np.shape(eps_tri)), eps_tri, x_bi)
        condition = np.where(ok, 1.0 + eps_tri, np.inf)
    else:
        # the scan that looked for λ_tri also found the largest κL at this L: sup κ = that / L
        eps_tri, ok, _, kL_max = _prestrain_for_kL(tri, "trilayer", bi.L, x_bi)
        lam_bound = None
        L_min = x_bi * bi.L / kL_max
        reason = _format_each(
            np.where(ok, "", "same L is infeasible: no pre-stretch reaches kL = %s; "), x_bi
        )
        reason = _join(
            reason,
            _size_hint(tri, hl, L_min, ok),
            _format_each(np.where(ok, "", "; the same-lam route gives L = %s m"), L_same),
        )
        same_L = _solution(ok, reason, np.broadcast_to(bi.L, np.shape(eps_tri)), eps_tri, x_bi)
        condition = None
    general = None
    if L is not None:
        L_t = v.positive("L", L, "m")
        eps_g, ok_g, reason_g, _ = _prestrain_for_kL(tri, "trilayer", L_t, x_bi)
        general = _solution(ok_g, reason_g, np.broadcast_to(L_t, np.shape(eps_g)), eps_g, x_bi)
    elif lam is not None or eps is not None:
        e_t = v.prestrain(lam, eps)
        k_t = tri._curvature(e_t, "trilayer")
        flat_t = k_t <= 0
        general = _solution(
            ~flat_t,
            np.where(flat_t, "lam = 1 gives no curvature", ""),
            x_bi / np.where(flat_t, 1.0, k_t),
            e_t,
            x_bi,
        )
    return Rescale(
        rho=v.scalar_or_array(rho),
        kL=v.scalar_or_array(x_bi),
        hl=v.scalar_or_array(hl),
        same_L=same_L,
        same_lam=same_lam,
        lam_bound=None if lam_bound is None else v.scalar_or_array(lam_bound),
        L_min=v.scalar_or_array(L_min),
        condition=None if condition is None else v.scalar_or_array(condition),
        general=general,
    )
