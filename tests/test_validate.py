"""Bad input: every public function raises ValueError naming the argument, range and value."""

import math
import subprocess
import sys
import warnings

import numpy as np
import pytest

import kiricalc as k

GOOD = dict(E_s=142.8e3, t_s=1.1e-3, E_k=614.4e3, t_k=1.6e-3)
LAMINATE_FUNCS = [
    k.bending_stiffness_bilayer,
    k.bending_stiffness_trilayer,
    k.trilayer_excess_stiffness,
    k.stiffness_ratio_sqrt,
]


@pytest.mark.parametrize("func", LAMINATE_FUNCS + [k.neutral_axis])
@pytest.mark.parametrize(
    "arg,bad,pattern",
    [
        ("t_s", 0.0, r"'t_s' must be > 0 m; got 0.0"),
        ("t_k", -1e-3, r"'t_k' must be > 0 m; got -0.001"),
        ("E_s", math.nan, r"'E_s' must be finite \(not NaN or inf\); got nan"),
        ("E_k", math.inf, r"'E_k' must be finite"),
    ],
)
def test_laminate_bad_values(func, arg, bad, pattern):
    kwargs = dict(GOOD, **{arg: bad})
    with pytest.raises(ValueError, match=pattern):
        func(**kwargs)


@pytest.mark.parametrize("func", LAMINATE_FUNCS)
def test_coverage_and_poisson_ranges(func):
    with pytest.raises(ValueError, match=r"'n' must be in \[0, 1\]; got 1.5"):
        func(**GOOD, n=1.5)
    with pytest.raises(ValueError, match=r"'n' must be in \[0, 1\]; got -0.1"):
        func(**GOOD, n=-0.1)
    with pytest.raises(ValueError, match=r"'nu' must be in \(-1, 0.5\]; got 0.6"):
        func(**GOOD, nu=0.6)
    with pytest.raises(ValueError, match=r"'nu' must be in \(-1, 0.5\]; got -1.0"):
        func(**GOOD, nu=-1.0)


def test_array_error_names_the_element():
    with pytest.raises(
        ValueError, match=r"'t_s' must be > 0 m; got -2.0 at element \[2\] \(2 bad elements\)"
    ):
        k.bending_stiffness_trilayer(142.8e3, np.array([1e-3, 2e-3, -2.0, -1.0]), 614.4e3, 1.6e-3)


@pytest.mark.parametrize("func", [k.mr_energy, k.mr_stress])
def test_strain_arguments(func):
    with pytest.raises(ValueError, match="exactly one of 'lam'"):
        func(1.0, 1.0)
    with pytest.raises(ValueError, match="exactly one of 'lam'"):
        func(1.0, 1.0, lam=1.2, eps=0.2)
    with pytest.raises(ValueError, match=r"'lam' must be >= 1; got 0.9"):
        func(1.0, 1.0, lam=0.9)
    with pytest.raises(ValueError, match=r"'eps' must be >= 0; got -0.01"):
        func(1.0, 1.0, eps=-0.01)
    with pytest.raises(ValueError, match=r"'C1' \+ 'C2' must be > 0 Pa"):
        func(-2.0, 1.0, eps=0.1)
    with pytest.raises(ValueError, match=r"'C2' must be finite"):
        func(1.0, math.nan, eps=0.1)


def test_mr_modulus_and_material():
    with pytest.raises(ValueError, match=r"'C1' \+ 'C2' must be > 0"):
        k.mr_modulus(1.0, -1.0)
    with pytest.raises(ValueError, match=r"'thickness' must be > 0 m; got 0.0"):
        k.Material(1.0, 1.0, 0.0)


