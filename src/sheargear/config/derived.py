"""what follows from a config without running it: each quantity `sheargear validate` prints,
its value, unit and meaning, side by side in one table (QUANTITIES).

Pure Python and numpy: nothing is placed, built or compiled. docs/config.md lists the table
(reference.py).
"""

from __future__ import annotations

from dataclasses import dataclass

from sheargear.kernels.layout import NORM_PERCENTILE, PERCENTILES, TICKED, norm_code
from sheargear.model import shapes
from sheargear.model.limits import (
    memory_estimate,
    min_box,
    min_particles,
    stability_bound,
    strain_step_bound,
    total_area,
)
from sheargear.model.system import box_length, species_counts

__all__ = ["EVALUATIONS_PER_STEP", "FEWEST_EVALUATIONS_PER_STEP", "QUANTITIES", "Quantity",
           "derived_rows", "derived_values", "fewest_evaluations", "fewest_steps", "meaning",
           "norm_rank", "norm_text"]

# Force evaluations per integration step of the fixed-step schemes: Euler one, Heun two (the
# predictor's and the corrector's). A controller's schemes take steps of their own choosing
# at a varying cost (rejected tries, RKC's stages): only a calibration run measures both.
EVALUATIONS_PER_STEP = {"euler": 1, "heun": 2}
# Force evaluations of an accepted step of a controller's scheme, at the least: adaptive
# Heun-Euler evaluates at the state and at the predictor (a rejected try adds more); an RKC2
# step takes s >= 2 stages of one evaluation each (kernels.rkc.stages_for); power iterations,
# and the evaluation at a step's start that a wrap or a rebuild makes necessary, add more.
FEWEST_EVALUATIONS_PER_STEP = {"adaptive": 2, "rkc": 2}


@dataclass(frozen=True)
class Quantity:
    """One derived quantity: its name (the key of derived_values), unit ("1" for a ratio, ""
    for a count) and meaning; `controller`, when given, is its meaning for the schemes whose
    step controller chooses the steps (layout.TICKED: adaptive, rkc)."""

    name: str
    unit: str
    meaning: str
    controller: str | None = None


QUANTITIES = (
    Quantity("L", "D", "the box edge, sqrt(sum of the particle areas / phi), Eq. (15)"),
    Quantity("min_L", "D", "4 R_max, with R_max = D_max (radius + 1/2) the bounding radius of "
             "the largest species: the box edge L must exceed it, so that no particle can "
             "touch two images of another"),
    Quantity("area", "D^2", "the area A of one particle of width D = 1, the union of its "
             "spherocylinder arms"),
    Quantity("mean_area", "D^2", "the mean particle area <A_i>: D_i^2 A summed over the "
             "mixture's counts, over N"),
    Quantity("C", "1", "C = dI/I, the shape's anisotropy of inertia, which sets the rotational "
             "drag f(theta), Eq. (11): 0 for disks and equal-armed crosses, towards 1 for long rods"),
    Quantity("convexity", "1", "A/A_env, the particle's area over that of its convex envelope "
             "(Fig. 5): 1 for convex shapes, smaller the more non-convex"),
    Quantity("counts", "", "particles of each species of the mixture, in its order (fraction "
             "times N, the largest remainders rounded up so that they sum to N)"),
    Quantity("integration_steps", "", "the steps of the run, exact: total / (gamma_dot dt) "
             "(time / dt for a relaxation)",
             controller="the fewest steps the controller can take (every step the largest, "
             "dt); it chooses its steps: --estimate estimates them"),
    Quantity("force_evaluations", "", "the pair-force evaluations of the run, exact: one a "
             "step for euler, two for heun (predictor and corrector)",
             controller="the fewest the controller can take: two for each of the fewest "
             "steps (adaptive's state and predictor, rkc's s >= 2 stages); rejected tries and "
             "further stages add more: --estimate estimates them"),
    Quantity("n_samples", "", "the samples of the steady state: one every sample_interval "
             "after the transient"),
    Quantity("n_snapshots", "", "the snapshots over the whole run, one every "
             "snapshot_interval (0: none)"),
    Quantity("isolated_rotation", "1", "-<theta_dot>/gamma_dot of an isolated particle, "
             "sqrt(1 - C^2)/2, Eq. (21): the dilute limit of the rotation rate"),
    Quantity("isolated_S2", "1", "the nematic order S2 of an isolated particle, "
             "(1 - sqrt(1 - C^2))/C, Eq. (22)"),
    Quantity("dt_max", "t0", "the integrator's stability bound for the stiffest contact, with "
             "6 contacts a particle: dt may not exceed it (with stability: measured, "
             "4 x it)"),
    Quantity("strain_step_max", "strain", "the largest strain per step gamma_dot dt allowed, "
             "min(0.05, skin / min_L): the accuracy of the rotation rate, and no arm pair "
             "carried across the neighbour-list skin in one step"),
    Quantity("min_N", "", "the fewest particles from which on every N gives a box edge "
             "larger than min_L at this phi"),
    Quantity("norm_rank", "", "the rank, from the smallest, of the per-particle error that "
             "the step controller holds at tol: ceil(N Q / 100) of the N (error_norm pQ only; "
             "numpy.percentile's inverted_cdf)"),
    Quantity("memory_MiB", "MiB", "the run's arrays (state, neighbour lists at their starting "
             "capacity, pair slots); the interpreter, the compiled kernels and HDF5 add a "
             "fixed amount"),
)

