"""one config key's value against its schema entry: type, range, default; the shape and the
mixture sections."""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from types import MappingProxyType

from sheargear.model import shapes
from sheargear.model.shapes import ShapeError
from sheargear.model.system import Species

from .errors import ConfigError, check_keys, closest, missing
from .schema import (
    FRACTION_TOL,
    KEYS,
    MIXTURE_KEYS,
    REQUIRED,
    SECTIONS,
    TOP_KEYS,
    Derived,
    Key,
    allowed,
    lookup,
)

__all__ = ["as_integer", "as_number", "check_list", "check_top_level", "check_value",
           "resolve"]

TOP_LEVEL = "must be a mapping of keys such as shape, N, phi, gamma_dot, strain"


def as_number(name, value, what, allow_inf=False) -> float:
    """A float from a real number (not bool, not NaN; +-inf only if allow_inf), else error."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(name, value, f"must be {what}")
    x = float(value)
    if math.isnan(x) or (math.isinf(x) and not allow_inf):
        raise ConfigError(name, value, f"must be {what}")
    return x


def as_integer(name, value, what) -> int:
    """An int from an integer (512.0 counts as 512; bool and 3.5 do not), else error."""
    if isinstance(value, bool):
        raise ConfigError(name, value, f"must be {what}")
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real) and math.isfinite(value) and float(value).is_integer():
        return int(value)
    raise ConfigError(name, value, f"must be {what}")


def _required(key: Key, ctx, name=None) -> ConfigError:
    return missing(name or key.name, f"{key.doc}, {allowed(key, ctx)}")


def check_top_level(raw) -> None:
    """The document is a mapping of known keys, and the keys that are always required are
    there."""
    if not isinstance(raw, Mapping):
        raise ConfigError("<top level>", raw, TOP_LEVEL)
    if "base" in raw and "axes" in raw:   # a sweep file given where a run config belongs
        raise ConfigError("<top level>", sorted(raw), "keys of a sweep file (base, axes), not "
                          "of a run config: run it with `sheargear sweep FILE` (its points and "
                          "costs: `sheargear sweep FILE --dry-run`)")
    check_keys(raw, TOP_KEYS, "", "the config")
    for key in KEYS:
        if key.default is REQUIRED and key.when is None and key.name not in raw:
            raise _required(key, None)


def resolve(key: Key, raw: Mapping, ctx):
    """The value of key in raw, checked, or its default; None for a key that does not apply
    (strain when relaxing: rules.one_run_length refuses it if given)."""
    if key.when is not None and not key.when.holds(ctx):
        return None
    present, value = lookup(raw, key.name)
    if key.off and (value is None or (isinstance(value, numbers.Real)
                                      and not isinstance(value, bool) and value == 0)):
        return None if present else _default(key, ctx)
    if not present or (value is None and key.null):
        return _default(key, ctx)
    checked = check_value(key, value, ctx)
    if key.only_for and ctx["integrator"] not in key.only_for:
        raise ConfigError(key.name, value,
                          f"only applies to integrator: {', '.join(key.only_for)}")
    return None if key.null_alias and checked == key.null_alias else checked


def _default(key: Key, ctx):
    if key.default is REQUIRED:
        raise _required(key, ctx)
    return key.default.value(ctx) if isinstance(key.default, Derived) else key.default


def check_value(key: Key, value, ctx, name=None):
    """value checked against key (named `name` in errors, default key.name), normalised."""
    name = name or key.name
    what = allowed(key, ctx)
    if key.kind in ("number", "integer"):
        x = (as_number(name, value, what, allow_inf=bool(key.inf)) if key.kind == "number"
             else as_integer(name, value, what))
        if key.range is not None and not key.range.holds(x, ctx):
            raise ConfigError(name, value, f"must be {what}")
        return x
    if key.kind == "choice":
        if not isinstance(value, str) or value not in key.choices:
            raise ConfigError(name, value, f"must be {what}")
        return value
    if key.kind == "list":
        return check_list(key, value, name, what)
    if key.kind == "path":
        if not isinstance(value, str) or not value.strip():
            raise ConfigError(name, value, f"must be {what}")
        return value
    if key.kind == "section":
        if not isinstance(value, Mapping):
            raise ConfigError(name, value, f"must be {what}")
        check_keys(value, SECTIONS[key.name], f"{name}.", name)
        return dict(value)
    return {"shape": check_shape, "mixture": check_mixture}[key.kind](key, value, ctx)


def check_list(key: Key, value, name, what):
    """A list of key.choices, each at most once, as a tuple in the order of key.choices."""
    if isinstance(value, str) or not isinstance(value, (list, tuple)):
        raise ConfigError(name, value, f"must be {what}")
    for item in value:
        if not isinstance(item, str) or item not in key.choices:
            near = closest(item, key.choices) if isinstance(item, str) else None
            hint = f" (did you mean {near!r}?)" if near else ""
            raise ConfigError(name, value, f"must be {what}; {item!r} is not one of them{hint}")
    return tuple(c for c in key.choices if c in value)


def check_shape(key: Key, raw, ctx):
    """The normalised read-only shape mapping; ctx.shape becomes its shapes.Shape."""
    if not isinstance(raw, Mapping):
        raise ConfigError("shape", raw, f"must be {key.form}")
    names = ", ".join(shapes.SHAPE_NAMES)
    if "name" not in raw:
        raise missing("shape.name", f"one of {names}")
    name = raw["name"]
    if not isinstance(name, str) or name not in shapes.SHAPE_NAMES:
        near = closest(name, shapes.SHAPE_NAMES) if isinstance(name, str) else None
        hint = f"; did you mean {near!r}?" if near else ""
        raise ConfigError("shape.name", name, f"must be one of {names}{hint}")
    # The parameter table that build_shape checks against, so the two cannot drift apart.
    signature = shapes.SIGNATURES[name]
    check_keys(raw, ("name", *signature), "shape.", f"a {name} shape")
    params = {k: v for k, v in raw.items() if k != "name"}
    try:
        shape = shapes.build_shape(name, **params)  # its arm geometry is cached by shapes
    except ShapeError as err:
        raise ConfigError(f"shape.{err.key}", err.value, err.allowed) from None
    ctx.shape = shape
    return MappingProxyType({"name": name, **shape.params})


def check_mixture(key: Key, raw, ctx) -> tuple:
    """A tuple of system.Species whose fractions sum to 1."""
    if not isinstance(raw, (list, tuple)) or len(raw) == 0:
        raise ConfigError("mixture", raw, f"must be {key.form}")
    width, fraction = MIXTURE_KEYS
    species = []
    for i, entry in enumerate(raw):
        where = f"mixture[{i}]"
        if not isinstance(entry, Mapping):
            raise ConfigError(where, entry, "must be a mapping {D: ..., fraction: ...}")
        check_keys(entry, [k.name for k in MIXTURE_KEYS], f"{where}.", "a mixture entry")
        if "D" not in entry:
            raise _required(width, ctx, f"{where}.D")
        D = check_value(width, entry["D"], ctx, f"{where}.D")
        if "fraction" in entry:
            f = check_value(fraction, entry["fraction"], ctx, f"{where}.fraction")
        elif len(raw) == 1:
            f = fraction.default.value(ctx)
        else:
            raise _required(fraction, ctx, f"{where}.fraction")
        species.append(Species(D, f))
    total = math.fsum(s.fraction for s in species)
    if abs(total - 1.0) > FRACTION_TOL:
        raise ConfigError("mixture", [s.fraction for s in species],
                          f"the fractions must sum to 1 (within {FRACTION_TOL:g}); "
                          f"they sum to {total:.12g}")
    return tuple(species)