def test_balance_and_shapes():
    with pytest.raises(ValueError, match=r"'C_s' must be > 0 N/m; got -1.0"):
        k.curvature(-1.0, 1.0, eps=0.1)
    with pytest.raises(ValueError, match=r"'D' must be > 0 N m; got 0.0"):
        k.curvature(1.0, 0.0, eps=0.1)
    with pytest.raises(ValueError, match=r"'U' must be >= 0"):
        k.curvature_from_energy(-1.0, 1.0, eps=0.1)
    with pytest.raises(ValueError, match=r"'kL' must be >= 0; got -1.0"):
        k.height_ratio(-1.0)
    with pytest.raises(ValueError, match=r"'kL' must be finite"):
        k.height_ratio(math.inf)
    with pytest.raises(ValueError, match=r"'hl' must be in \[0, 0.5\); got 0.7"):
        k.curvature_length(0.7)
    with pytest.raises(ValueError, match=r"'w_over_L' must be in \(0, 0.707107\]"):
        k.cross_area_fraction(0.0)


def test_membrane_and_laminate():
    with pytest.raises(ValueError, match=r"'E' must be > 0 Pa; got -5.0"):
        k.membrane_stiffness(-5.0, 1.0)
    with pytest.raises(ValueError, match="same, non-zero number of layers"):
        k.laminate_stiffness([1.0, 2.0], [1.0])
    with pytest.raises(ValueError, match=r"'t\[1\]' must be > 0 m; got 0.0"):
        k.laminate_stiffness([1.0, 2.0], [1.0, 0.0])
    with pytest.raises(ValueError, match="must be sequences"):
        k.laminate_stiffness(1.0, 1.0)
    with pytest.raises(ValueError, match=r"'nu' must be one value or one per layer"):
        k.laminate_stiffness([1.0, 2.0], [1.0, 1.0], nu=[0.3, 0.3, 0.3])


def test_design_bad_fields():
    s, g = k.preset("substrate"), k.preset("kg")
    with pytest.raises(ValueError, match=r"'L' must be > 0 m; got -0.04"):
        k.Design(s, g, L=-0.04, lam=1.2)
    with pytest.raises(ValueError, match="exactly one of 'lam'"):
        k.Design(s, g)
    with pytest.raises(ValueError, match=r"'stack' must be one of"):
        k.Design(s, g, lam=1.2, stack="quadlayer")
    with pytest.raises(ValueError, match=r"'energy' must be one of"):
        k.Design(s, g, lam=1.2, energy="quadratic")
    with pytest.raises(ValueError, match=r"'substrate' must be a kiricalc.Material"):
        k.Design("substrate", g, lam=1.2)
    with pytest.raises(ValueError, match=r"'n' must be in \[0, 1\]; got 2.0"):
        k.Design(s, g, lam=1.2, n=2.0)
    with pytest.raises(ValueError, match="exactly one of 'hl'"):
        k.prestretch_for_height(k.Design(s, g, lam=1.2))
    with pytest.raises(ValueError, match=r"'height' must be > 0 m"):
        k.size_for_height(k.Design(s, g, lam=1.2), height=-1.0)
    with pytest.raises(ValueError, match="not both"):
        k.rescale_to_trilayer(k.Design(s, g, lam=1.2, stack="bilayer"), L=0.1, lam=1.3)


def test_no_silent_nan_anywhere_on_a_sweep():
    s, g = k.preset("substrate"), k.preset("kw")
    eps = np.concatenate([[0.0], np.geomspace(1e-12, 1e3, 200)])
    for options in (
        {},
        {"thinning": True},
        {"energy": "exact"},
        {"shape": "cap"},
        {"model": "calibrated"},
    ):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the calibrated law outside its range
            p = k.Design(s, g, L=0.05, eps=eps, n=0.3, **options).predict()
        for name, value in p.as_dict().items():
            if name != "model":
                assert np.all(np.isfinite(np.asarray(value, dtype=float))), (name, options)


def test_import_kiricalc_loads_numpy_only():
    code = (
        "import sys, kiricalc; heavy = [m for m in ('scipy', 'sympy', 'skfem', 'matplotlib') "
        "if m in sys.modules]; print(','.join(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
