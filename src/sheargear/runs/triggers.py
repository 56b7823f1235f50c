"""when a run acts: periodic triggers on its integer clock, and one on the wall clock.

A clock trigger answers two questions about tick n of the run's clock (RunConfig.per_step):
does n fire (`trigger(n)`), and which is the first tick after n that fires
(`trigger.next_after(n)`), so that the run can advance straight to it. HOOMD-blue's
`hoomd.trigger.Periodic` is the model. The answers depend on n alone, never on how the run
got there: a resumed run fires on the same ticks as one never stopped.
"""

import math
import time


class Periodic:
    """Fires on the ticks n = phase + k period, k = 0, 1, 2, ...

    period: ticks between two firings (>= 1); phase: the first tick that fires (>= 0).
    """

    def __init__(self, period, phase=0):
        if int(period) != period or period < 1:
            raise ValueError(f"period = {period!r}: must be a whole number of ticks >= 1")
        if int(phase) != phase or phase < 0:
            raise ValueError(f"phase = {phase!r}: must be a whole number of ticks >= 0")
        self.period = int(period)
        self.phase = int(phase)

    def __call__(self, n):
        return n >= self.phase and (n - self.phase) % self.period == 0

    def next_after(self, n):
        """The first tick after n (> n) that fires."""
        if n < self.phase:
            return self.phase
        return n + self.period - (n - self.phase) % self.period

    def __repr__(self):
        return f"Periodic(period={self.period}, phase={self.phase})"


class Never:
    """Fires on no tick (a period of infinity: snapshots or clock checkpoints turned off)."""

    def __call__(self, n):
        return False

    def next_after(self, n):
        """inf: no tick fires after n (min() with the ticks of other triggers ignores it)."""
        return math.inf

    def __repr__(self):
        return "Never()"


def every(period):
    """Periodic(period) from tick 0, or Never() for period 0 (RunConfig's 'never')."""
    return Periodic(period) if period else Never()


class WallClock:
    """Fires once `seconds` of wall time (time.monotonic) have passed since its last reset,
    or since it was made; seconds = inf: never. Only for what must not change the run's
    results (checkpoints): where the wall clock fires depends on the machine and its load."""

    def __init__(self, seconds):
        self.seconds = float(seconds)
        self.reset()

    def reset(self):
        """Start the interval anew, from now."""
        self.start = time.monotonic()

    def __call__(self):
        return time.monotonic() - self.start >= self.seconds

    def __repr__(self):
        return f"WallClock(seconds={self.seconds!r})"
