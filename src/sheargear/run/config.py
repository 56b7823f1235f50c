"""run configuration: the YAML file of `sheargear run`, checked once into a frozen RunConfig.

Config reference
----------------
Units: D = 1 (the width of the smallest particle of the mixture is D_min, usually 1), k_e = 1,
t0 = D² k_d / k_e = 1 (Marschall & Teitel, Sec. 3). The run's *clock* is the strain γ = γ̇ t
when shearing, or the time t [t0] for a pure relaxation (γ̇ = 0); every key marked [clock]
below is measured in it.

    shape: {name: cross, alpha: 4.0, beta: 0.5}   # required; see "shapes" below
    mixture:                                      # optional; default [{D: 1.0, fraction: 1.0}]
      - {D: 1.0, fraction: 0.5}                   #   D [D] > 0, fraction in (0, 1], sum = 1
      - {D: 1.4, fraction: 0.5}
    N: 512                  # required; particles, integer >= 1, whose arrays fit in this
                            # machine's memory (memory_estimate)
    phi: 0.72               # required; packing fraction Eq. (15), in (0, 1)
    gamma_dot: 1.0e-4       # required; strain rate [1/t0], >= 0 (0 = pure relaxation)
    strain: 100.0           # total strain gamma_max; required iff gamma_dot > 0
    time: 1000.0            # total time [t0]; required iff gamma_dot = 0, forbidden otherwise
    integrator: adaptive    # one of INTEGRATORS (euler, heun, adaptive, rkc); default
                            # adaptive (embedded Heun-Euler; README "Performance" has the
                            # evidence); heun with dt 0.02 is the paper's scheme; rkc a
                            # stabilised Runge-Kutta-Chebyshev scheme with error control
    dt: null                # step [t0], in (0, stability_bound], and gamma_dot*dt at most
                            # strain_step_bound (0.04 for crosses); for adaptive and rkc the
                            # largest step; null = 0.02 (heun, euler), or their stability
                            # bound, lowered to strain_step_bound / gamma_dot if above it
    transient: 10.0         # [clock] discarded before sampling, in [0, total); default 10 %
    sample_interval: 0.01   # [clock] between samples, one step .. total; default below
    snapshot_interval: 1.0  # [clock] between configuration snapshots; null or 0 = none
    seed: 1                 # initial-placement seed, integer in [0, 2^63); default 1
    output: run.h5          # HDF5 output path, non-empty; default run.h5
    threads: 0              # numba threads, integer >= 0; 0 = all cores; default 0
    skin: null              # neighbour-list skin [D] > 0; null = engine default
    tol: null               # adaptive, rkc: local error per step [D] > 0; null = 0.03
    error_norm: max         # adaptive, rkc: the norm over particles held at tol, max or rms;
                            # default max
    pair_kernel: auto       # force kernel: auto (unbranched from N = 4096 on), branched or
                            # unbranched; results agree to round-off; default auto
    checkpoint: {strain: 1.0, minutes: 10.0}   # every this much [clock] and wall minutes;
                                               # both > 0, .inf disables that trigger

Shapes (parameters and defaults as in shapes.build_shape; every arm has width 1 before the
mixture scales it by D): ``{name: disk}``; ``{name: rod, alpha: 4.0}`` (α ≥ 0);
``{name: cross, alpha: 4.0, beta: 0.5}`` (α > 0, β in (0, 1], required);
``{name: staple, alpha: 4.0}`` (α > 0); ``{name: custom, arms: [[x0, y0, x1, y1], ...]}``
(spine end points [D], at least one arm, none duplicated, lying on another's spine or
overlapping another along one line: such arms are one arm whose contacts would count twice).

Defaults that depend on other keys (total = strain, or time when γ̇ = 0; one step = γ̇ dt, or
dt when γ̇ = 0; each is raised to one step if it would be shorter):

    transient          total / 10
    sample_interval    min(0.01, total / 100) when shearing; total / 1000 when relaxing
    snapshot_interval  total / 100
    checkpoint.strain  1.0 when shearing; total / 10 when relaxing

The clock counts whole ticks. For euler and heun a tick is a step, γ̇ dt of strain; for the
adaptive scheme it is 10^-p of strain (of time when γ̇ = 0), the largest such decimal quantum
that is at most a 4096th of the largest step (for rkc a 2^20th: `layout.TICKED`;
`RunConfig.per_step`): any interval written with
at most p decimals is a whole number of ticks, so samples and snapshots land exactly on the
strains asked for. Intervals are converted to whole ticks by rounding to the nearest one
(`RunConfig.steps`) and the run has n_steps = ceil(total / one tick) ticks, both computed with
the decimal values of the keys (exact rational arithmetic: 100 / (1e-4 × 0.02) is 5e7, not
49999999.99999999); the clock values stored with samples and snapshots are those decimals
(`RunConfig.clock_at`). The run has at most 2^63 - 1 ticks (the clock is an int64).

Validation
----------
`load_config` is the only boundary: it checks every key once and raises ConfigError, whose
message is one line ``<key> = <value repr>: <what is allowed>`` with the dotted key of the
offending entry (``shape.beta``, ``mixture[1].fraction``, ``checkpoint.minutes``; ``<file>``
for a file that is missing or not YAML, ``<top level>`` when the document is not a mapping).
The value is shown as a repr of at most 160 characters, built no further than that
(shapes.short_repr): a YAML alias bomb costs nothing to report.
Unknown keys at any level get the closest valid key as a suggestion. A RunConfig built
directly (not through load_config) is not checked.

Besides YAML 1.1, the loader reads ``1e-4`` as a number (YAML 1.2; PyYAML alone reads it as
text) and refuses duplicate keys (PyYAML alone keeps the last one silently).

Four checks are physics and machine rather than syntax: the box must be larger than twice
the extent of the largest particle of the mixture (L > 4 R_max, as in
simulation.min_box_length; the error gives the smallest N that works at this φ); dt must be
below the explicit integrator's stability bound for the stiffest contact (`stability_bound`);
the strain per step γ̇ dt must be below `strain_step_bound` (the accuracy of the isolated
rotation, Eq. (21), and the neighbour-list skin); and the run's arrays (`memory_estimate`)
must fit in this machine's physical memory (the error gives the largest N that fits; a
config checked here may still be refused on a machine with less memory). Whether φ can be
reached by random placement is found out by the placement itself (initial.PlacementError).
"""

