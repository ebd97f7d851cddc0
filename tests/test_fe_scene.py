"""Real FE solves of scenes: effects, symmetry, mesh levels, hard cases, honest failure."""

import math
import types
from pathlib import Path

import meshio
import numpy as np
import pytest

import kiricalc as k
from kiricalc import Design, preset
from kiricalc.fe import FESolveError, Scene, verify

SUB, KG, KW = k.preset("substrate-fe"), k.preset("kg-fe"), k.preset("kw")
N_CROSS = k.cross_area_fraction()


def design(**kw):
    base = dict(L=0.04, lam=1.6, n=N_CROSS, thinning=True)
    base.update(kw)
    return k.Design(
        kw.pop("substrate", SUB),
        kw.pop("kirigami", KG),
        **{k_: v for k_, v in base.items() if k_ not in ("substrate", "kirigami")},
    )


def _honest(result):
    """Finite numbers, and a flat answer is said to be flat."""
    d = result.scene.design
    layers = 2 if d.stack == "trilayer" else 1
    thickness = float(d.substrate.thickness) + layers * float(d.kirigami.thickness)
    for r in result.results:
        for value in (r.hl_mid, r.hl_nodes, r.energy):
            assert math.isfinite(value)
        assert r.buckled == (r.H_mid > 0.5 * thickness)
        assert (r.state == "flat") == (not r.buckled)


@pytest.fixture(scope="module")
def quick_cross():
    return verify(design(), level="quick", lams=[1.6])


def test_quick_cross_buckles_and_reports_both_heights(quick_cross):
    r = quick_cross.results[0]
    assert r.buckled and r.state == "positive"
    # the quick level's documented H/L (docs/accuracy.md), to 0.5 %
    assert r.hl_mid == pytest.approx(0.2738, rel=5e-3)
    # the node-based height includes the stack thickness 4.8 mm (0.12 L)
    assert r.hl_nodes > r.hl_mid
    assert r.hl_closed_form == pytest.approx(design().predict().hl, rel=1e-15)
    assert r.ratio == pytest.approx(r.hl_mid / r.hl_closed_form)
    # a trilayer: the flat branch to the threshold, then the buckled branch; no imperfection
    assert quick_cross.branch == "bifurcation"
    assert quick_cross.lam_c == pytest.approx(1.3168, abs=1e-3)
    assert quick_cross.solves[0] == "flat branch from lam = 1 to the threshold"
    assert quick_cross.solves[1].startswith("switch onto the buckled branch at lam_c = 1.31")
    assert "imperfection load" not in quick_cross.assembled
    kinds = [s.kind for s in quick_cross.path]
    assert kinds.count("flat branch") >= 3 and kinds.count("branch switch") == 1
    assert kinds[-1] == "buckled branch"
    assert set(r.energy_by_layer) == {"kirigami_bottom", "substrate", "kirigami_top"}
    assert r.energy_full == pytest.approx(8 * r.energy) and quick_cross.model == "eighth"
    # a minimum: the tangent at the reported state has no negative eigenvalue
    assert r.negative_pivots == 0 and r.stable is True
    # contact is a default effect, and the checked state does not overlap
    assert quick_cross.assembled["edge contact"] > 0
    assert r.surface_overlap is False and quick_cross.trusted is True


@pytest.fixture(scope="module")
def two_layers():
    # the quick level's planar mesh with two element layers through the substrate: fine enough
    # through the thickness for the bare substrate to crease at the arm's edge (a long solve:
    # the tests that use it are slow, which CI runs too)
    return verify(design(), level="quick", lams=[1.6], substrate_sublayers=2, rows=(0.29,))


