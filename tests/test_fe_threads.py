"""The assembly's threads: their count, its setting, and results that do not depend on it."""

import pytest

from kiricalc.fe import threads


def test_the_thread_count_follows_the_environment(monkeypatch):
    monkeypatch.setenv("KIRICALC_THREADS", "3")
    assert threads.workers() == 3
    monkeypatch.delenv("KIRICALC_THREADS")
    assert threads.workers() >= 1


@pytest.mark.parametrize("value", ["0", "-2", "two", "1.5"])
def test_a_bad_thread_count_names_the_variable_its_range_and_the_value(monkeypatch, value):
    monkeypatch.setenv("KIRICALC_THREADS", value)
    with pytest.raises(
        ValueError, match=rf"KIRICALC_THREADS must be a whole number >= 1; got '{value}'"
    ):
        threads.workers()


@pytest.mark.parametrize("count", ["1", "2", "4"])
def test_batches_come_back_in_order(monkeypatch, count):
    monkeypatch.setenv("KIRICALC_THREADS", count)
    assert threads.map_batches(lambda b: b * b, list(range(9))) == [b * b for b in range(9)]
    assert threads.map_batches(lambda b: b, []) == []


def _openblas_threads():
    from threadpoolctl import threadpool_info

    counts = [i["num_threads"] for i in threadpool_info() if i["internal_api"] == "openblas"]
    return counts


def test_a_decorated_run_holds_openblas_to_one_thread_and_restores_it():
    before = _openblas_threads()
    if not before:
        pytest.skip("no OpenBLAS loaded")
    seen = []
    threads.one_blas_thread(lambda: seen.extend(_openblas_threads()))()
    assert seen and set(seen) == {1}
    assert _openblas_threads() == before


def test_an_fe_run_factors_with_openblas_on_one_thread(monkeypatch):
    # OpenBLAS's idle threads would spin beside PARDISO's factorisation and take a core
    import kiricalc as k
    from kiricalc.fe import linear, threshold

    if not _openblas_threads():
        pytest.skip("no OpenBLAS loaded")
    seen, factor = [], linear.TangentSolver.factor

    def recording(self, K):
        seen.extend(_openblas_threads())
        return factor(self, K)

    monkeypatch.setattr(linear.TangentSolver, "factor", recording)
    d = k.Design(k.preset("substrate-fe"), k.preset("kg-fe"), L=0.04, lam=1.6,
                 n=k.cross_area_fraction(), thinning=True)  # fmt: skip
    assert threshold(d).lam_c is not None
    assert seen and set(seen) == {1}
