import mpmath
import numpy as np
import pytest
import refs
from hypothesis import given, settings
from hypothesis import strategies as st
from refs import assert_rel

import kiricalc as k

MATERIALS = [(22.1e3, 1.7e3), (17.9e3, 84.5e3), (-2.6e3, 185.8e3), (1.0, 1e8), (1e8, 1e-3)]
# ε from 1e-12 to 10 and λ up to 1e3
STRAINS = [1e-12, 3.7e-9, 1e-6, 1e-3, 0.01, 0.2, 0.4, 1.0, 3.0, 10.0, 99.0, 999.0]


@pytest.mark.parametrize("C1,C2", MATERIALS)
def test_energy_matches_50_digit_reference(C1, C2):
    got = k.mr_energy(C1, C2, eps=np.array(STRAINS))
    assert_rel(got, [refs.W(C1, C2, e) for e in STRAINS], where=f"mr_energy C1={C1}")


@pytest.mark.parametrize("C1,C2", MATERIALS)
def test_stress_matches_50_digit_reference(C1, C2):
    got = k.mr_stress(C1, C2, eps=np.array(STRAINS))
    assert_rel(got, [refs.sigma(C1, C2, e) for e in STRAINS], where=f"mr_stress C1={C1}")


@pytest.mark.parametrize("eps", [1e-6, 0.3, 2.0])
def test_stress_is_half_lambda_dW_dlambda(eps):
    C1, C2 = 17.9e3, 84.5e3
    with mpmath.workdps(50):
        lam = 1 + mpmath.mpf(eps)
        ref = lam / 2 * mpmath.diff(lambda x: refs.W(C1, C2, x - 1), lam)
    assert_rel(k.mr_stress(C1, C2, eps=eps), ref, where="sigma = lam/2 dW/dlam")


def test_small_strain_limit_is_2E_eps_squared():
    C1, C2, eps = 22.1e3, 1.7e3, 1e-9
    E = k.mr_modulus(C1, C2)
    # W = 2Eε² (1 + O(ε)) and σ = 2Eε (1 + O(ε)): the textbook form gives 0 here
    assert abs(k.mr_energy(C1, C2, eps=eps) / (2 * E * eps**2) - 1) < 1e-8
    assert abs(k.mr_stress(C1, C2, eps=eps) / (2 * E * eps) - 1) < 1e-8


def test_lam_and_eps_agree_and_zero_strain_is_zero():
    assert k.mr_energy(1.0, 2.0, lam=1.5) == k.mr_energy(1.0, 2.0, eps=0.5)
    assert k.mr_energy(1.0, 2.0, eps=0.0) == 0.0
    assert k.mr_stress(1.0, 2.0, lam=1.0) == 0.0


def test_scalar_gives_float_array_gives_array():
    assert type(k.mr_energy(1.0, 2.0, eps=0.1)) is float
    out = k.mr_energy(np.array([1.0, 2.0]), 2.0, eps=np.array([[0.1], [0.2]]))
    assert out.shape == (2, 2)


def test_modulus():
    assert k.mr_modulus(22.1e3, 1.7e3) == pytest.approx(142.8e3, rel=1e-15)
    assert k.mr_modulus(-2.6e3, 185.8e3) == pytest.approx(1099.2e3, rel=1e-15)


@given(st.floats(0.0, 5.0), st.floats(0.0, 5.0))
@settings(max_examples=60, deadline=None)
def test_energy_increases_with_stretch_for_kw(e1, e2):
    # kw has C1 < 0 but its equibiaxial energy is still monotone for λ >= 1
    lo, hi = sorted((e1, e2))
    assert k.mr_energy(-2.6e3, 185.8e3, eps=lo) <= k.mr_energy(-2.6e3, 185.8e3, eps=hi)


def test_presets_are_the_paper_table():
    # the constants are the paper's Table 1; the density (which the paper does not give) is
    # the value assumed for every sheet
    same = dict(stretch_range=(1.0, 2.0), density=1070.0)
    assert k.preset("substrate") == k.Material(22.1e3, 1.7e3, 1.1e-3, name="substrate", **same)
    assert k.preset("kg") == k.Material(17.9e3, 84.5e3, 1.6e-3, name="kg", **same)
    assert k.preset("kw") == k.Material(-2.6e3, 185.8e3, 1.4e-3, name="kw", **same)
    assert {"substrate", "kg", "kw"} <= set(k.presets())


