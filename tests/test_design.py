import mpmath
import numpy as np
import pytest
import refs
from refs import assert_rel

import kiricalc as k

SUB, KG, KW = k.preset("substrate"), k.preset("kg"), k.preset("kw")


def _ref_prediction(sub, kir, L, eps, n, stack, shape="pyramid", thinning=False, energy="linear"):
    """The whole closed-form chain at 50 digits from the paper's textbook formulas."""
    with mpmath.workdps(50):
        eps = mpmath.mpf(eps)
        lam = 1 + eps
        ts = mpmath.mpf(sub.thickness) / (lam**2 if thinning else 1)
        Es, Ek = refs.E_mr(sub.C1, sub.C2), refs.E_mr(kir.C1, kir.C2)
        D = (refs.D_tri if stack == "trilayer" else refs.D_bi)(Es, ts, Ek, kir.thickness, n)
        Cs = Es * ts / (1 - mpmath.mpf(1) / 4)
        if energy == "linear":
            kap = refs.kappa(Cs, D, eps)
        else:
            kap = mpmath.sqrt(2 * refs.W(sub.C1, sub.C2, eps) * ts / D) / lam
        x = kap * mpmath.mpf(L)
        hl = refs.pyramid(x) if shape == "pyramid" else x / 8
        return dict(D=D, C_s=Cs, kappa=kap, kL=x, hl=hl, H=hl * mpmath.mpf(L))


@pytest.mark.parametrize("kir", [KG, KW], ids=["kg", "kw"])
@pytest.mark.parametrize("stack", ["trilayer", "bilayer"])
@pytest.mark.parametrize("eps", [1e-12, 1e-7, 0.2, 0.4, 1.0, 9.0])
@pytest.mark.parametrize(
    "options",
    [{}, {"thinning": True}, {"energy": "exact"}, {"shape": "cap"}],
    ids=["paper", "thinning", "exact", "cap"],
)
def test_predict_matches_reference_chain(kir, stack, eps, options):
    d = k.Design(SUB, kir, L=0.06, eps=eps, n=0.4, stack=stack, **options)
    p = d.predict()
    ref = _ref_prediction(SUB, kir, 0.06, eps, 0.4, stack, **options)
    for name, val in ref.items():
        assert_rel(getattr(p, name), val, where=f"predict.{name} {stack} eps={eps} {options}")


def test_predict_vectorised_equals_scalar_loop():
    eps = np.linspace(0.0, 1.0, 7)
    L = np.array([[0.04], [0.06], [0.08]])
    p = k.Design(SUB, KG, L=L, eps=eps, n=0.5).predict()
    assert p.hl.shape == (3, 7)
    for i in range(3):
        for j in range(7):
            q = k.Design(SUB, KG, L=float(L[i, 0]), eps=float(eps[j]), n=0.5).predict()
            assert q.hl == p.hl[i, j]
            assert q.rho == np.broadcast_to(p.rho, p.hl.shape)[i, j]


def test_rho_is_sqrt_ratio_and_cap_flag():
    p = k.Design(SUB, KG, L=0.04, lam=1.4, n=1.0).predict()
    assert p.rho == pytest.approx(np.sqrt(p.D_tri / p.D_bi), rel=1e-15)
    big = k.Design(SUB, KG, L=0.08, lam=2.0, shape="cap").predict()
    assert big.kL > 4 and big.shape_valid is False
    small = k.Design(SUB, KG, L=0.04, lam=1.05, shape="cap").predict()
    assert small.shape_valid is True


def test_design_lam_eps_both_set():
    d = k.Design(SUB, KG, lam=1.5)
    assert d.eps == 0.5 and d.lam == 1.5
    assert d.replace(L=0.1).eps == 0.5
    assert d.with_prestretch(eps=0.25).lam == 1.25


# --- inverse design


@pytest.mark.parametrize("stack", ["trilayer", "bilayer"])
@pytest.mark.parametrize("h", [1e-9, 0.05, 0.2, 0.3, 0.4])
def test_prestretch_for_height_solves_forward_model(stack, h):
    d = k.Design(SUB, KG, L=0.06, lam=1.0, n=0.5, stack=stack)
    sol = k.prestretch_for_height(d, hl=h)
    assert sol.feasible
    ref = _ref_prediction(SUB, KG, 0.06, sol.eps, 0.5, stack)
    # H/L at the solved strain reproduces the target (cond ≈ 1 in ε for this law)
    assert float(abs(ref["hl"] - h) / h) < 1e-13


def test_prestretch_infeasible_targets_are_explained():
    d = k.Design(SUB, KG, L=0.01, lam=1.0)
    sol = k.prestretch_for_height(d, hl=np.array([0.1, 0.45, 0.5, 0.7]))
    assert sol.feasible.tolist() == [True, False, False, False]
    assert "no pre-stretch is enough" in sol.reason[1]
    assert "< 1/2" in sol.reason[2]
    assert np.ma.is_masked(sol.lam[1]) and not np.isnan(sol.lam.data).any()
    one = k.prestretch_for_height(d, hl=0.5)
    assert one.feasible is False and one.lam is None and one.reason


def test_prestretch_for_absolute_height():
    d = k.Design(SUB, KG, L=0.05, lam=1.0)
    a = k.prestretch_for_height(d, height=0.01)
    b = k.prestretch_for_height(d, hl=0.2)
    assert a.lam == pytest.approx(b.lam, rel=1e-15)