_BY_NAME = {q.name: q for q in QUANTITIES}
# the quantities that are a floor for a controller's scheme
FLOORS = ("integration_steps", "force_evaluations")


def meaning(name: str, integrator: str) -> str:
    """The meaning of quantity `name` for a run of `integrator`."""
    q = _BY_NAME[name]
    return q.controller if q.controller and integrator in TICKED else q.meaning


def fewest_steps(cfg) -> int:
    """The fewest integration steps of cfg's run: its exact count for a fixed-step scheme;
    for a controller's, every step the largest (dt), ceil(ticks / ticks per dt)."""
    if cfg.integrator not in TICKED:
        return cfg.n_steps
    return -(-cfg.n_steps // int(cfg.dt // cfg.tick))


def fewest_evaluations(cfg) -> int:
    """The fewest force evaluations of cfg's run: its exact count for a fixed-step scheme
    (EVALUATIONS_PER_STEP a step); for a controller's, FEWEST_EVALUATIONS_PER_STEP for each
    of fewest_steps."""
    per_step = EVALUATIONS_PER_STEP.get(cfg.integrator)
    if per_step is None:
        per_step = FEWEST_EVALUATIONS_PER_STEP[cfg.integrator]
    return fewest_steps(cfg) * per_step


def norm_rank(cfg) -> int | None:
    """The rank (1-based, from the smallest) of the per-particle error that cfg's percentile
    error_norm holds at tol, the order statistic the step loops select (layout.norm_code);
    None for the other norms and for the fixed-step schemes."""
    if cfg.integrator not in TICKED or cfg.error_norm not in PERCENTILES:
        return None
    return norm_code(cfg.error_norm, cfg.N) - NORM_PERCENTILE + 1


def _ordinal(n: int) -> str:
    """1st, 2nd, 3rd, 4th, 11th, 12th, 13th, 21st, ..."""
    tail = "th" if n % 100 in (11, 12, 13) else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{tail}"


def norm_text(cfg) -> str | None:
    """What cfg's percentile error_norm means at its N, e.g. 'p99 at N = 512: the 507th
    smallest of the 512 per-particle errors'; None when norm_rank is."""
    rank = norm_rank(cfg)
    if rank is None:
        return None
    return (f"{cfg.error_norm} at N = {cfg.N}: the {_ordinal(rank)} smallest of the {cfg.N} "
            "per-particle errors")


def derived_values(cfg) -> dict:
    """{name: value} of QUANTITIES for cfg (a RunConfig), in their order: units and meanings
    in the table. integration_steps and force_evaluations of a controller's scheme are the
    fewest it can take (fewest_steps, fewest_evaluations); their counts are chosen in the
    run. norm_rank only with a percentile error_norm."""
    shape = cfg.shape_obj()
    area = total_area(shape, cfg.mixture, cfg.N)
    C = min(float(shape.C), 1.0)   # round-off: C = dI/I <= 1
    n_steps = cfg.n_steps
    snap = cfg.snapshot_steps
    values = {
        "L": box_length(area, cfg.phi),
        "min_L": min_box(shape, cfg.mixture),
        "area": shape.area,
        "mean_area": area / cfg.N,
        "C": C,
        "convexity": shape.convexity,
        "counts": [int(c) for c in species_counts(cfg.N, cfg.mixture)],
        "integration_steps": fewest_steps(cfg),
        "force_evaluations": fewest_evaluations(cfg),
        "n_samples": max(0, n_steps - cfg.transient_steps) // cfg.sample_steps,
        "n_snapshots": n_steps // snap if snap else 0,
        "isolated_rotation": float(shapes.isolated_rotation(C)),
        "isolated_S2": float(shapes.isolated_order(C)),
        "dt_max": stability_bound(shape, cfg.mixture, cfg.integrator, cfg.rkc_damping),
        "strain_step_max": strain_step_bound(shape, cfg.mixture, cfg.skin),
        "min_N": min_particles(shape, cfg.mixture, cfg.phi),
        "norm_rank": norm_rank(cfg),
        "memory_MiB": memory_estimate(cfg.N, shape.n_arms, cfg.integrator) / 2**20,
    }
    if values["norm_rank"] is None:
        del values["norm_rank"]
    return values


def _text(value) -> str:
    if value is None:
        return "unknown"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return "[" + ", ".join(map(str, value)) + "]"
    return str(value)


def derived_rows(cfg):
    """(name, value text, unit, meaning) of each quantity for cfg, as validate prints them:
    a controller's integration_steps and force_evaluations as '>= N' (the fewest), an
    unknown value 'unknown'."""
    rows = []
    for name, value in derived_values(cfg).items():
        text = _text(value)
        if name in FLOORS and cfg.integrator in TICKED:
            text = ">= " + text
        what = meaning(name, cfg.integrator)
        if name == "norm_rank":
            what = f"{norm_text(cfg)}; {what}"
        rows.append((name, text, _BY_NAME[name].unit, what))
    return rows
