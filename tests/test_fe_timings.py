"""The record of FE check times: per kind of check, a median, never in the way of a check."""

import kiricalc as k
from kiricalc.fe import Scene, timings


def _scene(**changes):
    d = k.Design(k.preset("substrate"), k.preset("kg"), lam=1.6, thinning=True)
    return Scene.from_design(d, **changes)


def test_no_record_no_estimate_then_the_median_of_the_last_five(tmp_path, monkeypatch):
    monkeypatch.setenv("KIRICALC_TIMINGS", str(tmp_path / "t.json"))
    s = _scene()
    assert timings.estimate(s) is None
    for t in (9.0, 1.0, 5.0):
        timings.record(s, t)
    assert timings.estimate(s) == 5.0
    for t in (2.0, 3.0, 4.0):
        timings.record(s, t)
    assert timings.estimate(s) == 3.0  # 1, 5, 2, 3, 4 kept: 9 is gone


def test_another_kind_of_check_has_its_own_record(tmp_path, monkeypatch):
    monkeypatch.setenv("KIRICALC_TIMINGS", str(tmp_path / "t.json"))
    timings.record(_scene(), 4.0)
    assert timings.estimate(_scene(level=2)) is None
    assert timings.estimate(_scene(lams=(1.2,))) is None
    assert timings.kind(_scene()) != timings.kind(_scene(element="tet"))


def test_a_record_that_cannot_be_read_or_written_is_ignored(tmp_path, monkeypatch):
    bad = tmp_path / "t.json"
    bad.write_text("{not json")
    monkeypatch.setenv("KIRICALC_TIMINGS", str(bad))
    assert timings.estimate(_scene()) is None
    timings.record(_scene(), 2.0)  # rewritten whole
    assert timings.estimate(_scene()) == 2.0
    monkeypatch.setenv("KIRICALC_TIMINGS", str(tmp_path / "a-file" / "t.json"))
    (tmp_path / "a-file").write_text("")
    timings.record(_scene(), 2.0)  # cannot be written: no error
    assert timings.estimate(_scene()) is None
