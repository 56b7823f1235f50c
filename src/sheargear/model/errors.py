"""error values of the model's inputs: ShapeError, and the bounded repr its messages show."""

import itertools
import math
from types import MappingProxyType

__all__ = ["MISSING", "REPR_LIMIT", "ShapeError", "short_repr"]


class _Missing:
    def __repr__(self):
        return "<missing>"


MISSING = _Missing()

# Characters of a value that an error message shows (ShapeError here, config.ConfigError).
REPR_LIMIT = 160


def short_repr(value, limit: int = REPR_LIMIT) -> str:
    """repr(value) on one line, cut to at most `limit` characters with "...".

    Built piece by piece and stopped once past the limit, so the cost is O(limit) whatever
    the value: a YAML alias bomb (10 levels of 10 aliases: 10^10 leaves in ~500 bytes of file)
    would never finish a whole repr. Lists, tuples, dicts, sets and read-only mappings are
    walked (their output equals repr's while it fits); strings and bytes are cut before their
    repr; an integer too long to print is named by its number of digits; any other object is
    repr'd whole (numpy arrays summarise themselves) with its whitespace runs made one space.
    """
    parts = []
    room = limit + 1          # one character past the limit tells "cut" from "fits exactly"

    def emit(text):
        nonlocal room
        parts.append(text[:room])
        room -= len(parts[-1])

    def items(open_, close, values, one=None):
        emit(open_)
        for k, v in enumerate(values):
            if room <= 0:
                return
            if k:
                emit(", ")
            walk(v)
        emit(one if one is not None and len(values) == 1 else close)

    def walk(x):
        if room <= 0:
            return
        kind = type(x)
        if kind is list:
            items("[", "]", x)
        elif kind is tuple:
            items("(", ")", x, one=",)")
        elif kind in (set, frozenset):
            if not x:
                emit(f"{kind.__name__}()")
                return
            pre = "frozenset(" if kind is frozenset else ""
            items(pre + "{", "}" + (")" if pre else ""), list(itertools.islice(x, room)))
        elif kind is dict or kind is MappingProxyType:
            pre = "mappingproxy(" if kind is MappingProxyType else ""
            emit(pre + "{")
            for k, (key, v) in enumerate(x.items()):
                if room <= 0:
                    return
                if k:
                    emit(", ")
                walk(key)
                emit(": ")
                walk(v)
            emit("}" + (")" if pre else ""))
        elif kind in (str, bytes):
            emit(repr(x[:room]) if len(x) > room else repr(x))
        elif kind is int and x.bit_length() > 4 * limit:
            # over 1.2 limit digits: its repr costs O(digits^2) (and raises past 4300 digits)
            emit(f"<an integer of {int(x.bit_length() * math.log10(2)) + 1} digits>")
        else:
            emit(" ".join(repr(x).split()))   # reprs of exotic objects may span lines

    walk(value)
    text = "".join(parts)
    return text if room > 0 else text[: limit - 3] + "..."


class ShapeError(ValueError):
    """A shape parameter that is not allowed.

    Attributes: ``key`` (the parameter, e.g. ``"beta"`` or ``"arms[2]"``), ``value`` (what was
    given, ``MISSING`` if absent) and ``allowed`` (a phrase saying what is allowed). The message
    reads ``shape.beta = 1.5: must be in (0, 1]``.
    """

    def __init__(self, key: str, value, allowed: str):
        self.key = key
        self.value = value
        self.allowed = allowed
        super().__init__(f"shape.{key} = {short_repr(value)}: {allowed}")
