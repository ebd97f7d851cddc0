"""Where calibrations are found: a pattern's key, the user's cache before the shipped ones."""

import json

import numpy as np

from kiricalc import calibration_store as store
from kiricalc import patterns

SQUARE = [[-0.02, -0.02], [0.02, -0.02], [0.02, 0.02], [-0.02, 0.02]]
INNER = [[-0.01, -0.01], [0.01, -0.01], [0.01, 0.01], [-0.01, 0.01]]


def test_a_key_is_the_shape_not_its_size():
    p = patterns.polygon(SQUARE, [INNER])
    twice = patterns.polygon(np.array(SQUARE) * 2, [np.array(INNER) * 2])
    assert store.pattern_key(p) == store.pattern_key(twice)
    # the same outlines from another starting vertex are another list, so another key; a
    # kirigami 1 % larger is another pattern
    larger = patterns.polygon(SQUARE, [np.array(INNER) * 1.01])
    assert store.pattern_key(p) != store.pattern_key(larger)
    assert len(store.pattern_key(p)) == 16 and int(store.pattern_key(p), 16) >= 0


def test_the_users_calibration_comes_before_the_shipped_one(tmp_path, monkeypatch):
    p = patterns.polygon(SQUARE, [INNER])
    key = store.pattern_key(p)
    user, shipped = tmp_path / "cache", tmp_path / "shipped"
    monkeypatch.setenv("KIRICALC_CACHE", str(user))
    monkeypatch.setattr(store, "_SHIPPED", str(shipped))
    assert store.user_dir() == str(user / "calibrations") and store.find(p) is None
    shipped.mkdir()
    (shipped / f"{key}.json").write_text(json.dumps({"pattern_key": key, "who": "shipped"}))
    assert store.read(store.find(p))["who"] == "shipped"
    path = store.write({"pattern_key": key, "who": "user"})
    assert path == str(user / "calibrations" / f"{key}.json")
    assert store.read(store.find(p))["who"] == "user"
    assert not list((user / "calibrations").glob("*.tmp"))  # written whole


def test_without_kiricalc_cache_the_platforms_cache_holds_them(monkeypatch, tmp_path):
    monkeypatch.delenv("KIRICALC_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert store.user_dir() == str(tmp_path / "kiricalc" / "calibrations")
