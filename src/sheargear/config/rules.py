"""the config rules between keys: physics, machine and run length, one function each.

Each rule is f(raw, ctx): raw the config mapping as given, ctx the schema.Context of the keys
resolved so far; it raises ConfigError naming the key to change, or returns None. The schema
names each rule with the key after which it runs, and the first line of its docstring is
what the reference (docs/config.md) says of it.
"""

from __future__ import annotations

import math

from sheargear.model.limits import (
    MEASURED_DT_MAX,
    box_fits,
    bytes_text,
    memory_estimate,
    min_box,
    min_particles,
    total_area,
)
from sheargear.model.system import box_length

from .clock import STEP_LIMIT, STEP_TOL, fits_counter
from .errors import ConfigError

__all__ = [
    "PAPER_GAMMA_DOT",
    "PAPER_TOTAL",
    "box_holds_the_particles",
    "dt_within_stability_bound",
    "fields_need_snapshots",
    "fits_in_memory",
    "one_run_length",
    "step_count_fits",
    "strain_per_step_within_bound",
]

# The run that n_steps errors measure a config against to name the key that makes it too
# long: the paper's (Sec. 3), 100 units of the clock at gamma_dot = 1e-5 with the default dt.
PAPER_TOTAL = 100.0
PAPER_GAMMA_DOT = 1e-5


