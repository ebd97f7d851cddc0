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