@pytest.mark.slow
def test_without_contact_the_crease_folds_through_the_kirigami(two_layers):
    free = verify(
        design(),
        level="quick",
        lams=[1.6],
        substrate_sublayers=2,
        rows=(0.29,),
        effects=two_layers.scene.effects - {"contact"},
    )
    r, held = free.results[0], two_layers.results[0]
    assert "edge contact" not in free.assembled
    # with two element layers through the substrate the crease beside the arm passes through
    # the kirigami's edge (docs/fe.md), which the result says: such a state is not trusted
    assert r.surface_overlap is True and r.fold_depth > 0 and free.trusted is False
    # with contact the crease still forms (it folds under the arm's edge), but no longer
    # through it; the contact stiffens the laminate a little: H/L falls by about 1 %, the
    # energy rises
    assert held.surface_overlap is False and two_layers.trusted
    assert held.fold_depth > 0
    assert 0.97 * r.hl_mid < held.hl_mid < r.hl_mid
    assert held.energy > r.energy and held.state == "positive" and held.stable


def test_scene_without_imperfection_neither_assembles_nor_solves_it(quick_cross):
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scene = Scene.from_design(design(), lams=(1.6,), path="imperfection")
        res = scene.without("imperfection").run()
    saddle = [w for w in caught if "is a saddle" in str(w.message)]
    assert "imperfection load" not in res.assembled
    assert not any("re-solve" in s for s in res.solves)
    # the flat state is an equilibrium of the mirror-symmetric mesh: without the imperfection
    # only round-off leaves it past λ_c (how far depends on the factorisation's order), and
    # the report must say which state it found: the flat saddle (one negative eigenvalue,
    # more energy than the buckled state) or the buckled minimum
    r = res.results[0]
    if r.state == "flat":
        assert r.hl_mid < 0.01 and not r.buckled
        assert r.energy > quick_cross.results[0].energy
        assert r.negative_pivots >= 1 and r.stable is False
        assert len(saddle) == 1  # and a warning says it is no stable shape
    else:
        assert r.state == "positive" and r.stable is True and not saddle
        assert r.hl_mid == pytest.approx(quick_cross.results[0].hl_mid, rel=1e-3)


def test_scene_without_prestretch_runs_one_static_solve():
    res = Scene.from_design(design(), lams=(1.6,)).without("prestretch", "imperfection").run()
    assert res.solves == ["static solve at lam = 1 (no pre-stretch effect)"]
    assert abs(res.results[0].hl_mid) < 1e-12 and res.results[0].energy == 0.0


def _models_agree(scene, rel):
    eighth = scene.run()
    quarter = scene.replace(symmetry_model="quarter").run()
    full = scene.without("symmetry").run()
    assert (eighth.model, quarter.model, full.model) == ("eighth", "quarter", "full")
    assert full.dofs > 3 * quarter.dofs and quarter.dofs > 1.8 * eighth.dofs
    a, b, c = eighth.results[0], quarter.results[0], full.results[0]
    for x in (a, b):
        assert abs(x.hl_mid - c.hl_mid) <= rel * c.hl_mid
        assert x.energy_full == pytest.approx(c.energy_full, rel=rel)
    return a, b, c


# three models of one scene, each a full path: slow
@pytest.mark.slow
@pytest.mark.parametrize("element, size", [("tet", 1 / 6), ("hex", 1 / 3)])
def test_eighth_quarter_and_full_model_agree(element, size):
    # a fully covered square bilayer: coarse enough to solve the full model in seconds (the
    # hexahedra halve the planar cells); the larger meshes are the eighth's mirrored, so the
    # three agree to solver tolerance
    bi = k.Design(SUB, KG, L=0.02, lam=1.3, n=1.0, stack="bilayer", thinning=True)
    a, b, c = _models_agree(
        Scene.from_design(bi, pattern="full", lams=(1.3,), mesh_size=size, element=element), 1e-6
    )
    assert a.buckled and a.state == b.state == c.state == "positive"


@pytest.mark.slow
def test_eighth_quarter_and_full_model_agree_on_the_cross():
    # each model carries contact on every arm side it holds; the crease's contact pairing (kept
    # with hysteresis) makes the buckled state depend on the path at about 1e-4, so the models
    # agree to 1e-3, not to solver tolerance (without contact on the other arms they differed
    # by 1.2 %)
    _models_agree(Scene.from_design(design(), lams=(1.6,)), 1e-3)


