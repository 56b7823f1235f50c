"""the run config's keys in one table: type, allowed values, default, unit, one-line doc.

Validation (config.load_config), the resolved values that `sheargear validate` prints and
the reference docs/config.md (``python -m sheargear.config.reference > docs/config.md``) all
read KEYS, in its order. Allowed integrators, norms and pair kernels are layout's own
collections, read when a config is checked: a new entry there needs no edit here. A rule
between keys that a range cannot say is a small function of rules.py, named by the key after
which it runs.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cached_property

from sheargear.kernels import layout
from sheargear.model import limits
from sheargear.model.system import DEFAULT_MIXTURE

from . import clock, rules

__all__ = [
    "DEFAULT_CHECKPOINT_MINUTES",
    "DEFAULT_DT",
    "DEFAULT_INTEGRATOR",
    "DEFAULT_OUTPUT",
    "DEFAULT_SEED",
    "FRACTION_TOL",
    "KEYS",
    "MIXTURE_KEYS",
    "REQUIRED",
    "SEED_LIMIT",
    "SNAPSHOT_FIELDS",
    "TOP_KEYS",
    "Bound",
    "Context",
    "Derived",
    "Key",
    "Range",
    "When",
    "allowed",
    "lookup",
]

DEFAULT_DT = 0.02           # [t0], the paper's Heun step (Sec. 3); heun and euler default
# The recommended scheme (benchmarks/studies/speed_vs_error.py, docs/performance.md): adaptive, dt_max = the stability bound.
DEFAULT_INTEGRATOR = "adaptive"
DEFAULT_SEED = 1
DEFAULT_OUTPUT = "run.h5"
DEFAULT_CHECKPOINT_MINUTES = 10.0
# Fractions of a mixture must sum to 1 within this.
FRACTION_TOL = 1e-9
# What a snapshot can store beside the positions (runs/fields.py): forces (per particle F, tau
# and the contact number z), contacts (the contact list).
SNAPSHOT_FIELDS = ("forces", "contacts")
# Seeds must fit a signed 64-bit integer (stored as an HDF5 attribute beside the data).
SEED_LIMIT = 2**63


class _Required:
    def __repr__(self):
        return "required"


REQUIRED = _Required()


# ----------------------------------------------------------------------------------------------
# The words of the table
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Bound:
    """A range end that is not a plain number: its value in a Context, and how it reads."""

    name: str                     # in the reference: "the total", "one step", "2^63"
    value: Callable               # Context -> number
    long: Callable = None         # Context -> "the total strain (0.2)"; None: a constant

    def short(self, ctx) -> str:
        """Its name, or in a Context its value when that depends on other keys."""
        return self.name if ctx is None or self.long is None else f"{self.value(ctx):g}"


@dataclass(frozen=True)
class Range:
    """lo .. hi, each a number, a Bound or None (unbounded), open or closed; tol is the
    relative slack at closed Bound ends (gamma_dot*dt misses the decimal it stands for)."""

    lo: object = None
    hi: object = None
    lo_open: bool = False
    hi_open: bool = False
    tol: float = 0.0

    def _end(self, end, ctx):
        return end.value(ctx) if isinstance(end, Bound) else end

    def holds(self, x, ctx) -> bool:
        lo, hi = self._end(self.lo, ctx), self._end(self.hi, ctx)
        if lo is not None:
            if self.lo_open and not x > lo:
                return False
            if not self.lo_open and x < (lo * (1.0 - self.tol) if self.tol else lo):
                return False
        if hi is not None:
            if self.hi_open and not x < hi:
                return False
            if not self.hi_open and x > (hi * (1.0 + self.tol) if self.tol else hi):
                return False
        return True

    def text(self, ctx=None) -> str:
        """'in (0, 1)', '>= 0', 'in [0, total)'; with a Context the values of its Bounds."""
        def show(end):
            return end.short(ctx) if isinstance(end, Bound) else f"{end:g}"
        if isinstance(self.lo, Bound) and isinstance(self.hi, Bound):
            if ctx is None:
                return f"between {self.lo.name} and {self.hi.name}"
            return f"between {self.lo.long(ctx)} and {self.hi.long(ctx)}"
        if self.hi is None:
            return f"{'>' if self.lo_open else '>='} {show(self.lo)}"
        if self.lo is None:
            return f"{'<' if self.hi_open else '<='} {show(self.hi)}"
        return (f"in {'(' if self.lo_open else '['}{show(self.lo)}, "
                f"{show(self.hi)}{')' if self.hi_open else ']'}")


@dataclass(frozen=True)
class Derived:
    """A default that follows from other keys: the rule as the reference reads it, and its
    value in a Context."""

    rule: str
    value: Callable


@dataclass(frozen=True)
class When:
    """When a key applies (strain: when shearing): as the reference reads it, and its test."""

    text: str
    holds: Callable


@dataclass(frozen=True)
class Key:
    """One config key.

    kind: number, integer, choice, list (of choices), path, shape, mixture or section (a
    mapping of keys that follow as section.key). form: what a shape, mixture, section or path must look like.
    null: what null stands for ('' = null not allowed; null is the default, or none for
    off keys); off: what null and 0 mean for a key that can be switched off; zero, inf: what
    0 and .inf mean; null_alias: the value stored as null (pair_kernel: auto); only_for: the
    integrator the key applies to; rules: rules.py functions (raw, Context) run once the
    key is resolved.
    """

    name: str
    kind: str
    doc: str
    unit: str = ""
    range: Range | None = None
    choices: object = None
    default: object = REQUIRED
    form: str = ""
    null: str = ""
    off: str = ""
    zero: str = ""
    inf: str = ""
    null_alias: str = ""
    only_for: tuple = ()
    when: When | None = None
    rules: tuple = ()

    @property
    def field(self):
        """Its RunConfig attribute (checkpoint.strain -> checkpoint_strain); None for a
        section."""
        return None if self.kind == "section" else self.name.replace(".", "_")


# ----------------------------------------------------------------------------------------------
# The quantities ranges and defaults are written in
# ----------------------------------------------------------------------------------------------

class Context:
    """The values resolved so far, by key name, and what follows from them; shape is the
    shapes.Shape of the shape key, memory this machine's bytes (None: unknown)."""

    def __init__(self, memory=None):
        self.values = {}
        self.shape = None
        self.memory = memory

    def __getitem__(self, name):
        return self.values[name]

    @property
    def shearing(self) -> bool:
        return self["gamma_dot"] > 0.0

    @property
    def clock(self) -> str:
        return "strain" if self.shearing else "time"

    @property
    def total(self) -> float:
        return self["strain"] if self.shearing else self["time"]

    @cached_property
    def dt_bound(self) -> float:
        """The a-priori stability bound (limits.stability_bound)."""
        return limits.stability_bound(self.shape, self["mixture"], self["integrator"],
                                      self["rkc_damping"])

    @property
    def measured(self) -> bool:
        return self["integrator"] == "adaptive" and self["stability"] == "measured"

    @property
    def dt_max(self) -> float:
        """The largest dt allowed: the bound, or with stability: measured MEASURED_DT_MAX x it."""
        return limits.MEASURED_DT_MAX * self.dt_bound if self.measured else self.dt_bound

    @property
    def dt_cap(self) -> float:
        """The scheme's own largest step: the bound, or MEASURED_DT x it (measured)."""
        return limits.MEASURED_DT * self.dt_bound if self.measured else self.dt_bound

    @cached_property
    def strain_max(self) -> float:
        return limits.strain_step_bound(self.shape, self["mixture"], self["skin"])

    @cached_property
    def per_step(self) -> float:
        return float(clock.clock_quantum(self["gamma_dot"], self["dt"], self["integrator"]))

    @property
    def scheme_dt(self) -> float:
        """The scheme's own step: DEFAULT_DT, for adaptive and rkc the stability bound (with
        stability: measured MEASURED_DT x it)."""
        return self.dt_cap if self["integrator"] in layout.TICKED else DEFAULT_DT

    @property
    def step_name(self) -> str:
        return (f"the {self['integrator']} tick" if self["integrator"] in layout.TICKED else
                "gamma_dot*dt" if self.shearing else "dt")


