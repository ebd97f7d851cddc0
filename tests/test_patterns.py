"""Patterns own their geometry: each one's n from its own formula agrees with its polygons'
areas; outlines are checked; the CLI reads them."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import kiricalc as k
from kiricalc import patterns as pt
from kiricalc.cli import EXIT_BAD_INPUT, app


def shoelace(poly):
    x, y = np.asarray(poly).T
    return 0.5 * abs(float(np.sum(x * np.roll(y, -1) - y * np.roll(x, -1))))


def test_the_cross_s_n_is_its_polygons_area_ratio():
    p = pt.cross(0.04)
    ratio = shoelace(p.kirigami[0]) / shoelace(p.substrate)
    assert p.n == pytest.approx(ratio, rel=1e-13)
    assert p.n == k.cross_area_fraction() and p.symmetry == "D4" and p.L == 0.04
    # every kirigami edge of the cross lies over bare substrate
    assert len(p.bare_edges()) == len(p.kirigami[0]) and pt.full().bare_edges() == []


def test_the_cross_has_one_validity_rule():
    # the tip corners must fit in the substrate: sqrt(1 - w^2) + w <= scale
    w_max = (1.1 - np.sqrt(2 - 1.1**2)) / 2  # the root of sqrt(1 - w^2) + w = 1.1 below 1/2
    assert pt.cross_area_fraction(w_max * (1 - 1e-9)) > 0
    for bad in (w_max * 1.001, 0.2, 0.7):
        with pytest.raises(ValueError, match="tip corners inside the substrate"):
            pt.cross_area_fraction(bad)
        with pytest.raises(ValueError, match="tip corners inside the substrate"):
            pt.cross(0.04, w_over_L=bad)


def test_the_lotus_n_is_the_circles_and_its_polygons_converge_to_it():
    # a disc of 0.55 R and 60 % of the annulus to R, on a disc of 1.1 R
    exact = (0.55**2 + 0.6 * (1 - 0.55**2)) / 1.1**2
    assert pt.lotus().n == pytest.approx(exact, rel=1e-15)
    fine = pt.lotus(arc_points=400)
    # polygons inscribed in the circles: the substrate's 80-gon is short of pi (1.1 R)^2
    sub_exact = np.pi * (1.1 * 0.02) ** 2
    ratio = shoelace(fine.kirigami[0]) / sub_exact
    assert ratio == pytest.approx(exact, rel=2e-3)
    assert fine.symmetry == "D10" and fine.L == 0.04
    p = pt.lotus(R=0.03, inner=0.5, petals=6, cut=0.25, substrate_scale=1.2)
    assert p.n == pytest.approx((0.25 + 0.75 * 0.75) / 1.44, rel=1e-15)
    assert p.parameters["petals"] == 6 and p.symmetry == "D6" and p.L == 0.06
    with pytest.raises(ValueError, match="'petals'"):
        pt.lotus(petals=2.5)
    with pytest.raises(ValueError, match="'cut'"):
        pt.lotus(cut=1.0)


def square(h, cx=0.0, cy=0.0):
    return [[cx - h, cy - h], [cx + h, cy - h], [cx + h, cy + h], [cx - h, cy + h]]


def test_a_square_on_a_square_covers_exactly_its_area_ratio():
    p = pt.polygon(square(0.02), [square(0.01)])
    assert p.n == 0.25 and p.symmetry == "D4"
    assert p.L == pytest.approx(0.02 * np.sqrt(2), rel=1e-15)  # its diagonal
    closed = pt.polygon(square(0.02) + [square(0.02)[0]], [square(0.01)[::-1]], L=0.05)
    assert closed.n == 0.25 and closed.L == 0.05  # repeated first point, clockwise: the same


def test_holes_are_cut_from_every_layer():
    p = pt.polygon(square(0.02), [square(0.01)], holes=[square(0.002), square(0.002, 0.015, 0.015)])
    hole = 0.004**2
    assert p.n == pytest.approx((0.02**2 - hole) / (0.04**2 - 2 * hole), rel=1e-13)


@pytest.mark.parametrize("sub, kir, holes, message", [
    (square(0.02), [[[0, 0], [0.01, 0.01], [0.01, 0], [0, 0.01]]], [], "crosses itself"),
    (square(0.02), [square(0.01, 0.015)], [], "kirigami polygon 1 is not inside the substrate"),
    (square(0.02), [square(0.01), square(0.005, 0.012)], [], "kirigami polygons 1 and 2 overlap"),
    (square(0.02), [square(0.01)], [square(0.003, 0.01)], "hole 1 straddles a kirigami edge"),
    (square(0.02), [[[0, 0], [0.01, 0]]], [], "at least 3 distinct points"),
    (square(0.02), [[[0, 0], [0.01, 0], [0.02, 0]]], [], "encloses no area"),
    (square(0.02), [], [], "one polygon or more"),
    (square(0.02, 0.03), [square(0.01, 0.03)], [], r"must contain the origin .*x 0\.01 to 0\.05 m"),
])  # fmt: skip
def test_a_bad_outline_is_refused_with_what_is_wrong(sub, kir, holes, message):
    with pytest.raises(ValueError, match=message):
        pt.polygon(sub, kir, holes)


def test_a_polygon_file_in_millimetres(tmp_path):
    f = tmp_path / "sq.json"
    f.write_text(json.dumps({"units": "mm", "substrate": square(20), "kirigami": [square(10)]}))
    p = pt.read_polygon(f)
    assert p.n == 0.25 and p.L == pytest.approx(0.02 * np.sqrt(2), rel=1e-15)
    f.write_text(json.dumps({"units": "mm", "substrate": square(20), "kirigami": [square(10)],
                             "colour": "red"}))  # fmt: skip
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['colour'\]"):
        pt.read_polygon(f)
    f.write_text("{not json")
    with pytest.raises(ValueError, match="is not valid JSON"):
        pt.read_polygon(f)


def test_the_registry_names_every_pattern():
    assert set(pt.PATTERNS) == {"cross", "full", "lotus", "polygon"}
    assert pt.area_fraction("full") == 1.0 and pt.pattern("cross").name == "cross"
    with pytest.raises(ValueError, match="'pattern' must be one of"):
        pt.pattern("star")


# -- the CLI reads the pattern -----------------------------------------------------------------

runner = CliRunner()


def test_the_cli_takes_a_polygon_file_and_the_lotus(tmp_path):
    f = tmp_path / "sq.json"
    f.write_text(json.dumps({"units": "mm", "substrate": square(20), "kirigami": [square(10)],
                             "L": 40}))  # fmt: skip
    res = runner.invoke(app, ["predict", "--lam", "1.5", "--pattern", "polygon", "--pattern-file",
                              str(f), "--json", "--model", "paper"])  # fmt: skip
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["design"]["n"] == 0.25 and out["design"]["L"] == 0.04
    d = k.Design(k.preset("substrate"), k.preset("kg"), L=0.04, lam=1.5, n=0.25, thinning=True)
    assert out["results"]["trilayer"]["hl"] == d.predict().hl
    lotus = json.loads(runner.invoke(app, ["predict", "--lam", "1.5", "--pattern", "lotus",
                                           "--json"]).stdout)  # fmt: skip
    assert lotus["design"]["n"] == pt.lotus().n and lotus["design"]["pattern"] == "lotus"


@pytest.mark.parametrize("args, message", [
    (["predict", "--lam", "1.5", "--pattern", "polygon"], "takes its outlines from --pattern-file"),
    (["predict", "--lam", "1.5", "--pattern-file", "x.json"], "the outline of --pattern polygon"),
    (["predict", "--lam", "1.5", "--pattern", "polygon", "--pattern-file", "none.json"],
     "option --pattern-file: cannot read"),
    (["verify", "--lam", "1.5", "--pattern", "polygon"], "takes its outlines from --pattern-file"),
    (["threshold", "--pattern", "polygon", "--pattern-file", "none.json"],
     "option --pattern-file: cannot read"),
])  # fmt: skip
def test_pattern_errors_are_one_line(args, message):
    res = runner.invoke(app, args)
    assert res.exit_code == EXIT_BAD_INPUT and message in res.stderr


def test_a_polygon_s_mirror_symmetry_is_read_from_its_outlines():
    # a regular five-pointed star with a point on +x: mirror lines at multiples of 36 degrees
    t = np.arange(10) * np.pi / 5
    r = np.where(np.arange(10) % 2 == 0, 1.0, 0.45)
    star = np.column_stack([r * np.cos(t), r * np.sin(t)])
    disc = np.column_stack([1.2 * np.cos(t / 2 * 2), 1.2 * np.sin(t)])  # decagon on the same rays
    assert pt.polygon(disc, [star]).symmetry == "D5"
    # turned off the axis: no mirror line on x, so none the FE can use
    turn = np.array([[np.cos(0.1), -np.sin(0.1)], [np.sin(0.1), np.cos(0.1)]])
    assert pt.polygon(disc, [star @ turn.T]).symmetry == "none"
    # moved along x: only the x axis is left
    assert pt.polygon(square(0.02), [square(0.005, cx=0.004)]).symmetry == "D1"
    assert (
        pt.lotus(petals=7).symmetry
        == "D7"
        == pt.mirror_symmetry(pt.lotus(petals=7).substrate, pt.lotus(petals=7).kirigami)
    )


def test_pattern_parameters_from_the_command_line():
    res = runner.invoke(app, ["predict", "--lam", "1.5", "--pattern", "lotus", "--pattern-param",
                              "inner=0.5", "--pattern-param", "R=25mm", "--json"])  # fmt: skip
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    # the lotus's coverage, written out here: (r_i² + (1 - c)(1 - r_i²)) / s²
    assert out["design"]["n"] == pytest.approx((0.25 + 0.6 * 0.75) / 1.21, rel=1e-15)
    assert out["design"]["L"] == pytest.approx(0.05, rel=1e-15)
    for args, message in [
        (["--pattern-param", "petal=8"], "unknown parameter 'petal'"),
        (["--pattern-param", "petals=8.5"], "must be a whole number"),
        (["--pattern-param", "petals"], "takes NAME=VALUE"),
    ]:
        bad = runner.invoke(app, ["predict", "--lam", "1.5", "--pattern", "lotus", *args])
        assert bad.exit_code == EXIT_BAD_INPUT and message in bad.stderr


def test_a_substrate_off_the_origin_is_refused_by_the_cli_before_any_solve(tmp_path):
    from typer.testing import CliRunner

    from kiricalc.cli import app

    f = tmp_path / "off.json"
    f.write_text(json.dumps({"units": "mm", "substrate": [[10, 10], [50, 10], [50, 50], [10, 50]],
                             "kirigami": [[[20, 20], [40, 20], [40, 40], [20, 40]]]}))  # fmt: skip
    res = CliRunner().invoke(app, ["verify", "--pattern", "polygon", "--pattern-file", str(f)])
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "must contain the origin" in lines[0]
    assert "step" not in res.stderr


def test_the_narrowest_gap_is_the_thinnest_strip_not_a_corner():
    from kiricalc.patterns import polygon

    sq = lambda h, c=(0.0, 0.0): [[c[0] - h, c[1] - h], [c[0] + h, c[1] - h],  # noqa: E731
                                  [c[0] + h, c[1] + h], [c[0] - h, c[1] + h]]  # fmt: skip
    # a 10 mm square 3 mm off the substrate's right side: the bare strip there is 3 mm
    p = polygon(sq(0.02), [sq(0.005, (0.012, 0.0))])
    assert p.narrowest_gap() == pytest.approx(0.003, rel=1e-12)
    # an L's re-entrant corner has segments 10 mm apart around it, no strip: the margin counts
    ell = [[-0.01, -0.005], [0.01, -0.005], [0.01, 0.015], [0.0, 0.015], [0.0, 0.005],
           [-0.01, 0.005]]  # fmt: skip
    assert polygon(sq(0.02), [ell]).narrowest_gap() == pytest.approx(0.005, rel=1e-12)
    # a slot 1 mm wide and 8 mm deep cut into a kirigami square is a strip of bare substrate
    slot = [[-0.005, -0.005], [0.005, -0.005], [0.005, 0.005], [0.0005, 0.005],
            [0.0005, -0.003], [-0.0005, -0.003], [-0.0005, 0.005], [-0.005, 0.005]]  # fmt: skip
    assert polygon(sq(0.02), [slot]).narrowest_gap() == pytest.approx(0.001, rel=1e-12)