@pytest.mark.slow
def test_two_meshes_agree_at_lam_1_6(quick_cross, two_layers):
    # the quick level (one element layer through the substrate) against two layers: with
    # contact H/L converges through the thickness (docs/fe.md), the single layer about 2 %
    # below; 3 % leaves room for solver tolerance, not for a change of state
    thin = quick_cross
    a, b = thin.results[0].hl_mid, two_layers.results[0].hl_mid
    assert thin.dofs < two_layers.dofs and thin.trusted and thin.results[0].fold_depth == 0
    assert a < b and abs(a - b) <= 0.03 * b


def _hard_case(case):
    if case == "onset":
        return design(), [1.3]
    if case == "bilayer":
        return design(stack="bilayer"), [1.4]
    if case == "kw":
        return design(kirigami=KW), [1.4]
    thin_s = k.Material(SUB.C1, SUB.C2, SUB.thickness / 10)
    thin_k = k.Material(KG.C1, KG.C2, KG.thickness / 10)
    return k.Design(thin_s, thin_k, L=0.043, lam=1.2, n=N_CROSS, thinning=True), [1.2]


#: the hard cases' documented outcomes (docs/fe.md): H/L at the mid-surface on the quick level.
#: The thin stack is multistable (below): H/L 0.3987 (2.807e-5 J in the eighth), and on the
#: quick level's former mesh (a deeper row beside the arm) the minima 0.3988 and 0.4037 and a
#: saddle at 0.3991
HARD = {"onset": 0.0, "bilayer": 0.3112, "kw": 0.1652, "thin": 0.3987}


#: the thin stack (a tenth of the thicknesses) takes many steps to its multistable state: slow
CASES = [pytest.param(c, marks=pytest.mark.slow) if c == "thin" else c for c in HARD]


@pytest.mark.parametrize("case", CASES)
def test_hard_cases_reach_their_documented_states(case):
    d, lams = _hard_case(case)
    res = verify(d, level="quick", lams=lams)
    _honest(res)
    r = res.results[0]
    # every one converges with no overlap at the crease, to a minimum (no negative eigenvalue);
    # the thin stack is multistable and its path depends on round-off in the threaded
    # factorisation: it may end on a neighbouring minimum, or a saddle between two, which the
    # result reports as such
    assert r.surface_overlap is False and r.stable == (r.negative_pivots == 0)
    assert r.stable is True if case != "thin" else r.negative_pivots <= 1
    if case == "onset":
        # just below the threshold (λ_c = 1.3168): flat, and known to be
        assert r.state == "flat" and r.hl_mid < 1e-9 and res.lam_c > 1.3
        return
    assert r.state == "positive"
    assert r.hl_mid == pytest.approx(HARD[case], rel=0.015 if case == "thin" else 5e-3)
    if case == "bilayer":
        # a bilayer has no flat equilibrium to lose: no threshold, the imperfection path
        assert res.branch == "imperfection" and res.lam_c is None
    else:
        assert res.branch == "bifurcation" and res.lam_c < lams[0]
    if case == "thin":
        # the threshold scales with (t/L)²: a tenth of the thickness, a hundredth of the strain
        assert res.lam_c - 1 == pytest.approx(0.3168 / 100 * (0.043 / 0.04) ** -2, rel=0.4)


def test_starved_solve_raises_with_last_converged_state():
    # one substrate layer given, so that the quick level does not retry the failed path on two
    scene = Scene.from_design(
        design(), lams=(1.6,), max_iter=1, min_step=0.05, substrate_sublayers=1
    )
    with pytest.raises(FESolveError) as info:
        scene.run()
    err = info.value
    # it fails either on the continuation (then it stopped below 1.6) or on the re-solve
    # without the imperfection at 1.6 (then the loaded state at 1.6 is the last converged one)
    assert 1.0 <= err.lam_converged <= err.lam_failed <= 1.6
    assert err.lam_converged < err.lam_failed or "re-solve" in err.reason
    assert "last converged" in str(err) and np.all(np.isfinite(err.state))
    # (the flat branch brackets λ_c from both sides, within 1e-3)
    assert all(step.lam <= err.lam_converged + 1e-3 for step in err.path)


