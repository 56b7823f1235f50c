"""run configuration: the YAML file of `sheargear run`, checked once into a frozen RunConfig.

docs/config.md is the reference of every key (type, range, default, unit), generated from
the table of schema.py. `load_config` is the only boundary: it checks every key once, in the
table's order, and raises ConfigError, one line ``<key> = <value repr>: <what is allowed>``
with the dotted key (``shape.beta``, ``mixture[1].fraction``; ``<file>``, ``<top level>``).
A RunConfig built directly (not through load_config) is not checked.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields
from fractions import Fraction
from functools import lru_cache
from pathlib import Path

import yaml

from sheargear.model import shapes
from sheargear.model.limits import physical_memory
from sheargear.model.shapes import Shape
from sheargear.model.system import DEFAULT_MIXTURE, System

from . import clock
from .checks import TOP_LEVEL, check_top_level, resolve
from .clock import STEP_LIMIT, STEP_TOL, clock_quantum
from .derived import derived_values
from .errors import ConfigError
from .schema import (
    DEFAULT_CHECKPOINT_MINUTES,
    DEFAULT_DT,
    DEFAULT_INTEGRATOR,
    DEFAULT_OUTPUT,
    DEFAULT_SEED,
    FRACTION_TOL,
    KEYS,
    SEED_LIMIT,
    TOP_KEYS,
    Context,
)
from .yamlfile import Loader, parse_set_option, read_yaml, set_dotted, split_key

__all__ = [
    "DEFAULT_CHECKPOINT_MINUTES",
    "DEFAULT_DT",
    "DEFAULT_INTEGRATOR",
    "DEFAULT_OUTPUT",
    "DEFAULT_SEED",
    "FRACTION_TOL",
    "SEED_LIMIT",
    "STEP_LIMIT",
    "STEP_TOL",
    "TOP_KEYS",
    "ConfigError",
    "Loader",
    "RunConfig",
    "clock_quantum",
    "load_config",
    "load_raw",
    "parse_set_option",
    "read_yaml",
    "split_key",
]


@lru_cache(maxsize=64)
def _shape_from_items(items: tuple) -> Shape:
    params = dict(items)
    return shapes.build_shape(params.pop("name"), **params)


def _plain(value):
    """Tuples -> lists, read-only mappings -> dicts, recursively: YAML-able."""
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


@dataclass(frozen=True, kw_only=True)
class RunConfig:
    """A checked run configuration (make it with load_config; docs/config.md has every key).

    Attributes (units in brackets; [clock] is strain, or time [t0] when gamma_dot = 0):
        shape: read-only mapping, normalised with defaults, e.g. {"name": "cross",
            "alpha": 4.0, "beta": 0.5}; custom arms as a tuple of 4-tuples.
        mixture: tuple of system.Species(D [D], fraction).
        N: particles. phi: packing fraction, Eq. (15). gamma_dot: [1/t0], >= 0.
        strain: total strain (None when gamma_dot = 0). time: total time [t0] (only when
            gamma_dot = 0, else None).
        dt: [t0]. integrator: a key of INTEGRATORS. rkc_damping: the RKC2 damping eps (rkc
            only; None: layout.RKC_DAMPING). stability: "bound" or "measured" (adaptive
            only; None: layout.DEFAULT_STABILITY).
        transient, sample_interval: [clock]. snapshot_interval: [clock] or None (none).
        snapshot_fields: tuple of schema.SNAPSHOT_FIELDS stored with each snapshot.
        seed: placement seed. output: HDF5 path. threads: 0 = all cores.
        skin: neighbour-list skin [D] or None (engine default).
        checkpoint_strain: [clock] between checkpoints (inf: never by clock).
        checkpoint_minutes: wall minutes between checkpoints (inf: never by wall time).
    """

    shape: Mapping
    mixture: tuple = DEFAULT_MIXTURE
    N: int
    phi: float
    gamma_dot: float
    strain: float | None = None
    time: float | None = None
    dt: float = DEFAULT_DT
    integrator: str = DEFAULT_INTEGRATOR
    rkc_damping: float | None = None
    stability: str | None = None
    transient: float
    sample_interval: float
    snapshot_interval: float | None
    snapshot_fields: tuple = ()
    seed: int = DEFAULT_SEED
    output: str = DEFAULT_OUTPUT
    threads: int = 0
    skin: float | None = None
    tol: float | None = None
    error_norm: str | None = None
    pair_kernel: str | None = None
    checkpoint_strain: float = 1.0
    checkpoint_minutes: float = DEFAULT_CHECKPOINT_MINUTES

    def __hash__(self):
        return hash(tuple(tuple(self.shape.items()) if f.name == "shape"
                          else getattr(self, f.name) for f in fields(self)))

    # -- the objects the engine needs ---------------------------------------------------
    def shape_obj(self) -> Shape:
        """The shapes.Shape (built once per distinct shape, then cached)."""
        return _shape_from_items(tuple(self.shape.items()))

    def system(self) -> System:
        """The system.System of N particles at phi."""
        return System(self.shape_obj(), self.mixture, self.N, self.phi)

    # -- the clock ------------------------------------------------------------------------
    @property
    def clock(self) -> str:
        """"strain" when shearing, "time" for a pure relaxation (gamma_dot = 0)."""
        return "strain" if self.gamma_dot > 0.0 else "time"

    @property
    def total(self) -> float:
        """Run length [clock]: strain, or time [t0] when gamma_dot = 0."""
        return self.strain if self.gamma_dot > 0.0 else self.time

    @property
    def quantum(self) -> Fraction:
        """Clock advance of one tick, exactly (clock_quantum): gamma_dot*dt (dt when
        gamma_dot = 0) for the fixed-step schemes, a decimal 10^-p for the adaptive one."""
        return clock_quantum(self.gamma_dot, self.dt, self.integrator)

    @property
    def per_step(self) -> float:
        """Clock advance of one tick (a step of the fixed-step schemes) [clock]."""
        return float(self.quantum)

    @property
    def tick(self) -> float:
        """Time of one tick [t0]: dt for the fixed-step schemes, the adaptive clock's quantum
        over gamma_dot (or the quantum itself when gamma_dot = 0)."""
        return clock.tick_time(self.quantum, self.gamma_dot, self.dt, self.integrator)

    def steps(self, amount: float) -> int:
        """Whole ticks nearest to `amount` [clock] (how every interval becomes a period),
        from its decimal value (exact: 0.01 / 2e-6 is 5000)."""
        return clock.whole_ticks(amount, self.quantum)

    def clock_at(self, step: int) -> float:
        """The clock [strain, or time] at tick `step`, from its exact decimal value (tick 5000
        of 2e-6 is 0.01, not 0.010000000000000002)."""
        return clock.clock_at(step, self.quantum)

    @property
    def n_steps(self) -> int:
        """ceil(total / tick), from the decimal values; a ratio within a relative STEP_TOL of
        an integer is that integer (a total computed in floating point, 10 * 0.01 * dt, misses
        the multiple of the tick it was meant as by an ulp)."""
        return clock.tick_count(self.total, self.quantum)

    @property
    def transient_steps(self) -> int:
        return self.steps(self.transient)

    @property
    def sample_steps(self) -> int:
        """Steps between samples (>= 1)."""
        return max(1, self.steps(self.sample_interval))

    @property
    def snapshot_steps(self) -> int:
        """Steps between snapshots; 0 = no snapshots."""
        return 0 if self.snapshot_interval is None else max(1, self.steps(self.snapshot_interval))

    @property
    def checkpoint_steps(self) -> int:
        """Steps between clock-triggered checkpoints; 0 = never (checkpoint.strain = inf).

        checkpoint.strain has no upper bound: a period of 2^63 steps or more (1e308 strain
        is not even a finite number of steps) is STEP_LIMIT, longer than any run."""
        if math.isinf(self.checkpoint_strain):
            return 0
        if not clock.fits_counter(self.checkpoint_strain / self.per_step):
            return STEP_LIMIT
        return max(1, self.steps(self.checkpoint_strain))

    # -- serialisation -------------------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain YAML-able dict (every key explicit) that load_config turns back into self."""
        d = {
            "shape": _plain(self.shape),
            "mixture": [{"D": s.D, "fraction": s.fraction} for s in self.mixture],
            "N": self.N,
            "phi": self.phi,
            "gamma_dot": self.gamma_dot,
        }
        if self.gamma_dot > 0.0:
            d["strain"] = self.strain
        else:
            d["time"] = self.time
        d.update({
            "dt": self.dt,
            "integrator": self.integrator,
            "transient": self.transient,
            "sample_interval": self.sample_interval,
            "snapshot_interval": self.snapshot_interval,
            "seed": self.seed,
            "output": self.output,
            "threads": self.threads,
            "skin": self.skin,
            "tol": self.tol,
            "error_norm": self.error_norm,
            "checkpoint": {"strain": self.checkpoint_strain, "minutes": self.checkpoint_minutes},
        })
        if self.pair_kernel is not None:
            # only when set: configs (and sweep point keys) written before the key existed
            # read back equal
            d["pair_kernel"] = self.pair_kernel
        if self.snapshot_fields:
            # only when set, as pair_kernel
            d["snapshot_fields"] = list(self.snapshot_fields)
        if self.rkc_damping is not None:
            # only when set, as pair_kernel
            d["rkc_damping"] = self.rkc_damping
        if self.stability is not None:
            # only when set, as pair_kernel
            d["stability"] = self.stability
        return d

    def to_yaml(self) -> str:
        """to_dict() as YAML (floats written by repr, so they read back bit for bit)."""
        return yaml.safe_dump(self.to_dict(), sort_keys=False, default_flow_style=None,
                              allow_unicode=True)

    def result_key(self) -> dict:
        """The keys that change the trajectory: to_dict() without output, threads and
        checkpoint (threads cannot change results: the kernels are thread-count
        deterministic). Compare a checkpoint's stored config with this before resuming."""
        d = self.to_dict()
        for key in ("output", "threads", "checkpoint"):
            d.pop(key)
        return d

    def with_overrides(self, overrides: Iterable = ()) -> RunConfig:
        """A checked copy with dotted overrides applied, as load_config(self, overrides)."""
        return load_config(self, overrides)

    # -- what `sheargear validate` prints -------------------------------------------------
    def derived(self) -> dict:
        """Quantities that follow from the config, without building or placing the system:
        {name: value} of derived.QUANTITIES, which gives each one's unit and meaning (L,
        min_L, area, mean_area, C, convexity, counts, integration_steps, force_evaluations,
        n_samples, n_snapshots, isolated_rotation, isolated_S2, dt_max, strain_step_max,
        min_N, memory_MiB)."""
        return derived_values(self)


