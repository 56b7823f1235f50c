"""the run's clock: its tick as an exact decimal, and intervals counted in whole ticks.

The clock is the strain gamma = gamma_dot t when shearing, the time t [t0] when relaxing
(gamma_dot = 0), and it counts whole ticks. For euler and heun a tick is a step, gamma_dot dt
of strain (dt of time); for the schemes with a step controller it is 10^-p of the clock, the
largest such decimal quantum that is at most the largest step / TICKS, with TICKS the scheme's
entry of layout.TICKED (4096 for adaptive, 2^20 for rkc): any interval written
with at most p decimals is a whole number of ticks, so samples and snapshots land exactly on
the strains asked for. Every conversion uses the decimal values of the keys (exact rational
arithmetic: 100 / (1e-4 x 0.02) is 5e7, not 49999999.99999999). The run has at most 2^63 - 1
ticks (STEP_LIMIT: the clock is an int64).
"""

from __future__ import annotations

import math
from fractions import Fraction

from sheargear.kernels.layout import TICKED

__all__ = [
    "STEP_LIMIT",
    "STEP_TOL",
    "clock_at",
    "clock_quantum",
    "decimal",
    "fits_counter",
    "tick_count",
    "tick_time",
    "whole_ticks",
]

# Relative tolerance when a clock amount is compared with, or divided into, whole steps:
# gamma_dot*dt is not exact in binary, so strain/(gamma_dot*dt) misses integers by ulps.
STEP_TOL = 1e-9
# Largest n_steps: the step counter is an int64 in the kernels and in the HDF5 file.
STEP_LIMIT = 2**63 - 1


def decimal(x) -> Fraction:
    """The decimal a float was written as: its shortest round-tripping repr, exactly."""
    return Fraction(repr(float(x)))


def clock_quantum(gamma_dot: float, dt: float, integrator: str) -> Fraction:
    """The clock's tick [clock] as an exact rational: gamma_dot dt (dt when gamma_dot = 0) for
    fixed-step schemes; for a scheme with a step controller (adaptive, rkc: dt its largest
    step) the largest 10^-p, p an integer, that is at most gamma_dot dt / TICKED[integrator]
    (dt / TICKED[integrator] when gamma_dot = 0)."""
    largest = decimal(gamma_dot) * decimal(dt) if gamma_dot > 0.0 else decimal(dt)
    if integrator not in TICKED:
        return largest
    bound = largest / TICKED[integrator]
    p = 0
    while Fraction(1, 10**p) > bound:
        p += 1
    return Fraction(1, 10**p)


def whole_ticks(amount: float, quantum: Fraction) -> int:
    """Whole ticks nearest to `amount` [clock], from its decimal value (0.01 / 2e-6 is 5000)."""
    return round(decimal(amount) / quantum)


def clock_at(step: int, quantum: Fraction) -> float:
    """The clock at tick `step`, from its exact value (tick 5000 of 2e-6 is 0.01, not
    0.010000000000000002)."""
    return float(step * quantum)


def tick_count(total: float, quantum: Fraction) -> int:
    """ceil(total / quantum), at least 1, from the decimal value of total; a ratio within a
    relative STEP_TOL of an integer is that integer (a total computed in floating point,
    10 * 0.01 * dt, misses the multiple of the tick it was meant as by an ulp)."""
    ratio = decimal(total) / quantum
    nearest = round(ratio)
    if abs(ratio - nearest) <= STEP_TOL * max(1, nearest):
        return max(1, nearest)
    return max(1, math.ceil(ratio))


def tick_time(quantum: Fraction, gamma_dot: float, dt: float, integrator: str) -> float:
    """Time of one tick [t0]: dt for the fixed-step schemes, the adaptive clock's quantum over
    gamma_dot (or the quantum itself when gamma_dot = 0)."""
    if integrator not in TICKED:
        return dt
    return float(quantum / decimal(gamma_dot)) if gamma_dot > 0.0 else float(quantum)


def fits_counter(ratio: float) -> bool:
    """Whether ceil(ratio) ticks fit the int64 counter (STEP_LIMIT); a float test, so that a
    ratio of inf or 1e300 costs nothing. The largest float below 2^63 is 2^63 - 1024: its
    ceil fits."""
    return ratio < 2.0**63