def _failing_where(stopped):
    """A stand-in for the driver's run_scene that fails each scene where ``stopped`` says, by
    its (path, substrate layers); a scene not listed converges (a stand-in result)."""

    def run(scene, progress=None):
        key = (scene.branch, scene.mesh_plan().substrate_sublayers)
        if key not in stopped:
            return types.SimpleNamespace(solves=[], scene=scene, lam_c=None, threshold=None,
                                         fallback=None, factorizations=5)  # fmt: skip
        lam = stopped[key]
        err = FESolveError("step too small", lam + 0.01, lam, np.full(3, float(key[1])), [])
        err.results, err.scene = [f"targets of {key}"], scene
        err.lam_c, err.threshold = 1.3, f"threshold of {key}"
        linear = types.SimpleNamespace(factorizations=40)
        err.built = types.SimpleNamespace(problem=types.SimpleNamespace(linear=linear))
        raise err

    return run


@pytest.mark.parametrize("one, imperfect, two", [(1.88, 1.5, 1.63), (1.63, 1.5, 1.88),
                                                 (1.7, 1.5, 1.7), (1.6, 1.9, 1.7)])  # fmt: skip
def test_when_every_retry_fails_the_attempt_that_got_farther_is_reported(
    monkeypatch, one, imperfect, two
):
    # the quick level's three attempts stand in: the buckled branch and the imperfection path
    # on one substrate layer, the buckled branch on two; each fails where the table says
    import kiricalc.fe.driver

    table = {("bifurcation", 1): one, ("imperfection", 1): imperfect, ("bifurcation", 2): two}
    monkeypatch.setattr(kiricalc.fe.driver, "run_scene", _failing_where(table))
    with pytest.raises(FESolveError) as info:
        Scene.from_design(design(), lams=(2.0,)).run()
    err = info.value
    # the farthest; of equals the later attempt
    key = max(table, key=lambda k_: (table[k_], list(table).index(k_)))
    assert err.lam_converged == max(table.values()) and np.all(err.state == key[1])
    assert err.results == [f"targets of {key}"]
    assert err.scene.branch == key[0] and err.scene.mesh_plan().substrate_sublayers == key[1]
    names = {
        ("bifurcation", 1): "buckled branch, one substrate layer",
        ("imperfection", 1): "imperfection path, one substrate layer",
        ("bifurcation", 2): "two substrate layers",
    }
    assert f"({names[key]};" in str(err)
    for other in set(table) - {key}:
        assert f"{names[other]}: stopped at lam = {table[other]:g}" in str(err)


def test_a_failed_buckled_branch_is_solved_again_along_the_imperfection_path(monkeypatch):
    import kiricalc.fe.driver

    monkeypatch.setattr(kiricalc.fe.driver, "run_scene", _failing_where({("bifurcation", 1): 1.91}))
    result = Scene.from_design(design(), lams=(2.0,)).run()
    # the same mesh, the other path; the flat branch's threshold is kept, and it says so
    assert result.scene.branch == "imperfection"
    assert result.scene.mesh_plan().substrate_sublayers == 1
    assert result.fallback == "imperfection path"
    assert result.factorizations == 5 + 40  # the failed attempt's work counts
    assert result.lam_c == 1.3 and result.threshold == "threshold of ('bifurcation', 1)"
    assert "buckled branch failed" in result.solves[0] and "lam = 1.91" in result.solves[0]
    # a path asked for is not replaced
    with pytest.raises(FESolveError):
        Scene.from_design(design(), lams=(2.0,), path="bifurcation", substrate_sublayers=1).run()
    # nor does a bilayer (its own path is the imperfection path) take the buckled branch
    monkeypatch.setattr(
        kiricalc.fe.driver,
        "run_scene",
        _failing_where({("imperfection", 1): 1.5, ("imperfection", 2): 1.4}),  # fmt: skip
    )
    with pytest.raises(FESolveError, match="two substrate layers: stopped at lam = 1.4"):
        Scene.from_design(design(stack="bilayer"), lams=(2.0,)).run()


