"""YAML in: the loader of config and sweep files, dotted keys and ``--set KEY=VALUE``.

Besides YAML 1.1, the loader reads ``1e-4`` as a number (YAML 1.2; PyYAML alone reads it as
text) and refuses duplicate keys (PyYAML alone keeps the last one silently).
"""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from .errors import ConfigError

__all__ = [
    "DOTTED_HELP",
    "Loader",
    "join_key",
    "parse_set_option",
    "read_yaml",
    "set_dotted",
    "split_key",
    "yaml_problem",
]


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


def yaml_problem(err: yaml.YAMLError) -> str:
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
    except UnicodeDecodeError:
        raise ConfigError("<file>", str(path), "is not a YAML file (not text; a config or "
                          "sweep file is YAML, a run's .h5 file is what a run writes)") from None
    except OSError as err:
        raise ConfigError("<file>", str(path), f"cannot be read ({err})") from None
    try:
        return yaml.load(text, Loader=Loader)
    except yaml.YAMLError as err:
        raise ConfigError("<file>", str(path),
                          "is not valid YAML: " + yaml_problem(err)) from None


# -- dotted keys: "shape.beta", "checkpoint.minutes", "mixture[1].D" ---------------------------

_NAME = r"[A-Za-z_][A-Za-z0-9_]*"
_DOTTED = re.compile(rf"^{_NAME}(?:\[\d+\])*(?:\.{_NAME}(?:\[\d+\])*)*$")
DOTTED_HELP = "must be a dotted key such as shape.beta, checkpoint.minutes or mixture[1].D"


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


def join_key(path) -> str:
    """['mixture', 1, 'D'] -> 'mixture[1].D' (split_key's inverse)."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out


def set_dotted(raw: dict, dotted: str, value) -> None:
    """Set raw[path] = value in place, creating missing mappings on the way."""
    path = split_key(dotted)
    if path is None:
        raise ConfigError(dotted, value, DOTTED_HELP)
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
            where = join_key(path[: depth + 1])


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
        raise ConfigError("--set", text, "KEY " + DOTTED_HELP)
    try:
        value = yaml.load(value_text, Loader=Loader)
    except yaml.YAMLError as err:
        raise ConfigError("--set", text, "VALUE is not valid YAML: " + yaml_problem(err)) \
            from None
    return key, value