from __future__ import annotations

import copy
import difflib
import math
from fractions import Fraction
import numbers
import re
from dataclasses import dataclass, fields
from functools import lru_cache
from pathlib import Path
from types import MappingProxyType
from typing import Iterable, Mapping

import yaml

from sheargear.kernels.layout import INTEGRATORS, NORMS, PAIR_KERNELS, TICKED
from sheargear.model import shapes
from sheargear.model.limits import (bytes_text, box_fits, memory_estimate, min_box,
                                    min_particles, physical_memory, stability_bound,
                                    strain_step_bound, total_area)
from sheargear.model.shapes import MISSING, Shape, ShapeError, short_repr
from sheargear.model.system import DEFAULT_MIXTURE, Species, System, box_length, species_counts

__all__ = [
    "ConfigError", "RunConfig", "load_config", "parse_set_option", "TOP_KEYS", "Loader",
    "read_yaml", "split_key", "clock_quantum",
]

TOP_KEYS = ("shape", "mixture", "N", "phi", "gamma_dot", "strain", "time", "dt", "integrator",
            "transient", "sample_interval", "snapshot_interval", "seed", "output", "threads",
            "skin", "tol", "error_norm", "pair_kernel", "checkpoint")
_REQUIRED = ("shape", "N", "phi", "gamma_dot")  # plus strain or time, decided by gamma_dot
_MIXTURE_KEYS = ("D", "fraction")
_CHECKPOINT_KEYS = ("strain", "minutes")

DEFAULT_DT = 0.02           # [t0], the paper's Heun step (Sec. 3); heun and euler default
# The recommended scheme (benchmarks/speed_vs_error.py): adaptive, dt_max = the stability bound.
DEFAULT_INTEGRATOR = "adaptive"
DEFAULT_SEED = 1
DEFAULT_OUTPUT = "run.h5"
DEFAULT_CHECKPOINT_MINUTES = 10.0

# Fractions of a mixture must sum to 1 within this.
FRACTION_TOL = 1e-9
# Relative tolerance when a clock amount is compared with, or divided into, whole steps:
# gamma_dot*dt is not exact in binary, so strain/(gamma_dot*dt) misses integers by ulps.
STEP_TOL = 1e-9
# Seeds must fit a signed 64-bit integer (stored as an HDF5 attribute beside the data).
SEED_LIMIT = 2**63
# Largest n_steps: the step counter is an int64 in the kernels and in the HDF5 file.
STEP_LIMIT = 2**63 - 1
# The run that n_steps errors measure a config against to name the key that makes it too
# long: the paper's (Sec. 3), 100 units of the clock at gamma_dot = 1e-5 with the default dt.
PAPER_TOTAL = 100.0
PAPER_GAMMA_DOT = 1e-5



# ----------------------------------------------------------------------------------------------
# The error
# ----------------------------------------------------------------------------------------------

class ConfigError(ValueError):
    """A config entry that is not allowed.

    Attributes: ``key`` (dotted path such as ``"shape.beta"``, ``"mixture[1].fraction"``, or
    ``"<file>"``, ``"<top level>"``, ``"--set"``), ``value`` (what was given; shapes.MISSING
    when absent) and ``allowed`` (a phrase saying what is allowed). ``str()`` is one line:
    ``phi = -0.1: must be a number in (0, 1)``.
    """

    def __init__(self, key: str, value, allowed: str):
        self.key = str(key)
        self.value = value
        self.allowed = " ".join(str(allowed).split())
        # short_repr: at most a few hundred characters of the value are ever built
        super().__init__(f"{self.key} = {short_repr(value)}: {self.allowed}")