def test_vtu_export(quick_cross, tmp_path):
    path = quick_cross.write_vtu(str(tmp_path / "cross.vtu"))
    mesh = meshio.read(path)
    assert mesh.points.shape[1] == 3 and "displacement" in mesh.point_data
    assert np.isfinite(mesh.point_data["displacement"]).all()


def test_scene_validation():
    with pytest.raises(ValueError, match="'effects' must be drawn from"):
        Scene.from_design(design(), effects=frozenset({"magnetism"}))
    with pytest.raises(ValueError, match="'level' must be one of"):
        Scene.from_design(design(), level="ultra")
    with pytest.raises(ValueError, match="strictly increasing"):
        Scene.from_design(design(), lams=(1.6, 1.4))
    with pytest.raises(ValueError, match="'poisson' must be in"):
        Scene.from_design(design(), poisson=0.5)
    with pytest.raises(ValueError, match="'volumetric' must be one of"):
        Scene.from_design(design(), volumetric="reduced")
    with pytest.raises(ValueError, match="'volumetric' must be 'point' with element='hex'"):
        Scene.from_design(design(), volumetric="mean")
    with pytest.raises(ValueError, match="'element' must be one of"):
        Scene.from_design(design(), element="wedge")
    plan = Scene.from_design(design(), sublayers=3).mesh_plan()
    assert (plan.sublayers, plan.substrate_sublayers) == (3, 6)
    assert Scene.from_design(design(), substrate_sublayers=3).mesh_plan().substrate_sublayers == 3
    with pytest.raises(
        ValueError, match="'substrate_sublayers' must be a whole number >= 1; got 0"
    ):
        Scene.from_design(design(), substrate_sublayers=0)
    with pytest.raises(ValueError, match="'substrate_sublayers' must be even with element='tet'"):
        Scene.from_design(design(), substrate_sublayers=3, element="tet")
    plan = Scene.from_design(design(), across=2, rows=(0.1, 0.2)).mesh_plan()
    assert plan.kind == "strips" and plan.across == 2
    assert plan.rows == pytest.approx((0.1 * 1.1e-3, 0.2 * 1.1e-3), rel=1e-15)
    graded = Scene.from_design(design(), mesh_kind="graded", mesh_size=1 / 20, edge_size=1 / 20)
    assert graded.mesh_plan().kind == "graded" and graded.mesh_plan().edge is None
    assert Scene.from_design(design(), pattern="full").mesh_plan().kind == "graded"
    with pytest.raises(ValueError, match="'edge_size' must be in"):
        Scene.from_design(design(), edge_size=0.0)
    with pytest.raises(ValueError, match="'across' must be a whole number"):
        Scene.from_design(design(), across=1.5)
    with pytest.raises(ValueError, match="'rows' must be increasing depths in"):
        Scene.from_design(design(), rows=(0.3, 0.1))
    with pytest.raises(ValueError, match="'mesh_kind' must be one of"):
        Scene.from_design(design(), mesh_kind="hex")


def test_volumetric_option_reaches_the_model():
    # mean dilatation relaxes the bulk constraint: the same coarse bilayer bends further
    bi = k.Design(SUB, KG, L=0.02, lam=1.3, n=1.0, stack="bilayer", thinning=True)
    scene = Scene.from_design(bi, pattern="full", lams=(1.3,), mesh_size=1 / 6, element="tet")
    point, mean = scene.run(), scene.replace(volumetric="mean").run()
    _honest(mean)
    assert point.as_dict()["volumetric"] == "point" and mean.as_dict()["volumetric"] == "mean"
    assert mean.results[0].hl_mid > point.results[0].hl_mid