TOTAL = Bound("total", lambda c: c.total, lambda c: f"the total {c.clock} ({c.total:.6g})")
STEP = Bound("one step", lambda c: c.per_step,
             lambda c: f"one step's {c.clock} ({c.step_name} = {c.per_step:.6g})")
SEED_END = Bound("2^63", lambda c: SEED_LIMIT)
SHEARING = When("gamma_dot > 0", lambda c: c.shearing)
RELAXING = When("gamma_dot = 0", lambda c: not c.shearing)
POSITIVE = Range(0, lo_open=True)
INTERVAL = Range(STEP, TOTAL, tol=clock.STEP_TOL)


def _default_dt(c):
    if c["integrator"] not in layout.TICKED:
        return DEFAULT_DT
    return min(c.dt_cap, c.strain_max / c["gamma_dot"]) if c.shearing else c.dt_cap


# ----------------------------------------------------------------------------------------------
# The table: the order of the checks, of the reference and of `sheargear validate`
# ----------------------------------------------------------------------------------------------

KEYS = (
    Key("shape", "shape", "the particle shape, by name and parameters",
        form="a mapping such as {name: cross, alpha: 4.0, beta: 0.5}"),
    Key("mixture", "mixture", "the species: width D and number fraction of each",
        form="a non-empty list of {D: ..., fraction: ...} mappings",
        default=DEFAULT_MIXTURE, null="the default"),
    Key("N", "integer", "the number of particles", range=Range(1)),
    Key("phi", "number", "the packing fraction, Eq. (15)", range=Range(0, 1, True, True),
        rules=(rules.box_holds_the_particles,)),
    Key("gamma_dot", "number", "the strain rate", unit="1/t0", range=Range(0),
        zero="pure relaxation", rules=(rules.one_run_length,)),
    Key("strain", "number", "the total strain gamma_max", range=POSITIVE, when=SHEARING),
    Key("time", "number", "the total time of a pure relaxation", unit="t0", range=POSITIVE,
        when=RELAXING),
    Key("integrator", "choice", "the stepping scheme: heun with dt = 0.02 is the paper's; "
        "adaptive, embedded Heun-Euler, the recommended one (docs/performance.md); rkc, a "
        "stabilised Runge-Kutta-Chebyshev scheme with error control",
        choices=layout.INTEGRATORS, default=DEFAULT_INTEGRATOR,
        rules=(rules.fits_in_memory,)),   # names N; the scheme's scratch counts
    # before dt: its stability bound (dt's default and its rule) follows the damping
    Key("rkc_damping", "number", "the damping eps of the RKC2 stability polynomial, w0 = 1 + "
        "eps/s^2 (Verwer, Sommeijer and Hundsdorfer 2004): 2/13 keeps |R| up to 0.95 on the "
        "stiff part of the stability interval, larger eps damps stiff modes more (|R| <= 0.38 "
        "at eps = 5, from 10 stages on) at the cost of a shorter interval (beta(s) ~ 0.43 s^2 "
        "at eps = 5 against 0.65 s^2)", range=Range(0, layout.RKC_DAMPING_MAX), default=None,
        null=f"the default 2/13 = {layout.RKC_DAMPING:.6g}", only_for=("rkc",)),
    Key("stability", "choice", "what keeps the adaptive scheme's steps stable: bound, dt at "
        "most the a-priori stability bound (limits.stability_bound); measured, the spectral "
        "radius measured along the run (power iteration on force differences, every 200 "
        "accepted steps while steps exceed the bound), each step at most 2 / (1.2 rho), "
        "with dt a cap up to "
        f"{limits.MEASURED_DT_MAX:g} x the bound (default {limits.MEASURED_DT:g} x)",
        choices=layout.STABILITY, default=None, null=f"{layout.DEFAULT_STABILITY!r}",
        only_for=("adaptive",)),
    Key("skin", "number", "the neighbour-list skin", unit="D", range=POSITIVE, default=None,
        null=f"the engine default, {layout.DEFAULT_SKIN:g} D or less in small boxes"),
    Key("dt", "number", "the step; for adaptive and rkc the largest step", unit="t0",
        range=POSITIVE,
        default=Derived(f"{DEFAULT_DT:g} for heun and euler; for adaptive and rkc the stability "
                        f"bound ({limits.MEASURED_DT:g} x it with stability: measured), "
                        "lowered to strain_step_bound / gamma_dot if above it", _default_dt),
        null="the default",
        rules=(rules.dt_within_stability_bound, rules.strain_per_step_within_bound,
               rules.step_count_fits)),
    Key("transient", "number", "the span discarded before sampling", unit="clock",
        range=Range(0, TOTAL, hi_open=True),
        default=Derived("total / 10", lambda c: 0.1 * c.total)),
    Key("sample_interval", "number", "the span between samples", unit="clock", range=INTERVAL,
        default=Derived("min(0.01, total / 100) when shearing, total / 1000 when relaxing; "
                        "at least one step",
                        lambda c: max(c.per_step, min(0.01, c.total / 100) if c.shearing
                                      else c.total / 1000))),
    Key("snapshot_interval", "number", "the span between configuration snapshots",
        unit="clock", range=INTERVAL, off="none",
        default=Derived("total / 100, at least one step",
                        lambda c: max(c.per_step, c.total / 100))),
    Key("snapshot_fields", "list", "what each snapshot stores beside the positions: forces "
        "(force, torque and contact number of every particle), contacts (every contacting "
        "arm pair: particles, arms, point, normal, force)", choices=SNAPSHOT_FIELDS,
        default=(), form="a list of " + ", ".join(map(repr, SNAPSHOT_FIELDS)) + " (any of them)",
        null="none", rules=(rules.fields_need_snapshots,)),
    Key("seed", "integer", "the seed of the initial placement",
        range=Range(0, SEED_END, hi_open=True), default=DEFAULT_SEED),
    Key("output", "path", "the HDF5 output file", form="a non-empty path string, e.g. run.h5",
        default=DEFAULT_OUTPUT),
    Key("threads", "integer", "numba threads", range=Range(0), zero="all cores", default=0),
    Key("tol", "number", "the local error per step held by the step controller", unit="D",
        range=POSITIVE, default=None, null=f"the default {layout.DEFAULT_TOL:g}",
        only_for=tuple(layout.TICKED)),
    Key("error_norm", "choice", "the norm over particles of the per-particle errors held at "
        "tol: max (every particle's), rms, or pQ, their Q-th percentile (the smallest error "
        "that at least Q % of the particles do not exceed)",
        choices=layout.NORMS, default=None, null=f"the default {layout.DEFAULT_NORM!r}",
        only_for=tuple(layout.TICKED)),
    Key("pair_kernel", "choice", "the force kernel (auto: unbranched from "
        f"N = {layout.LARGE_N} on); results agree to round-off", choices=layout.PAIR_KERNELS,
        default=None, null="auto", null_alias="auto"),
    Key("checkpoint", "section", "when the run writes its checkpoint (either trigger)",
        form="a mapping {strain: ..., minutes: ...}", default={}, null="the defaults"),
    Key("checkpoint.strain", "number", "checkpoints at every multiple of this clock span", unit="clock",
        range=POSITIVE, inf="never",
        default=Derived("1.0 when shearing, total / 10 when relaxing (at least one step)",
                        lambda c: 1.0 if c.shearing else max(c.per_step, c.total / 10))),
    Key("checkpoint.minutes", "number", "a checkpoint when this much wall time has passed since the last one",
        unit="wall minutes", range=POSITIVE, inf="never", default=DEFAULT_CHECKPOINT_MINUTES),
)

