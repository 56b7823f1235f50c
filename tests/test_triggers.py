"""the run's triggers: which ticks fire, and the next one that does, against brute force."""

import math

import pytest

from sheargear.run import triggers
from sheargear.run.triggers import Never, Periodic, WallClock, every


@pytest.mark.parametrize("period, phase", [(1, 0), (3, 0), (7, 2), (5, 11), (64, 63)])
def test_periodic_fires_on_phase_plus_multiples_of_the_period(period, phase):
    t = Periodic(period, phase)
    fires = [n for n in range(200) if t(n)]
    assert fires == list(range(phase, 200, period))


@pytest.mark.parametrize("period, phase", [(1, 0), (3, 0), (7, 2), (5, 11), (64, 63)])
def test_next_after_is_the_first_later_tick_that_fires(period, phase):
    t = Periodic(period, phase)
    for n in range(150):
        assert t.next_after(n) == next(m for m in range(n + 1, 400) if t(m)), n


def test_periodic_is_exact_on_clocks_near_the_int64_limit():
    """A period of 2^62 ticks, asked about ticks beyond 2^62 (Python ints: no rounding)."""
    big = 2 ** 62
    t = Periodic(big)
    assert t(2 * big) and not t(2 * big - 1)
    assert t.next_after(big) == 2 * big and t.next_after(big - 1) == big


@pytest.mark.parametrize("period, phase", [(0, 0), (-2, 0), (1.5, 0), (3, -1), (3, 0.5)])
def test_periodic_refuses_what_is_not_a_whole_tick(period, phase):
    with pytest.raises(ValueError, match="whole number of ticks"):
        Periodic(period, phase)


def test_never_fires_and_leaves_min_to_the_other_triggers():
    t = Never()
    assert not any(t(n) for n in range(100))
    assert t.next_after(10) == math.inf
    assert min(42, t.next_after(10), Periodic(5).next_after(10)) == 15


def test_every_zero_is_never():
    assert isinstance(every(0), Never)
    assert every(4)(8) and not every(4)(9)


def test_wall_clock_fires_after_its_interval_since_the_last_reset(monkeypatch):
    now = [100.0]
    monkeypatch.setattr(triggers.time, "monotonic", lambda: now[0])
    t = WallClock(30.0)
    now[0] = 129.9
    assert not t()
    now[0] = 130.0
    assert t()
    t.reset()
    assert not t()
    now[0] = 160.0
    assert t()


def test_wall_clock_of_infinite_seconds_never_fires(monkeypatch):
    now = [0.0]
    monkeypatch.setattr(triggers.time, "monotonic", lambda: now[0])
    t = WallClock(math.inf)
    now[0] = 1e300
    assert not t()