# ----------------------------------------------------------------------------------------------
# YAML
# ----------------------------------------------------------------------------------------------

class Loader(yaml.SafeLoader):
    """SafeLoader that reads 1e-4 and 1.5e3 as floats (YAML 1.2) and refuses duplicate keys."""


Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^(?:[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+"
               r"|[-+]?\.[0-9_]+[eE][-+]?[0-9]+)$"),
    list("-+0123456789."),
)


def _construct_mapping(loader, node):
    seen = set()
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=True)
        try:
            duplicate = key in seen
            seen.add(key)
        except TypeError:  # an unhashable key: construct_mapping reports it
            continue
        if duplicate:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark)
    return loader.construct_mapping(node, deep=True)


Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _yaml_problem(err: yaml.YAMLError) -> str:
    """One phrase from a yaml error, with the 1-based line and column of its mark."""
    mark = getattr(err, "problem_mark", None)
    problem = getattr(err, "problem", None) or str(err)
    context = getattr(err, "context", None)
    text = f"{context}: {problem}" if context else problem
    if mark is not None:
        text += f" (line {mark.line + 1}, column {mark.column + 1})"
    return text


def read_yaml(path: Path):
    """The YAML document at path, read with Loader (run configs and sweep files alike); a
    ConfigError naming <file> if it cannot be read or parsed."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError("<file>", str(path), "no such file") from None
    except IsADirectoryError:
        raise ConfigError("<file>", str(path), "is a directory, not a YAML file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError("<file>", str(path), f"cannot be read ({err})") from None
    try:
        return yaml.load(text, Loader=Loader)
    except yaml.YAMLError as err:
        raise ConfigError("<file>", str(path),
                          "is not valid YAML: " + _yaml_problem(err)) from None


# ----------------------------------------------------------------------------------------------
# Dotted keys: "shape.beta", "checkpoint.minutes", "mixture[1].D"
# ----------------------------------------------------------------------------------------------

_NAME = r"[A-Za-z_][A-Za-z0-9_]*"
_DOTTED = re.compile(rf"^{_NAME}(?:\[\d+\])*(?:\.{_NAME}(?:\[\d+\])*)*$")
_DOTTED_HELP = "must be a dotted key such as shape.beta, checkpoint.minutes or mixture[1].D"


def split_key(dotted: str) -> list:
    """'mixture[1].D' -> ['mixture', 1, 'D']; None if malformed."""
    if not isinstance(dotted, str) or not _DOTTED.match(dotted):
        return None
    path = []
    for part in dotted.split("."):
        name, *indices = part.split("[")
        path.append(name)
        path.extend(int(i.rstrip("]")) for i in indices)
    return path


def _set_dotted(raw: dict, dotted: str, value) -> None:
    """Set raw[path] = value in place, creating missing mappings on the way."""
    path = split_key(dotted)
    if path is None:
        raise ConfigError(dotted, value, _DOTTED_HELP)
    node = raw
    where = "the config"
    for depth, part in enumerate(path):
        last = depth == len(path) - 1
        if isinstance(part, int):
            if not isinstance(node, list):
                raise ConfigError(dotted, value, f"{where} is not a list, so it has no [{part}]")
            if part >= len(node):
                raise ConfigError(dotted, value,
                                  f"{where} has {len(node)} entries, so no [{part}]")
        else:
            if not isinstance(node, dict):
                raise ConfigError(dotted, value, f"{where} is not a mapping, so it has no "
                                                 f"key {part!r}")
            if not last and node.get(part) is None:
                node[part] = [] if isinstance(path[depth + 1], int) else {}
        if last:
            node[part] = value
        else:
            node = node[part]
            where = _join(path[: depth + 1])


def _join(path) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out


def parse_set_option(text: str):
    """``--set KEY=VALUE`` -> (KEY, VALUE): VALUE read as YAML, so types come out right.

    "shape.beta=0.25" -> ("shape.beta", 0.25); "mixture=[{D: 1}]" -> ("mixture", [{"D": 1}]);
    "skin=" -> ("skin", None). A malformed option raises ConfigError with key "--set".
    """
    if not isinstance(text, str) or "=" not in text:
        raise ConfigError("--set", text, "must be KEY=VALUE, e.g. shape.beta=0.25")
    key, _, value_text = text.partition("=")
    key = key.strip()
    if split_key(key) is None:
        raise ConfigError("--set", text, "KEY " + _DOTTED_HELP)
    try:
        value = yaml.load(value_text, Loader=Loader)
    except yaml.YAMLError as err:
        raise ConfigError("--set", text, "VALUE is not valid YAML: " + _yaml_problem(err)) \
            from None
    return key, value


# ----------------------------------------------------------------------------------------------
# Scalar checks
# ----------------------------------------------------------------------------------------------

def _real(key, value, what, allow_inf=False) -> float:
    """A float from a real number (not bool, not NaN; ±inf only if allow_inf), else error."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(key, value, f"must be {what}")
    x = float(value)
    if math.isnan(x) or (math.isinf(x) and not allow_inf):
        raise ConfigError(key, value, f"must be {what}")
    return x