# the keys of each mixture entry, mixture[i].D and mixture[i].fraction
MIXTURE_KEYS = (
    Key("D", "number", "the width of this species", unit="D", range=POSITIVE),
    Key("fraction", "number", "the number fraction of this species",
        range=Range(0, 1, lo_open=True),
        default=Derived("1.0 for a single species, else required", lambda c: 1.0)),
)

TOP_KEYS = tuple(k.name for k in KEYS if "." not in k.name)
SECTIONS = {k.name: tuple(s.name.partition(".")[2] for s in KEYS
                          if s.name.startswith(k.name + "."))
            for k in KEYS if k.kind == "section"}

# one line per shape of shapes.SIGNATURES (its parameters and defaults are read from there)
SHAPE_DOCS = {
    "disk": "one point-like arm: a disk of diameter D",
    "rod": "one arm of spine length alpha D (alpha >= 0)",
    "cross": "two arms crossing at their centres, spines alpha D and beta alpha D "
             "(alpha > 0, beta in (0, 1])",
    "staple": "three arms of spine alpha D, a base and two legs (alpha > 0)",
    "custom": "arms [[x0, y0, x1, y1], ...], spine end points [D]: at least one, none "
              "duplicated, lying on another's spine or overlapping another along one line",
}


def lookup(raw: Mapping, dotted: str):
    """(present, value) of a key such as 'phi' or 'checkpoint.strain' in a raw mapping; a
    section that is not a mapping holds nothing."""
    node = raw
    for part in dotted.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return False, None
        node = node[part]
    return True, node


