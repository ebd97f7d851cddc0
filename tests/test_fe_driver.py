"""The driver's reports: a state is what it says it is."""

import dataclasses

import pytest

import kiricalc as k
from kiricalc.fe import driver, verify


def test_a_saddle_is_reported_as_one_with_a_warning(monkeypatch):
    # the reference cross's states are minima; here the one at 1.6 is measured as a saddle
    # (its inertia forced to one negative eigenvalue), and the report must say so
    real = driver.measure_state

    def saddle_at_16(built, lam, u, *args, **kwargs):
        r = real(built, lam, u, *args, **kwargs)
        return dataclasses.replace(r, stable=False, negative_pivots=1) if lam == 1.6 else r

    monkeypatch.setattr(driver, "measure_state", saddle_at_16)
    d = k.Design(k.preset("substrate"), k.preset("kg"), L=0.04, lam=1.6, thinning=True)
    with pytest.warns(UserWarning, match=r"lambda = 1.6 is a saddle \(1 negative eigenvalue"):
        res = verify(d, lams=[1.5, 1.6])
    assert [r.stable for r in res.results] == [True, False]


def test_minima_raise_no_warning(recwarn):
    d = k.Design(k.preset("substrate"), k.preset("kg"), L=0.04, lam=1.6, thinning=True)
    res = verify(d, lams=[1.6])
    assert res.results[0].stable is True
    assert not [w for w in recwarn if "saddle" in str(w.message)]