def _integer(key, value, what) -> int:
    """An int from an integer (512.0 counts as 512; bool and 3.5 do not), else error."""
    if isinstance(value, bool):
        raise ConfigError(key, value, f"must be {what}")
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real) and math.isfinite(value) and float(value).is_integer():
        return int(value)
    raise ConfigError(key, value, f"must be {what}")


def _check_keys(mapping: Mapping, allowed, prefix: str, what: str) -> None:
    """Unknown keys -> ConfigError naming the closest allowed key."""
    for k, v in mapping.items():
        if k in allowed:
            continue
        close = difflib.get_close_matches(str(k), list(allowed), n=1, cutoff=0.6)
        if not close:  # 'Phi', 'GAMMA_DOT'
            lower = {a.lower(): a for a in allowed}
            close = [lower[str(k).lower()]] if str(k).lower() in lower else []
        hint = f"did you mean {close[0]!r}?" if close else "allowed: " + ", ".join(allowed)
        raise ConfigError(f"{prefix}{k}", v, f"is not a key of {what}; {hint}")


def _missing(key, what):
    return ConfigError(key, MISSING, f"is required: {what}")


# ----------------------------------------------------------------------------------------------
# Section checks
# ----------------------------------------------------------------------------------------------

@lru_cache(maxsize=64)
def _shape_from_items(items: tuple) -> Shape:
    params = dict(items)
    return shapes.build_shape(params.pop("name"), **params)


def _check_shape(raw):
    """(normalised read-only mapping, Shape) from the `shape` entry."""
    example = "a mapping such as {name: cross, alpha: 4.0, beta: 0.5}"
    if not isinstance(raw, Mapping):
        raise ConfigError("shape", raw, f"must be {example}")
    names = ", ".join(shapes.SHAPE_NAMES)
    if "name" not in raw:
        raise _missing("shape.name", f"one of {names}")
    name = raw["name"]
    if not isinstance(name, str) or name not in shapes.SHAPE_NAMES:
        close = (difflib.get_close_matches(name, shapes.SHAPE_NAMES, n=1)
                 if isinstance(name, str) else [])
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigError("shape.name", name, f"must be one of {names}{hint}")
    # The parameter table that build_shape checks against, so the two cannot drift apart.
    signature = shapes.SIGNATURES[name]
    _check_keys(raw, ("name", *signature), "shape.", f"a {name} shape")
    params = {k: v for k, v in raw.items() if k != "name"}
    try:
        shape = shapes.build_shape(name, **params)  # its arm geometry is cached by shapes
    except ShapeError as err:
        raise ConfigError(f"shape.{err.key}", err.value, err.allowed) from None
    normal = MappingProxyType({"name": name, **shape.params})
    return normal, shape


def _check_mixture(raw) -> tuple:
    if raw is None:
        return DEFAULT_MIXTURE
    example = "a non-empty list of {D: ..., fraction: ...} mappings"
    if not isinstance(raw, (list, tuple)) or len(raw) == 0:
        raise ConfigError("mixture", raw, f"must be {example}")
    species = []
    for i, entry in enumerate(raw):
        key = f"mixture[{i}]"
        if not isinstance(entry, Mapping):
            raise ConfigError(key, entry, "must be a mapping {D: ..., fraction: ...}")
        _check_keys(entry, _MIXTURE_KEYS, f"{key}.", "a mixture entry")
        if "D" not in entry:
            raise _missing(f"{key}.D", "the width D [D] of this species, a number > 0")
        D = _real(f"{key}.D", entry["D"], "a number > 0 (the width [D])")
        if not D > 0.0:
            raise ConfigError(f"{key}.D", entry["D"], "must be a number > 0 (the width [D])")
        if "fraction" in entry:
            fraction = _real(f"{key}.fraction", entry["fraction"], "a number in (0, 1]")
        elif len(raw) == 1:
            fraction = 1.0
        else:
            raise _missing(f"{key}.fraction", "the number fraction of this species, in (0, 1]")
        if not 0.0 < fraction <= 1.0:
            raise ConfigError(f"{key}.fraction", entry["fraction"], "must be a number in (0, 1]")
        species.append(Species(D, fraction))
    total = math.fsum(s.fraction for s in species)
    if abs(total - 1.0) > FRACTION_TOL:
        raise ConfigError("mixture", [s.fraction for s in species],
                          f"the fractions must sum to 1 (within {FRACTION_TOL:g}); "
                          f"they sum to {total:.12g}")
    return tuple(species)