# ----------------------------------------------------------------------------------------------
# Words for people: what a key allows, the reference, the resolved values
# ----------------------------------------------------------------------------------------------

def _unit(key: Key, ctx) -> str:
    if key.unit == "clock" and ctx is not None:
        return ctx.clock
    return key.unit


def allowed(key: Key, ctx=None, unit=True) -> str:
    """What the key allows, as a phrase: 'a number in (0, 1)', 'an integer >= 0 (0 = all
    cores)', "one of 'euler', 'heun', 'adaptive'"; with a Context the values of its Bounds;
    the unit in brackets unless unit is False."""
    if key.kind in ("number", "integer"):
        text = "a number" if key.kind == "number" else "an integer"
        if key.range is not None:
            text += " " + key.range.text(ctx)
    elif key.kind == "choice":
        text = "one of " + ", ".join(map(repr, key.choices))
    else:
        text = key.form
    between = isinstance(key.range, Range) and isinstance(key.range.lo, Bound) \
        and isinstance(key.range.hi, Bound) and ctx is not None   # its ends name the clock
    if unit and _unit(key, ctx) and not between:
        text += f" [{_unit(key, ctx)}]"
    if key.zero:
        text += f" (0 = {key.zero})"
    if key.off:
        text += f", or null or 0 for {key.off}"
    if key.inf:
        text += f", or .inf for {key.inf}"
    if key.null:
        text += f", or null for {key.null}"
    return text

