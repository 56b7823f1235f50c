"""the config in words: the reference docs/config.md and the resolved values of a config,
both read from schema.KEYS.

``python -m sheargear.config.reference > docs/config.md`` writes the reference.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

from sheargear.kernels.layout import TICKED
from sheargear.model import shapes

from . import clock
from .derived import QUANTITIES
from .schema import (
    KEYS,
    MIXTURE_KEYS,
    REQUIRED,
    SHAPE_DOCS,
    Derived,
    Key,
    allowed,
    lookup,
)

__all__ = ["reference_markdown", "resolved_rows"]


def _plain_text(value) -> str:
    """A value as YAML flow text: {name: cross, alpha: 4.0}, [1, 2], null, .inf, 0.02."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return ".inf" if value == float("inf") else repr(value)
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {_plain_text(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_plain_text(v) for v in value) + "]"
    if dataclasses.is_dataclass(value):   # system.Species
        return _plain_text(dataclasses.asdict(value))
    return str(value)


def _default_text(key: Key) -> str:
    if isinstance(key.default, Derived):
        return key.default.rule
    if key.default is REQUIRED:
        return ("required when " + key.when.text) if key.when else "required"
    if key.kind == "section":
        return "the defaults of its keys"
    return _plain_text(key.default)


def _rules_text(key: Key) -> str:
    return " ".join(f"`{rule.__name__}`" for rule in key.rules)


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


REFERENCE_HEAD = """\
# Run configuration

The keys of a `sheargear run` config file (YAML), in the order they are checked. Units:
lengths in D, the width of a particle of mixture D = 1; k_e = 1; t0 = D² k_d / k_e = 1
(Marschall & Teitel, Sec. 3). [clock] is the run's clock: the strain γ = γ̇ t when shearing, the time t [t0] for a
pure relaxation (γ̇ = 0). Every key can also be set from the command line,
`--set KEY=VALUE` (dotted for nested keys: `shape.beta=0.25`, `mixture[1].D=1.4`,
`checkpoint.minutes=30`; VALUE is read as YAML).

Generated from `src/sheargear/config/schema.py` by `python -m sheargear.config.reference`; edit the
table there, not this file.
"""

REFERENCE_ERRORS = """\
## Errors

A config is checked once, when it is loaded (`load_config`); the first entry that is not
allowed stops it with one line, `<key> = <value>: <what is allowed>`, naming the dotted key
(`shape.beta`, `mixture[1].fraction`, `checkpoint.minutes`; `<file>` for a file that is
missing or not YAML, `<top level>` when the document is not a mapping), a repr of the value
of at most 160 characters, and what is allowed; an unknown key gets the closest valid key as
a suggestion. Besides YAML 1.1, the loader reads `1e-4` as a number (YAML 1.2) and refuses
duplicate keys. Whether φ can be reached by random placement is found out by the placement
itself, when the run starts.
"""


def _key_rows(keys, prefix=""):
    rows = ["| key | what | allowed | unit | default | rules checked after it |",
            "|---|---|---|---|---|---|"]
    for key in keys:
        only = f" (integrator {' or '.join(key.only_for)} only)" if key.only_for else ""
        rows.append(f"| `{prefix}{key.name}` | {_cell(key.doc)}{only} | "
                    f"{_cell(allowed(key, unit=False))} | {key.unit} | "
                    f"{_cell(_default_text(key))} | {_rules_text(key)} |")
    return rows


DERIVED_HEAD = """\
## What `sheargear validate` derives

After the resolved keys, `sheargear validate CONFIG` prints what follows from them, without
placing or building the system (`RunConfig.derived()`; a unit of 1 is a ratio, none a count).
With `--estimate` it also times a short calibration run of the config's system, as `sheargear
sweep --dry-run` does for each point, and prints the integration steps, force evaluations and
wall time of the step loop on this machine (`~`: estimated, for adaptive and rkc).
"""


def _derived_rows():
    rows = ["| quantity | unit | meaning |", "|---|---|---|"]
    for q in QUANTITIES:
        text = q.meaning + (f"; adaptive and rkc: {q.controller}" if q.controller else "")
        # escaped so that <A_i> reads as text, not as an HTML tag
        cell = _cell(text).replace("<", "\\<")
        rows.append(f"| `{q.name}` | {q.unit} | {cell} |")
    return rows


def reference_markdown() -> str:
    """docs/config.md: every key of KEYS and MIXTURE_KEYS, the shapes of shapes.SIGNATURES,
    the rules between keys (their docstrings), the clock (clock's docstring) and what
    validate derives (derived.QUANTITIES)."""
    out = [REFERENCE_HEAD, "## Keys", ""]
    out += _key_rows(KEYS)
    out += ["", "Each entry of `mixture`:", ""]
    out += _key_rows(MIXTURE_KEYS, "mixture[i].")
    out += ["", "## Shapes", "",
            ("`shape.name` and the parameters of that shape (every arm has width 1 before "
             "the mixture scales it by D; alpha = 4 is the paper's):"), "",
            "| name | parameters (default) | shape |", "|---|---|---|"]
    for name, signature in shapes.SIGNATURES.items():
        params = ", ".join(f"`{p}` ({'required' if d is None else _plain_text(d)})"
                           for p, d in signature.items()) or "none"
        out.append(f"| `{name}` | {params} | {_cell(SHAPE_DOCS[name])} |")
    out += ["", "## Rules between keys", "",
            "Each runs once the key that names it (last column above) is known:", ""]
    for key in KEYS:
        for rule in key.rules:
            doc = " ".join(rule.__doc__.split("\n\n")[0].split())
            out.append(f"- `{rule.__name__}` (after `{key.name}`): {doc}")
    out += ["", "## The clock", "", " ".join(clock.__doc__.split("\n\n", 1)[1].split())
            + " Here TICKS = " + ", ".join(f"{v} ({k})" for k, v in TICKED.items()) + ".", "",
            DERIVED_HEAD]
    out += _derived_rows()
    out += ["", REFERENCE_ERRORS]
    return "\n".join(out)


def resolved_rows(values: Mapping, given: Mapping):
    """(key, value text, unit, 'given' or 'default') for each key that applies, values a
    RunConfig.to_dict() and given the mapping it was loaded from (a key given as null is
    a default, unless null switches it off)."""
    rows = []
    for key in KEYS:
        if key.kind == "section":
            continue
        present, value = lookup(values, key.name)
        if not present and key.when is not None:
            continue   # strain of a relaxation, time of a sheared run
        text = _plain_text(value)
        if value is None and (key.null or key.off):
            text += f": {key.off or key.null}"
        unit = _values_unit(key, values)
        present, as_given = lookup(given, key.name)   # null is the default, but for off keys
        source = "given" if present and (as_given is not None or key.off) else "default"
        rows.append((key.name, text, unit, source))
    return rows


def _values_unit(key: Key, values: Mapping) -> str:
    """The unit of key, [clock] read as strain or time from values' gamma_dot."""
    if key.unit == "clock":
        return "strain" if values["gamma_dot"] > 0.0 else "t0"
    return key.unit


if __name__ == "__main__":
    print(reference_markdown(), end="")