def _decimal(x) -> Fraction:
    """The decimal a float was written as: its shortest round-tripping repr, exactly."""
    return Fraction(repr(float(x)))


def clock_quantum(gamma_dot: float, dt: float, integrator: str) -> Fraction:
    """The clock's tick [clock] as an exact rational: gamma_dot dt (dt when gamma_dot = 0) for
    fixed-step schemes; for the adaptive scheme (dt its largest step) the largest 10^-p, p an
    integer, that is at most gamma_dot dt / TICKS (dt / TICKS when gamma_dot = 0); TICKS is
    layout.TICKED's (the RKC scheme's clock is finer)."""
    largest = _decimal(gamma_dot) * _decimal(dt) if gamma_dot > 0.0 else _decimal(dt)
    if integrator not in TICKED:
        return largest
    bound = largest / TICKED[integrator]
    p = 0
    while Fraction(1, 10**p) > bound:
        p += 1
    return Fraction(1, 10**p)


def _check_interval(key, value, per_step, step_name, total, clock, extra=""):
    """A clock interval in [one step, total] (relative tolerance STEP_TOL)."""
    allowed = (f"must be a number between one step's {clock} ({step_name} = {per_step:.6g}) "
               f"and the total {clock} ({total:.6g}){extra}")
    x = _real(key, value, allowed)
    if x < per_step * (1.0 - STEP_TOL) or x > total * (1.0 + STEP_TOL):
        raise ConfigError(key, value, allowed)
    return x