def fits_in_memory(raw, ctx) -> None:
    """The run's arrays (limits.memory_estimate) fit in this machine's physical memory; the
    error gives the largest N that fits."""
    memory, N, n_arms = ctx.memory, ctx["N"], ctx.shape.n_arms
    scheme = ctx["integrator"]
    need = memory_estimate(N, n_arms, scheme)
    if memory is None or need <= memory:
        return
    # the estimate is linear in N up to rounding: step from the linear guess to the largest
    # N that fits (a few calls)
    slope = memory_estimate(1 << 20, n_arms, scheme) / (1 << 20)
    fits = int(memory // slope)
    while fits > 0 and memory_estimate(fits, n_arms, scheme) > memory:
        fits -= 1
    while memory_estimate(fits + 1, n_arms, scheme) <= memory:
        fits += 1
    raise ConfigError("N", raw["N"],
                      f"needs an estimated {bytes_text(need)} for the simulation's arrays "
                      f"({slope:.0f} bytes per particle of {n_arms} arm"
                      f"{'s' if n_arms > 1 else ''}, limits.memory_estimate), more than this "
                      f"machine's {bytes_text(memory)} of memory; use N <= {fits}")


def box_holds_the_particles(raw, ctx) -> None:
    """The box is larger than twice the extent of the largest particle, L > 4 R_max (as
    simulation.min_box_length); the error gives the smallest N that works at this phi."""
    shape, mixture, N, phi = ctx.shape, ctx["mixture"], ctx["N"], ctx["phi"]
    if box_fits(shape, mixture, N, phi):
        return
    L = box_length(total_area(shape, mixture, N), phi)
    raise ConfigError("N", raw["N"],
                      f"gives a box L = {L:.4g} D, not larger than 4 R_max = "
                      f"{min_box(shape, mixture):.4g} D (twice the particle extent); "
                      f"use N >= {min_particles(shape, mixture, phi)} at phi = {phi:g}")


def one_run_length(raw, ctx) -> None:
    """A sheared run's length is strain, a relaxation's (gamma_dot = 0) is time: the other
    key is refused (null stands for absent: `--set strain=` turns a sheared config into a
    relaxation)."""
    if ctx.shearing and raw.get("time") is not None:
        raise ConfigError("time", raw["time"],
                          "is only for gamma_dot = 0 (pure relaxation); a sheared run's "
                          "length is `strain`")
    if not ctx.shearing and raw.get("strain") is not None:
        raise ConfigError("strain", raw["strain"],
                          "is meaningless for gamma_dot = 0; give the run length as `time` "
                          "[t0] instead")


def fields_need_snapshots(raw, ctx) -> None:
    """snapshot_fields are stored with the snapshots: they need snapshot_interval."""
    if ctx["snapshot_fields"] and ctx["snapshot_interval"] is None:
        raise ConfigError("snapshot_fields", raw["snapshot_fields"],
                          "are stored with the snapshots, which snapshot_interval: none "
                          "switches off; set snapshot_interval")


def _dt_given(raw, ctx):
    """dt as given, or its default when it was not."""
    return ctx["dt"] if raw.get("dt") is None else raw["dt"]


def dt_within_stability_bound(raw, ctx) -> None:
    """dt is at most the explicit scheme's stability bound for the stiffest contact
    (limits.stability_bound)."""
    if ctx["dt"] > ctx.dt_max:
        eps = ctx["rkc_damping"]
        damping = f" at rkc_damping = {eps:g}" if eps is not None else ""
        if ctx.measured:
            raise ConfigError("dt", _dt_given(raw, ctx),
                              f"must be <= {ctx.dt_max:.4g} [t0] with stability: measured, "
                              f"{MEASURED_DT_MAX:g} x the adaptive stability bound "
                              f"{ctx.dt_bound:.4g} for this shape and mixture "
                              f"(limits.stability_bound)")
        hint = ("; stability: measured lets the measured spectral radius limit the steps "
                f"(dt up to {MEASURED_DT_MAX * ctx.dt_bound:.4g})"
                if ctx["integrator"] == "adaptive" else "")
        raise ConfigError("dt", _dt_given(raw, ctx),
                          f"must be <= {ctx.dt_max:.4g} [t0], the {ctx['integrator']} "
                          f"stability bound for this shape and mixture{damping} "
                          f"(limits.stability_bound){hint}")


def strain_per_step_within_bound(raw, ctx) -> None:
    """The strain per step gamma_dot dt is at most limits.strain_step_bound (the accuracy of
    the isolated rotation, Eq. (21), and the neighbour-list skin)."""
    gamma_dot, dt, strain_max = ctx["gamma_dot"], ctx["dt"], ctx.strain_max
    if gamma_dot * dt > strain_max * (1.0 + STEP_TOL):
        raise ConfigError("dt", _dt_given(raw, ctx),
                          f"with gamma_dot = {gamma_dot:g} gives a strain per step "
                          f"gamma_dot*dt = {gamma_dot * dt:.4g}, more than the {strain_max:.4g} "
                          f"allowed for this shape, mixture and skin (limits.strain_step_bound: "
                          f"the accuracy of the rotation and the neighbour-list skin); use "
                          f"dt <= {strain_max / gamma_dot:.4g} or a lower gamma_dot")


def step_count_fits(raw, ctx) -> None:
    """n_steps = total / one tick fits the int64 step counter (2^63 - 1); the error names
    the key farthest from the paper's run.

    That is the factor of total / per_step farthest from the paper's run (PAPER_TOTAL at
    PAPER_GAMMA_DOT with the integrator's default dt). per_step may have underflowed to 0
    (gamma_dot = 1e-320)."""
    total, per_step, gamma_dot, dt = ctx.total, ctx.per_step, ctx["gamma_dot"], ctx["dt"]
    ratio = total / per_step if per_step > 0.0 else math.inf
    if fits_counter(ratio):
        return
    length_key = ctx.clock
    excess = {length_key: total / PAPER_TOTAL, "dt": ctx.scheme_dt / dt}
    if gamma_dot > 0.0:
        excess["gamma_dot"] = PAPER_GAMMA_DOT / gamma_dot
    key = max(excess, key=excess.get)
    value = raw[key] if raw.get(key) is not None else dt
    fix = {length_key: f"lower {length_key}", "dt": "raise dt",
           "gamma_dot": "raise gamma_dot"}[key]
    raise ConfigError(key, value,
                      f"gives n_steps = {length_key} / ({ctx.step_name}) = {total:.4g} / "
                      f"{per_step:.4g} = {ratio:.4g} steps, more than a 64-bit step counter "
                      f"holds (2^63 - 1 = {STEP_LIMIT:.4g}); {fix}")
