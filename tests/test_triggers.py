"""the run's triggers: which ticks fire, and the next one that does, against brute force."""

import math

import numpy as np
import pytest

from sheargear.config import load_config
from sheargear.runs import driver, output, triggers
from sheargear.runs.triggers import Never, Periodic, WallClock, every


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


class _JitteryClock:
    """A wall clock whose every reading jumps by 0.001-1 s: wall-time checkpoints then fall
    at random ticks, every few chunks."""

    def __init__(self, seed):
        self.t = 0.0
        self.rng = np.random.default_rng(seed)

    def __call__(self):
        self.t += 10.0 ** self.rng.uniform(-3, 0)
        return self.t


def test_clock_checkpoints_fall_on_the_multiples_of_their_period(warm, tmp_path, monkeypatch):
    """checkpoint.strain 0.05 of a 0.2 strain ramp of 1000 steps: the clock checkpoints at
    steps 250, 500 and 750 (and the first and last commits at 0 and 1000), whatever the
    wall-time checkpoints that fall between them."""
    cfg = load_config({"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 16,
                       "phi": 0.5, "gamma_dot": 0.01, "dt": 0.02, "integrator": "heun",
                       "strain": 0.2, "transient": 0.05, "sample_interval": 0.002,
                       "checkpoint": {"strain": 0.05, "minutes": 0.05},
                       "output": str(tmp_path / "run.h5")})
    assert cfg.n_steps == 1000 and cfg.checkpoint_steps == 250
    steps = []
    real_commit = output.commit

    def commit(path, samples, snapshots, pos, turns, state, *args, **kw):
        steps.append(state.shown_step)
        real_commit(path, samples, snapshots, pos, turns, state, *args, **kw)
    monkeypatch.setattr(output, "commit", commit)
    monkeypatch.setattr(triggers.time, "monotonic", _JitteryClock(2))
    driver.run(cfg, quiet=True)
    assert steps[0] == 0 and steps[-1] == 1000 and steps == sorted(steps)
    assert {250, 500, 750} <= set(steps)
    assert len(steps) > 5   # wall-time checkpoints came too