def _validate(raw) -> "RunConfig":
    """The one boundary check: raw mapping (from YAML or Python) -> RunConfig."""
    if not isinstance(raw, Mapping):
        raise ConfigError("<top level>", raw,
                          "must be a mapping of keys such as shape, N, phi, gamma_dot, strain")
    _check_keys(raw, TOP_KEYS, "", "the config")
    for key, what in [("shape", "a mapping such as {name: cross, alpha: 4.0, beta: 0.5}"),
                      ("N", "the number of particles, an integer >= 1"),
                      ("phi", "the packing fraction, a number in (0, 1)"),
                      ("gamma_dot", "the strain rate [1/t0], a number >= 0")]:
        if key not in raw:
            raise _missing(key, what)

    shape_params, shape = _check_shape(raw["shape"])
    mixture = _check_mixture(raw.get("mixture"))

    N = _integer("N", raw["N"], "an integer >= 1")
    if N < 1:
        raise ConfigError("N", raw["N"], "must be an integer >= 1")
    _check_memory(raw["N"], N, shape.n_arms)
    phi = _real("phi", raw["phi"], "a number in (0, 1)")
    if not 0.0 < phi < 1.0:
        raise ConfigError("phi", raw["phi"], "must be a number in (0, 1)")
    gamma_dot = _real("gamma_dot", raw["gamma_dot"], "a number >= 0 [1/t0]")
    if gamma_dot < 0.0:
        raise ConfigError("gamma_dot", raw["gamma_dot"],
                          "must be a number >= 0 [1/t0] (0 = pure relaxation)")

    # The run length: strain when shearing, time when relaxing.
    shearing = gamma_dot > 0.0
    clock, length_key, other_key = ("strain", "strain", "time") if shearing else \
        ("time", "time", "strain")
    if other_key in raw:
        why = ("is only for gamma_dot = 0 (pure relaxation); a sheared run's length is "
               "`strain`" if shearing else
               "is meaningless for gamma_dot = 0; give the run length as `time` [t0] instead")
        raise ConfigError(other_key, raw[other_key], why)
    length_what = ("the total strain gamma_max, a number > 0" if shearing else
                   "the total time [t0] of a pure relaxation (gamma_dot = 0), a number > 0")
    if length_key not in raw:
        raise _missing(length_key, length_what)
    total = _real(length_key, raw[length_key], "a number > 0")
    if not total > 0.0:
        raise ConfigError(length_key, raw[length_key], "must be a number > 0")

    integrator = raw.get("integrator", DEFAULT_INTEGRATOR)
    if not isinstance(integrator, str) or integrator not in INTEGRATORS:
        raise ConfigError("integrator", integrator,
                          "must be one of " + ", ".join(map(repr, INTEGRATORS)))
    skin = raw.get("skin")   # before dt: the strain per step is bounded by the skin
    if skin is not None:
        skin = _real("skin", skin, "a number > 0 [D], or null for the engine default")
        if not skin > 0.0:
            raise ConfigError("skin", raw["skin"],
                              "must be a number > 0 [D], or null for the engine default")

    dt_max = stability_bound(shape, mixture, integrator)
    strain_max = strain_step_bound(shape, mixture, skin)
    dt_raw = raw.get("dt")
    if dt_raw is None and integrator in TICKED:
        dt = min(dt_max, strain_max / gamma_dot) if shearing else dt_max
    elif dt_raw is None:
        dt = DEFAULT_DT
    else:
        dt = _real("dt", dt_raw, "a number > 0 [t0], or null for the default")
    if not dt > 0.0:
        raise ConfigError("dt", dt_raw, "must be a number > 0 [t0]")
    if dt > dt_max:
        raise ConfigError("dt", dt if dt_raw is None else dt_raw,
                          f"must be <= {dt_max:.4g} [t0], the {integrator} stability bound "
                          f"for this shape and mixture (limits.stability_bound)")
    if gamma_dot * dt > strain_max * (1.0 + STEP_TOL):
        raise ConfigError("dt", dt if dt_raw is None else dt_raw,
                          f"with gamma_dot = {gamma_dot:g} gives a strain per step "
                          f"gamma_dot*dt = {gamma_dot * dt:.4g}, more than the {strain_max:.4g} "
                          f"allowed for this shape, mixture and skin (limits.strain_step_bound: "
                          f"the accuracy of the rotation and the neighbour-list skin); use "
                          f"dt <= {strain_max / gamma_dot:.4g} or a lower gamma_dot")

    if not box_fits(shape, mixture, N, phi):
        L = box_length(total_area(shape, mixture, N), phi)
        raise ConfigError("N", raw["N"],
                          f"gives a box L = {L:.4g} D, not larger than 4 R_max = "
                          f"{min_box(shape, mixture):.4g} D (twice the particle extent); "
                          f"use N >= {min_particles(shape, mixture, phi)} at phi = {phi:g}")

    # the adaptive scheme's clock counts decimal ticks below dt / TICKS (clock_quantum)
    per_step = float(clock_quantum(gamma_dot, dt, integrator))
    step_name = ("the adaptive tick" if integrator in TICKED else
                 "gamma_dot*dt" if shearing else "dt")
    _check_step_count(raw, length_key, total, per_step, gamma_dot, dt,
                      dt_max if integrator in TICKED else DEFAULT_DT,
                      integrator in TICKED)
    if "transient" in raw:
        transient = _real("transient", raw["transient"], f"a number in [0, {total:g})")
        if not 0.0 <= transient < total:
            raise ConfigError("transient", raw["transient"],
                              f"must be a number in [0, {total:g}), below the total {clock}")
    else:
        transient = 0.1 * total
    if "sample_interval" in raw:
        sample_interval = _check_interval("sample_interval", raw["sample_interval"], per_step,
                                          step_name, total, clock)
    else:
        sample_interval = max(per_step, min(0.01, total / 100) if shearing else total / 1000)
    if "snapshot_interval" in raw:
        snap = raw["snapshot_interval"]
        if snap is None or (not isinstance(snap, bool) and isinstance(snap, numbers.Real)
                            and snap == 0):
            snapshot_interval = None
        else:
            snapshot_interval = _check_interval("snapshot_interval", snap, per_step, step_name,
                                                total, clock, ", or null or 0 for none")
    else:
        snapshot_interval = max(per_step, total / 100)

    seed = _integer("seed", raw.get("seed", DEFAULT_SEED), "an integer in [0, 2^63)")
    if not 0 <= seed < SEED_LIMIT:
        raise ConfigError("seed", raw["seed"], "must be an integer in [0, 2^63)")
    output = raw.get("output", DEFAULT_OUTPUT)
    if not isinstance(output, str) or not output.strip():
        raise ConfigError("output", output, "must be a non-empty path string, e.g. run.h5")
    threads = _integer("threads", raw.get("threads", 0), "an integer >= 0 (0 = all cores)")
    if threads < 0:
        raise ConfigError("threads", raw["threads"], "must be an integer >= 0 (0 = all cores)")
    tol = raw.get("tol")
    if tol is not None:
        tol = _real("tol", tol, "a number > 0 [D] (adaptive local error tolerance), or null")
        if not tol > 0.0:
            raise ConfigError("tol", raw["tol"], "must be a number > 0 [D], or null for the "
                              "default")
        if integrator not in TICKED:
            raise ConfigError("tol", raw["tol"], "only applies to integrator: adaptive, rkc")
    error_norm = raw.get("error_norm")
    if error_norm is not None:
        if not isinstance(error_norm, str) or error_norm not in NORMS:
            raise ConfigError("error_norm", error_norm,
                              "must be one of " + ", ".join(map(repr, NORMS)) + ", or null")
        if integrator not in TICKED:
            raise ConfigError("error_norm", error_norm,
                              "only applies to integrator: adaptive, rkc")

    pair_kernel = raw.get("pair_kernel")
    if pair_kernel is not None and (not isinstance(pair_kernel, str)
                                    or pair_kernel not in PAIR_KERNELS):
        raise ConfigError("pair_kernel", pair_kernel,
                          "must be one of " + ", ".join(map(repr, PAIR_KERNELS)) + ", or null")
    if pair_kernel == "auto":
        pair_kernel = None   # the default, stored as null: files and sweep keys stay as before

    checkpoint = raw.get("checkpoint")
    if checkpoint is None:
        checkpoint = {}
    if not isinstance(checkpoint, Mapping):
        raise ConfigError("checkpoint", checkpoint,
                          "must be a mapping {strain: ..., minutes: ...}")
    _check_keys(checkpoint, _CHECKPOINT_KEYS, "checkpoint.", "checkpoint")
    if "strain" in checkpoint:
        what = f"a number > 0 [{clock}], or .inf for never"
        checkpoint_strain = _real("checkpoint.strain", checkpoint["strain"], what,
                                  allow_inf=True)
        if not checkpoint_strain > 0.0:
            raise ConfigError("checkpoint.strain", checkpoint["strain"], f"must be {what}")
    else:
        checkpoint_strain = 1.0 if shearing else max(per_step, total / 10)
    what = "a number > 0 [wall minutes], or .inf for never"
    checkpoint_minutes = _real("checkpoint.minutes",
                               checkpoint.get("minutes", DEFAULT_CHECKPOINT_MINUTES), what,
                               allow_inf=True)
    if not checkpoint_minutes > 0.0:
        raise ConfigError("checkpoint.minutes", checkpoint["minutes"], f"must be {what}")

    return RunConfig(
        shape=shape_params, mixture=mixture, N=N, phi=phi, gamma_dot=gamma_dot,
        strain=total if shearing else None, time=None if shearing else total,
        dt=dt, integrator=integrator, transient=transient, sample_interval=sample_interval,
        snapshot_interval=snapshot_interval, seed=seed, output=output, threads=threads,
        skin=skin, tol=tol, error_norm=error_norm, pair_kernel=pair_kernel,
        checkpoint_strain=checkpoint_strain,
        checkpoint_minutes=checkpoint_minutes,
    )