def load_raw(source, overrides: Iterable = ()):
    """The config mapping that load_config checks: source read (a YAML path, a mapping or a
    RunConfig; the source is not modified) with the overrides applied (see load_config)."""
    if isinstance(source, RunConfig):
        raw = source.to_dict()
    elif isinstance(source, (str, Path)):
        raw = read_yaml(Path(source))
    elif isinstance(source, Mapping):
        raw = copy.deepcopy(dict(source))
    else:  # _validate says what the top level must be
        raw = source
    overrides = list(overrides)
    if overrides and not isinstance(raw, dict):
        raise ConfigError("<top level>", raw, TOP_LEVEL)
    for pair in overrides:
        try:
            key, value = pair
        except (TypeError, ValueError):
            raise ConfigError("--set", pair, "an override must be a (dotted_key, value) pair") \
                from None
        set_dotted(raw, key, copy.deepcopy(value))
    return raw


def load_config(source, overrides: Iterable = ()) -> RunConfig:
    """Read and check a run configuration: the one validation boundary.

    Args:
        source: path (str or Path) of a YAML file, a mapping, or a RunConfig (anything else
            is rejected as a top level that is not a mapping).
        overrides: iterable of (dotted_key, value) pairs, e.g. ("shape.beta", 0.25),
            ("mixture", [{"D": 1.0, "fraction": 1.0}]) or ("mixture[1].D", 1.4); values
            already parsed (parse_set_option does it for --set). Applied in order before
            validation, creating missing mappings; the source is not modified.
    Returns:
        RunConfig with every default filled in.
    Raises:
        ConfigError naming the dotted key, the value and what is allowed.
    """
    return _validate(load_raw(source, overrides))


def _validate(raw) -> RunConfig:
    """raw mapping -> RunConfig: every key of schema.KEYS in turn, checked or defaulted,
    then the rules between keys that the schema names after it."""
    check_top_level(raw)
    # this machine's memory, read here at the boundary: the rules get it in the Context
    ctx = Context(memory=physical_memory())
    for key in KEYS:
        ctx.values[key.name] = resolve(key, raw, ctx)
        for rule in key.rules:
            rule(raw, ctx)
    return RunConfig(**{key.field: ctx[key.name] for key in KEYS if key.field})