@pytest.mark.parametrize("h", [0.1, 0.25, 0.45])
def test_size_for_height(h):
    d = k.Design(SUB, KW, lam=1.3, n=0.7, stack="bilayer")
    sol = k.size_for_height(d, hl=h)
    ref = _ref_prediction(SUB, KW, sol.L, 0.3, 0.7, "bilayer")
    assert float(abs(ref["hl"] - h) / h) < 2e-14
    solH = k.size_for_height(d, height=0.012)
    refH = _ref_prediction(SUB, KW, solH.L, 0.3, 0.7, "bilayer")
    assert float(abs(refH["H"] - 0.012) / 0.012) < 2e-14


def test_size_infeasible():
    flat = k.size_for_height(k.Design(SUB, KG, lam=1.0), hl=0.2)
    assert flat.feasible is False and "flat" in flat.reason
    cap = k.size_for_height(k.Design(SUB, KG, lam=1.2, shape="cap"), hl=0.6)
    assert cap.feasible is False and "cap" in cap.reason


def test_thinning_inverse_finds_first_root_and_max():
    d = k.Design(SUB, KG, L=0.04, lam=1.0, thinning=True)
    sol = k.prestretch_for_height(d, hl=np.array([0.1, 0.2, 0.27, 0.3]))
    # with thinning κL(λ) peaks (C_s ∝ 1/λ² while D tends to the kirigami's): H/L 0.3 is out of
    # reach
    assert sol.feasible.tolist() == [True, True, True, False]
    assert "largest kL reachable" in sol.reason[3]
    for e, h in zip(sol.eps.compressed(), [0.1, 0.2, 0.27]):
        ref = _ref_prediction(SUB, KG, 0.04, e, 1.0, "trilayer", thinning=True)
        assert float(abs(ref["hl"] - h) / h) < 1e-12
        # and it is the first crossing: below it H/L is smaller
        below = _ref_prediction(SUB, KG, 0.04, e * 0.999, 1.0, "trilayer", thinning=True)
        assert below["hl"] < h


# --- rescaling


def _rho_ref(kir, n, eps=0.0, thinning=False):
    with mpmath.workdps(50):
        ts = mpmath.mpf(SUB.thickness) / ((1 + mpmath.mpf(eps)) ** 2 if thinning else 1)
        Es, Ek = refs.E_mr(SUB.C1, SUB.C2), refs.E_mr(kir.C1, kir.C2)
        return mpmath.sqrt(
            refs.D_tri(Es, ts, Ek, kir.thickness, n) / refs.D_bi(Es, ts, Ek, kir.thickness, n)
        )


@pytest.mark.parametrize("lam_bi", [1.0 + 1e-10, 1.1, 1.3, 1.5])
@pytest.mark.parametrize("n", [1e-12, 0.5, 1.0])
def test_same_L_rescale_matches_reference(lam_bi, n):
    bi = k.Design(SUB, KG, L=0.05, eps=lam_bi - 1.0, n=n, stack="bilayer")
    r = k.rescale_to_trilayer(bi)
    rho = _rho_ref(KG, n)
    with mpmath.workdps(50):
        e = mpmath.mpf(lam_bi - 1.0)
        bound = rho / (rho - 1)
        feasible = (1 + e) < bound
        assert r.same_L.feasible == bool(feasible)
        assert_rel(r.lam_bound, bound, where=f"lam bound n={n}")
        assert_rel(r.same_lam.L, rho * mpmath.mpf(0.05), where="L_tri = rho L_bi")
        if feasible:
            eps_tri = rho * e / (1 - (rho - 1) * e)
            # the problem's own condition number is ≈ λ_tri (docs/theory.md, "Conditioning")
            assert_rel(
                r.same_L.eps, eps_tri, tol=1e-13 * float(1 + eps_tri), where=f"eps_tri n={n}"
            )
            # both routes keep κL (so H/L)
            tri = bi.replace(stack="trilayer", eps=r.same_L.eps).predict()
            assert tri.kL == pytest.approx(r.kL, rel=1e-13 * float(1 + eps_tri))


def test_same_L_infeasible_explained_with_size_route():
    bi = k.Design(SUB, KG, L=0.04, lam=1.6, n=0.5, stack="bilayer")
    r = k.rescale_to_trilayer(bi)
    assert r.same_L.feasible is False
    assert "rho/(rho-1)" in r.same_L.reason and r.same_L.lam is None
    assert r.lam_bound < 1.6
    # any L above L_min works at some pre-stretch; the general route confirms it
    g = k.rescale_to_trilayer(bi, L=r.L_min * 1.01).general
    assert g.feasible and g.lam > 1.6
    g2 = k.rescale_to_trilayer(bi, L=r.L_min * 0.99).general
    assert g2.feasible is False


def test_general_route_given_lam():
    bi = k.Design(SUB, KW, L=0.04, lam=1.3, n=0.6, stack="bilayer")
    r = k.rescale_to_trilayer(bi, lam=1.5)
    tri = bi.replace(stack="trilayer", lam=1.5, L=r.general.L).predict()
    assert tri.kL == pytest.approx(r.kL, rel=1e-14)


def test_rescale_with_thinning_uses_root_solve():
    bi = k.Design(SUB, KG, L=0.04, lam=1.1, n=0.5, stack="bilayer", thinning=True)
    r = k.rescale_to_trilayer(bi)
    assert r.same_L.feasible and r.lam_bound is None
    tri = bi.replace(stack="trilayer", eps=r.same_L.eps).predict()
    assert tri.kL == pytest.approx(r.kL, rel=1e-12)
    assert_rel(r.rho, _rho_ref(KG, 0.5, 0.1, thinning=True), where="rho thinning")


def test_thin_substrate_limit_two_root_two():
    thin = k.Material(SUB.C1, SUB.C2, 1e-9)
    bi = k.Design(thin, KG, L=0.04, lam=1.01, stack="bilayer")
    assert k.rescale_to_trilayer(bi).rho == pytest.approx(2 * 2**0.5, rel=1e-6)