@pytest.mark.parametrize("n", [1, 3])
def test_substrate_sublayers_reach_the_mesh(n):
    from kiricalc.fe.build import build_model

    built = build_model(Scene.from_design(design(), substrate_sublayers=n))
    z = np.unique(np.round(built.lmesh.points[2], 12))  # vertex heights [m], to 1 pm
    t_k, t_s = float(KG.thickness), float(SUB.thickness)
    in_substrate = z[(z >= t_k - 1e-12) & (z <= t_k + t_s + 1e-12)]
    assert len(in_substrate) == n + 1  # its element interfaces, both faces included
    assert np.diff(in_substrate) == pytest.approx(np.full(n, t_s / n), abs=2e-12)


EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "patterns"


@pytest.mark.slow
def test_a_star_polygon_buckles_in_its_tenth_and_unfolds_into_a_five_fold_shape():
    from kiricalc import patterns

    star = patterns.read_polygon(EXAMPLES / "star.json")
    d = Design(preset("substrate"), preset("kg"), L=star.L, n=star.n, lam=1.3, thinning=True)
    r = verify(d, pattern="polygon", geometry=star)
    x = r.results[0]
    assert r.model == "sector" and r.copies == 10 and r.overlap_checked
    assert "contact" not in r.scene.effects  # refused for outline patterns, never half-built
    assert 1.1 < r.lam_c < 1.25 and x.state == "positive" and x.stable
    assert 0.08 < x.hl_mid < 0.14
    whole = r.midsurface()
    assert whole.shape[1] == 10 * r.midsurface(whole=False).shape[1]
    # the unfolded shape is the star's: the same under a turn by 72° (to round-off)
    turn = 2 * np.pi / 5
    c, s = np.cos(turn), np.sin(turn)
    turned = np.vstack([c * whole[0] - s * whole[1], s * whole[0] + c * whole[1], whole[2]])
    gap = np.linalg.norm(turned[:, :, None] - whole[:, None, ::7], axis=0).min(axis=0)
    assert gap.max() <= 1e-9 * star.L


def test_contact_is_refused_for_an_outline_pattern_rather_than_skipped():
    from kiricalc import patterns

    d = Design(preset("substrate"), preset("kg"), L=0.04, lam=1.6)
    assert "contact" not in Scene.from_design(d, pattern="lotus").effects
    with pytest.raises(ValueError, match="'effects'.*contact"):
        Scene(d, pattern="lotus", effects=frozenset({"prestretch", "contact"}))
    with pytest.raises(ValueError, match="'geometry'"):
        Scene(d, pattern="polygon")
    assert Scene(d, pattern="lotus", effects=frozenset({"prestretch"})).geometry.name == "lotus"
    assert patterns.lotus().symmetry == "D10"


@pytest.mark.slow
def test_the_lotus_buckles_into_a_dome_above_its_threshold():
    from kiricalc import patterns

    lotus = patterns.lotus()
    d = Design(preset("substrate"), preset("kg"), L=lotus.L, n=lotus.n, lam=2.0, thinning=True)
    r = verify(d, lams=(1.4, 2.0), pattern="lotus")
    flat, dome = r.results
    assert r.model == "sector" and r.copies == 20
    # the rim beyond the petals wrinkles first, at the standard level's λ_c (1.534)
    assert r.lam_c == pytest.approx(1.5335, abs=5e-4) and flat.state == "flat" and flat.stable
    # docs/patterns.md: H/L 0.1351 at the quick level (0.1331 at the standard one)
    assert dome.state == "positive" and dome.stable
    assert dome.hl_mid == pytest.approx(0.1351, abs=1e-3)
    # a dome: the rim stands above the centre all the way round
    mid = r.midsurface()
    rim = np.hypot(mid[0], mid[1]) > 0.9 * np.hypot(mid[0], mid[1]).max()
    assert mid[2][rim].min() - mid[2].min() > 0.8 * dome.H_mid


def _polygon_check(name):
    from kiricalc import patterns

    geometry = patterns.read_polygon(f"examples/patterns/{name}.json")
    d = Design(preset("substrate-fe"), preset("kg-fe"), L=geometry.L, n=geometry.n, lam=2.0,
               thinning=True)  # fmt: skip
    return verify(d, lams=(1.6, 2.0), pattern="polygon", geometry=geometry)