def _check_memory(value, N: int, n_arms: int) -> None:
    """ConfigError naming N when memory_estimate exceeds the physical memory."""
    memory = physical_memory()
    need = memory_estimate(N, n_arms)
    if memory is None or need <= memory:
        return
    # the estimate is linear in N up to rounding: step from the linear guess to the largest
    # N that fits (a few calls)
    slope = memory_estimate(1 << 20, n_arms) / (1 << 20)
    fits = int(memory // slope)
    while fits > 0 and memory_estimate(fits, n_arms) > memory:
        fits -= 1
    while memory_estimate(fits + 1, n_arms) <= memory:
        fits += 1
    raise ConfigError("N", value,
                      f"needs an estimated {bytes_text(need)} for the simulation's arrays "
                      f"({slope:.0f} bytes per particle of {n_arms} arm"
                      f"{'s' if n_arms > 1 else ''}, limits.memory_estimate), more than this "
                      f"machine's {bytes_text(memory)} of memory; use N <= {fits}")


def _check_step_count(raw, length_key, total, per_step, gamma_dot, dt, default_dt, adaptive):
    """ConfigError unless n_steps = ceil(total / per_step) fits STEP_LIMIT.

    The error names the factor of total / per_step farthest from the paper's run
    (PAPER_TOTAL at PAPER_GAMMA_DOT with the integrator's default dt): the key that makes the
    run too long. per_step may have underflowed to 0 (gamma_dot = 1e-320)."""
    ratio = total / per_step if per_step > 0.0 else math.inf
    if ratio < 2.0**63:   # the largest float below 2^63 is 2^63 - 1024: its ceil fits
        return
    excess = {length_key: total / PAPER_TOTAL, "dt": default_dt / dt}
    if gamma_dot > 0.0:
        excess["gamma_dot"] = PAPER_GAMMA_DOT / gamma_dot
    key = max(excess, key=excess.get)
    value = raw[key] if raw.get(key) is not None else dt
    fix = {length_key: f"lower {length_key}", "dt": "raise dt",
           "gamma_dot": "raise gamma_dot"}[key]
    step = "the adaptive tick" if adaptive else "gamma_dot*dt" if gamma_dot > 0.0 else "dt"
    raise ConfigError(key, value,
                      f"gives n_steps = {length_key} / ({step}) = {total:.4g} / {per_step:.4g} "
                      f"= {ratio:.4g} steps, more than a 64-bit step counter holds "
                      f"(2^63 - 1 = {STEP_LIMIT:.4g}); {fix}")


# ----------------------------------------------------------------------------------------------
# The value
# ----------------------------------------------------------------------------------------------

def _plain(value):
    """Tuples -> lists, read-only mappings -> dicts, recursively: YAML-able."""
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


@dataclass(frozen=True, kw_only=True)
class RunConfig:
    """A checked run configuration (make it with load_config; see the module docstring).

    Attributes (units in brackets; [clock] is strain, or time [t0] when gamma_dot = 0):
        shape: read-only mapping, normalised with defaults, e.g. {"name": "cross",
            "alpha": 4.0, "beta": 0.5}; custom arms as a tuple of 4-tuples.
        mixture: tuple of system.Species(D [D], fraction).
        N: particles. phi: packing fraction, Eq. (15). gamma_dot: [1/t0], >= 0.
        strain: total strain (None when gamma_dot = 0). time: total time [t0] (only when
            gamma_dot = 0, else None).
        dt: [t0]. integrator: a key of INTEGRATORS.
        transient, sample_interval: [clock]. snapshot_interval: [clock] or None (none).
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
    transient: float
    sample_interval: float
    snapshot_interval: float | None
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
        if self.integrator not in TICKED:
            return self.dt
        q = self.quantum
        return float(q / _decimal(self.gamma_dot)) if self.gamma_dot > 0.0 else float(q)

    def steps(self, amount: float) -> int:
        """Whole ticks nearest to `amount` [clock] (how every interval becomes a period),
        from its decimal value (exact: 0.01 / 2e-6 is 5000)."""
        return round(_decimal(amount) / self.quantum)

    def clock_at(self, step: int) -> float:
        """The clock [strain, or time] at tick `step`, from its exact decimal value (tick 5000
        of 2e-6 is 0.01, not 0.010000000000000002)."""
        return float(step * self.quantum)

    @property
    def n_steps(self) -> int:
        """ceil(total / tick), from the decimal values; a ratio within a relative STEP_TOL of
        an integer is that integer (a total computed in floating point, 10 * 0.01 * dt, misses
        the multiple of the tick it was meant as by an ulp)."""
        ratio = _decimal(self.total) / self.quantum
        nearest = round(ratio)
        if abs(ratio - nearest) <= STEP_TOL * max(1, nearest):
            return max(1, nearest)
        return max(1, math.ceil(ratio))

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
        if not self.checkpoint_strain / self.per_step < 2.0**63:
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

    def with_overrides(self, overrides: Iterable = ()) -> "RunConfig":
        """A checked copy with dotted overrides applied, as load_config(self, overrides)."""
        return load_config(self, overrides)

    # -- what `sheargear validate` prints -------------------------------------------------
    def derived(self) -> dict:
        """Quantities that follow from the config, without building or placing the system.

        L [D] (Eq. 15), min_L = 4 R_max [D], area 𝒜 and mean_area ⟨𝒜_i⟩ [D²], C = ΔI/I,
        convexity 𝒜/𝒜_env, counts per species, n_steps, particle_steps = N n_steps,
        n_samples (one every sample_steps steps after transient_steps), n_snapshots (over
        the whole run), isolated_rotation -⟨θ̇⟩/γ̇ (Eq. 21), isolated_S2 (Eq. 22),
        dt_max (stability_bound), strain_step_max (strain_step_bound), min_N (min_particles
        at this phi) and memory_MiB, the run's arrays in MiB (memory_estimate).
        """
        shape = self.shape_obj()
        area = total_area(shape, self.mixture, self.N)
        C = min(float(shape.C), 1.0)
        n_steps = self.n_steps
        snap = self.snapshot_steps
        return {
            "L": box_length(area, self.phi),
            "min_L": min_box(shape, self.mixture),
            "area": shape.area,
            "mean_area": area / self.N,
            "C": C,
            "convexity": shape.convexity,
            "counts": [int(c) for c in species_counts(self.N, self.mixture)],
            "n_steps": n_steps,
            "particle_steps": self.N * n_steps,
            "n_samples": max(0, n_steps - self.transient_steps) // self.sample_steps,
            "n_snapshots": n_steps // snap if snap else 0,
            "isolated_rotation": float(shapes.isolated_rotation(C)),
            "isolated_S2": float(shapes.isolated_order(C)),
            "dt_max": stability_bound(shape, self.mixture, self.integrator),
            "strain_step_max": strain_step_bound(shape, self.mixture, self.skin),
            "min_N": min_particles(shape, self.mixture, self.phi),
            "memory_MiB": memory_estimate(self.N, shape.n_arms) / 2**20,
        }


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
        raise ConfigError("<top level>", raw,
                          "must be a mapping of keys such as shape, N, phi, gamma_dot, strain")
    for pair in overrides:
        try:
            key, value = pair
        except (TypeError, ValueError):
            raise ConfigError("--set", pair, "an override must be a (dotted_key, value) pair") \
                from None
        _set_dotted(raw, key, copy.deepcopy(value))
    return _validate(raw)