def test_unknown_preset():
    with pytest.raises(ValueError, match="'name' must be one of"):
        k.preset("steel")


# -- materials files -------------------------------------------------------------------------

MYSIL = """
[[material]]
name = "mysil"
role = "kirigami"
C1 = "30kPa"
C2 = "5kPa"
thickness = "1.2mm"
density = "1.07g/cm3"
stretch_range = [1.0, 2.5]

[[material]]
name = "soft-sub"
role = "substrate"
C1 = 20000
C2 = 1500
thickness = 0.001
"""


def test_a_materials_file_reads_into_si_beside_the_presets(tmp_path):
    f = tmp_path / "m.toml"
    f.write_text(MYSIL)
    table = k.read_materials(f)
    assert table["mysil"]["C1"] == 30e3 and table["mysil"]["thickness"] == 1.2e-3
    assert table["mysil"]["density"] == pytest.approx(1070.0, rel=1e-15)
    assert (
        table["mysil"]["stretch_range"] == (1.0, 2.5) and table["soft-sub"]["stretch_range"] is None
    )
    m = k.preset("mysil", table)
    assert m == k.Material(
        30e3, 5e3, 1.2e-3, name="mysil", density=1070.0, stretch_range=(1.0, 2.5)
    )
    assert m.E == pytest.approx(6 * 35e3, rel=1e-15)
    both = k.presets(f)
    assert {"kg", "substrate", "mysil", "soft-sub"} <= set(both) and both["soft-sub"][
        "role"
    ] == "substrate"


@pytest.mark.parametrize(
    "entry, message",
    [
        (
            'name = "x"\nrole = "kirigami"\nC1 = 1\nC2 = 1\nthickness = 1\ncolour = "red"',
            "unknown key(s) ['colour']",
        ),
        ('name = "x"\nrole = "kirigami"\nC1 = 1\nC2 = 1', "missing key(s) ['thickness']"),
        (
            'name = "x"\nrole = "kirigami"\nC1 = "3mm"\nC2 = 1\nthickness = 1',
            "key C1 takes a modulus",
        ),
        (
            'name = "x"\nrole = "both"\nC1 = 1\nC2 = 1\nthickness = 1',
            "key role must be one of ['substrate', 'kirigami']",
        ),
        (
            'name = "kg"\nrole = "kirigami"\nC1 = 1\nC2 = 1\nthickness = 1',
            "'kg' is a shipped preset",
        ),
        (
            'name = "x"\nrole = "kirigami"\nC1 = -2\nC2 = 1\nthickness = 1',
            "key C1 + C2 must be > 0 Pa",
        ),
        (
            'name = "x"\nrole = "kirigami"\nC1 = 1\nC2 = 1\nthickness = "-1mm"',
            "key thickness must be > 0 m",
        ),
        (
            'name = "x"\nrole = "kirigami"\nC1 = 1\nC2 = 1\nthickness = 1\nstretch_range = [2, 1]',
            "key stretch_range must satisfy 1 <= low < high",
        ),
        (
            'name = "x"\nrole = "kirigami"\nC1 = 1\nC2 = 1\nthickness = 1\ndensity = "1kPa"',
            "key density takes a density",
        ),
    ],
)
def test_a_bad_materials_entry_names_the_file_the_material_and_the_key(tmp_path, entry, message):
    f = tmp_path / "bad.toml"
    f.write_text("[[material]]\n" + entry + "\n")
    with pytest.raises(ValueError) as err:
        k.read_materials(f)
    assert (
        message in str(err.value)
        and "bad.toml" in str(err.value)
        and "material 1" in str(err.value)
    )


def test_a_materials_file_that_is_not_one(tmp_path):
    f = tmp_path / "m.toml"
    f.write_text("name = 'x'\n")
    with pytest.raises(ValueError, match=r"must hold \[\[material\]\] tables"):
        k.read_materials(f)
    f.write_text("[[material\n")
    with pytest.raises(ValueError, match="is not valid TOML"):
        k.read_materials(f)
    f.write_text(MYSIL + MYSIL)
    with pytest.raises(
        ValueError, match="material 3 \\('mysil'\\): the name 'mysil' is given twice"
    ):
        k.read_materials(f)