# docs/accuracy.md's per-pattern table (python benchmarks/fe_accuracy.py patterns), at the quick
# level on the FE design. The tolerances are below what a 2 % change does: on the square, L
# 2 % larger moves lambda_c by 2.5e-3 and H/L by 1.5e-3 relative; kirigami moduli 2 % stiffer
# move lambda_c by 1.1e-4 and H/L by 5.8e-4 and 8.7e-4 relative.
@pytest.mark.slow
@pytest.mark.parametrize(
    "name, dofs, lam_c, hl",
    [
        ("square", 7496, 1.058385, (0.309174, 0.273768)),
        ("star", 5948, 1.165861, (0.145714, 0.165446)),
    ],  # fmt: skip
)
def test_a_polygon_pattern_at_the_quick_level_keeps_its_measured_figures(name, dofs, lam_c, hl):
    r = _polygon_check(name)
    assert r.model == "sector" and r.dofs == dofs and r.overlap_checked
    assert r.lam_c == pytest.approx(lam_c, abs=5e-5)
    assert [x.hl_mid for x in r.results] == pytest.approx(list(hl), rel=3e-4)
    assert all(x.stable and x.state == "positive" for x in r.results)


def test_a_newly_registered_pattern_is_meshed_from_its_outlines_by_the_fe():
    from kiricalc import patterns
    from kiricalc.fe.build import build_model

    def hexagon(L=0.04):
        t = np.linspace(0, 2 * np.pi, 6, endpoint=False)
        h = 0.6 * L
        square = [[-h, -h], [h, -h], [h, h], [-h, h]]
        return patterns.polygon(square, [0.5 * L * np.column_stack([np.cos(t), np.sin(t)])])

    patterns.register_pattern("hexagon_test", hexagon)
    try:
        d = Design(preset("substrate"), preset("kg"), L=0.04, lam=1.3, thinning=True)
        built = build_model(Scene.from_design(d, pattern="hexagon_test"))
    finally:
        del patterns.PATTERNS["hexagon_test"]
    assert built.pattern.model == "sector" and built.pattern.copies == 4
    # its far mirror plane is x = 0: u_x held there, u_y free, no weighted tie
    problem = built.problem
    X = built.disc.nodes
    on = (np.abs(X[0]) < 1e-12) & (X[1] > 1e-3)
    index = problem.index.reshape(-1, 3)
    assert on.sum() > 4 and np.all(index[on, 0] < 0) and np.all(index[on, 1] >= 0)
    assert problem.weights is None


def test_the_quick_level_gives_a_narrow_strip_two_substrate_layers():
    # the lotus's 2 mm rim wrinkles before its dome rises; one quadratic layer through the
    # substrate cannot follow it (docs/fe.md, "Mesh levels"). The cross keeps its one layer
    # and its retry on two; an override is taken as it is
    from kiricalc import patterns

    d = Design(preset("substrate"), preset("kg"), L=0.04, lam=1.6, thinning=True)
    lotus = Scene.from_design(d, level=1, pattern="lotus", geometry=patterns.lotus())
    assert lotus.mesh_plan().substrate_sublayers == 2 and not lotus._quick_retry()
    cross_ = Scene.from_design(d, level=1)
    assert cross_.mesh_plan().substrate_sublayers == 1 and cross_._quick_retry()
    one = Scene.from_design(d, level=1, pattern="lotus", geometry=patterns.lotus(),
                            substrate_sublayers=1)  # fmt: skip
    assert one.mesh_plan().substrate_sublayers == 1 and not one._quick_retry()
    assert Scene.from_design(d, level=2, pattern="lotus").mesh_plan().substrate_sublayers == 2
    # an L whose narrowest strip is 5 mm (4.5 substrate thicknesses) keeps one layer
    ell = patterns.read_polygon(EXAMPLES / "ell.json")
    wide = Scene.from_design(d, level=1, pattern="polygon", geometry=ell)
    assert wide.mesh_plan().substrate_sublayers == 1 and wide._quick_retry()
