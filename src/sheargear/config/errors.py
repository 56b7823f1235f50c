"""the config's error: one line naming the key, the value and what is allowed."""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping

from sheargear.model.shapes import MISSING, short_repr

__all__ = ["ConfigError", "check_keys", "closest", "missing"]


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


def closest(name, allowed: Iterable[str]):
    """The allowed word closest to name ('gama_dot' -> 'gamma_dot', 'Phi' -> 'phi'), or None."""
    allowed = list(allowed)
    close = difflib.get_close_matches(str(name), allowed, n=1, cutoff=0.6)
    if close:
        return close[0]
    lower = {a.lower(): a for a in allowed}   # 'GAMMA_DOT' is too far for difflib
    return lower.get(str(name).lower())


def check_keys(mapping: Mapping, allowed, prefix: str, what: str) -> None:
    """Unknown keys of mapping -> ConfigError naming the closest allowed key."""
    for k, v in mapping.items():
        if k in allowed:
            continue
        near = closest(k, allowed)
        hint = f"did you mean {near!r}?" if near else "allowed: " + ", ".join(allowed)
        raise ConfigError(f"{prefix}{k}", v, f"is not a key of {what}; {hint}")


def missing(key: str, what: str) -> ConfigError:
    """The error of a required key that is absent."""
    return ConfigError(key, MISSING, f"is required: {what}")
