"""what a sweep runs: its points, what each one's file holds, the manifest, changes refused."""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from sheargear.config import ConfigError, load_config, read_yaml
from sheargear.sweep.files import MANIFEST, atomic_write, now
from sheargear.sweep.spec import LADDER_FIXED, Point, Sweep, point_name

__all__ = [
    "ACTION",
    "DONE",
    "FAILED",
    "INTERRUPTED",
    "PENDING",
    "RUNNING",
    "InvalidPoints",
    "PointState",
    "check_points",
    "diff_text",
    "inspect_file",
    "ladder_root",
    "manifest_points",
    "plan_points",
    "read_manifest",
    "sweep_points",
    "write_manifest",
]

MAX_NAME = 200          # file names stay well below the usual 255-byte limit
# Manifest statuses.
PENDING, RUNNING, DONE, FAILED, INTERRUPTED = ("pending", "running", "done", "failed",
                                               "interrupted")


# ----------------------------------------------------------------------------------------------
# The points
# ----------------------------------------------------------------------------------------------

def _combinations(sw: Sweep):
    """[(params dict, chain id)], in sweep order."""
    keys = sw.axis_keys
    if sw.combine == "zip":
        rows = list(zip(*(v for _, v in sw.axes)))
    else:
        rows = list(itertools.product(*(v for _, v in sw.axes)))
    out = []
    for row in rows:
        params = dict(zip(keys, row))
        if sw.ladder is None:
            chain = len(out)
        elif sw.combine == "zip":
            chain = 0
        else:
            chain = tuple(v for k, v in params.items() if k != sw.ladder)
        out.append((params, chain))
    return out


def _box_strain(cfg):
    """The Lees-Edwards box strain (strain mod 1 in [-1/2, 1/2)) at the end of a run."""
    if cfg.gamma_dot <= 0.0:
        return 0.0
    g = cfg.n_steps * (cfg.gamma_dot * cfg.dt)
    return g - math.floor(g + 0.5)


def _hand_over(sw, before: Point, name, cfg):
    """(scale, note) of a ladder point that starts from `before`'s final state."""
    a = before.config
    if a is None or cfg is None:
        return 1.0, None
    for key in LADDER_FIXED:
        if getattr(a, key) != getattr(cfg, key):
            raise ConfigError("ladder", sw.ladder,
                              f"would hand positions from {before.name} to {name}, which have "
                              f"different {key}")
    offset = _box_strain(a)
    note = None
    if abs(offset) > 1e-9:
        note = (f"handed on at strain {a.total:g} of {before.name}: its Lees-Edwards offset "
                f"{offset:+.4g} L is reset to 0 (use integer strains)")
    return math.sqrt(a.phi / cfg.phi), note


def sweep_points(sw: Sweep) -> list:
    """Every Point of the sweep, each checked like a run config (invalid ones keep the error).

    Raises ConfigError when two points share a file name or a ladder would hand positions on
    between different particles.
    """
    points, names, last_of_chain = [], {}, {}
    for index, (params, chain) in enumerate(_combinations(sw)):
        name = point_name(params)
        if name in names:
            raise ConfigError("axes", name, f"gives two points the same file name (points "
                                            f"{names[name]} and {index})")
        if len(name) > MAX_NAME:
            raise ConfigError("axes", name, f"gives a file name longer than {MAX_NAME} "
                                            "characters; use fewer or shorter axes")
        names[name] = index
        file = os.path.join(sw.output_dir, name + ".h5")
        try:
            cfg = load_config(dict(sw.base), list(params.items()) + [
                ("output", file), ("threads", sw.threads_per_worker)])
            error = None
        except ConfigError as e:
            cfg, error = None, str(e)
        prev = last_of_chain.get(chain) if sw.ladder is not None else None
        scale, note = 1.0, None
        if prev is not None:
            scale, note = _hand_over(sw, points[prev], name, cfg)
        last_of_chain[chain] = index
        points.append(Point(index=index, name=name, params=MappingProxyType(params), file=file,
                            config=cfg, error=error, prev=prev, scale=scale, note=note))
    return points


class InvalidPoints(ConfigError):
    """Points of a sweep that are not valid run configs, which refuse the whole sweep (exit
    code 2, nothing run or written). errors: [(point name, its one-line ConfigError)] in sweep
    order; total: the sweep's points. str() is one line naming the first; lines() names every
    one."""

    def __init__(self, errors, total):
        self.errors, self.total = list(errors), total
        name, first = self.errors[0]
        more = f" and {len(self.errors) - 1} more" if len(self.errors) > 1 else ""
        super().__init__("axes", name, f"is not a valid run config ({first}){more}; "
                                       f"{self.refusal()}")

    def refusal(self):
        """The closing line: how many points are not valid, and that nothing runs."""
        n = len(self.errors)
        are = "is not a valid run config" if n == 1 else "are not valid run configs"
        return (f"{n} of {self.total} points {are}: nothing is run until every point is "
                "(change or remove their axis values)")

    def lines(self):
        """One line per invalid point, its name then its config error (key = value: what
        is allowed), and a closing line that says what the sweep does."""
        return [f"{name}: {error}" for name, error in self.errors] + [self.refusal()]


def check_points(points):
    """Raise InvalidPoints when some point is not a valid run config (Point.error)."""
    errors = [(p.name, p.error) for p in points if p.config is None]
    if errors:
        raise InvalidPoints(errors, len(points))


def ladder_root(points, i):
    """The first point of i's ladder (i itself outside ladders)."""
    while points[i].prev is not None:
        i = points[i].prev
    return i


# ----------------------------------------------------------------------------------------------
# What is on disk
# ----------------------------------------------------------------------------------------------

def _flat(d, prefix=""):
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(_flat(v, key + "."))
        else:
            out[key] = v
    return out


def _diff(old: Mapping, new: Mapping):
    """[(key, old, new)] of the keys that differ between two result keys, sorted by key."""
    a, b = _flat(old), _flat(new)
    return [(k, a.get(k), b.get(k)) for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]


def diff_text(diff, there="there", here="here", limit=3):
    """'dt: 0.02 there, 0.01 here; ...' from a _diff list, at most `limit` keys named."""
    parts = [f"{k}: {o!r} {there}, {n!r} {here}" for k, o, n in diff[:limit]]
    if len(diff) > limit:
        parts.append(f"{len(diff) - limit} more")
    return "; ".join(parts)


def _check_run_file(path, attrs):
    """(state, detail) of a run file whose config matches (attrs: its root attributes):
    corrupt, complete, resumable or failed."""
    from sheargear.runs import output
    status = attrs.get("status", "")
    try:
        ck = output.read_checkpoint(path)
    except output.CorruptCheckpoint as e:
        return "corrupt", str(e)
    if status == "complete":
        if ck is None:
            return "corrupt", "complete but without a checkpoint"
        try:
            output.read_timeseries(path)
        except (OSError, KeyError, ValueError) as e:
            return "corrupt", f"{type(e).__name__}: {e}"
        return "complete", None
    if status in ("running", "interrupted"):
        return "resumable", None
    return "failed", status


def inspect_file(point: Point):
    """(state, detail) of a point's file: missing, corrupt, complete, resumable, failed, or
    conflict (detail: the list of differing keys). Reads only."""
    import yaml

    from sheargear.runs import output
    path = point.file
    if not os.path.exists(path):
        return "missing", None
    try:
        attrs = output.read_attrs(path)
        if "sheargear_version" not in attrs:
            return "corrupt", "not a sheargear run file"
        stored = yaml.safe_load(attrs["config"])
        old = load_config(stored).result_key()
    except (OSError, KeyError, ValueError, yaml.YAMLError) as e:
        return "corrupt", f"{type(e).__name__}: {e}"
    diff = _diff(old, point.config.result_key())
    if diff:
        return "conflict", diff
    return _check_run_file(path, attrs)


# state -> what a run does with the point
ACTION = {"missing": "new", "corrupt": "rerun", "complete": "skip", "resumable": "resume",
          "failed": "rerun", "conflict": "changed"}


def _changed_since_manifest(points, manifest):
    """Points whose results would change against the last run recorded in the manifest (its
    base with the point's values, and where its initial state came from): [(point, diff)]."""
    if not manifest or not isinstance(manifest.get("base"), Mapping):
        return []
    old_base = manifest["base"]
    known = manifest_points(manifest)
    out = []
    for p in points:
        if p.config is None or p.name not in known:
            continue
        try:
            old = load_config(dict(old_base), p.overrides).result_key()
        except ConfigError:
            continue
        diff = _diff(old, p.config.result_key())
        before = known[p.name].get("initial_from")
        now_ = os.path.basename(points[p.prev].file) if p.prev is not None else None
        if before != now_:
            diff.append(("initial state", before or "random placement",
                         now_ or "random placement"))
        if diff:
            out.append((p, diff))
    return out


def plan_points(sw: Sweep, points, force=False, manifest=None):
    """{index: (state, detail)} for every valid point (see inspect_file), after refusing
    changed points.

    A point has changed when its file holds another config, or when the manifest's last run
    gives it another config (its base with the point's values) or another initial state (a
    ladder added, removed or reordered). Raises ConfigError (exit 2) naming the change, unless
    force: then the changed points are marked "conflict" and rerun from scratch.
    """
    states = {p.index: inspect_file(p) for p in points if p.config is not None}
    conflicts = [(p, states[p.index][1]) for p in points
                 if p.config is not None and states[p.index][0] == "conflict"]
    changed = _changed_since_manifest(points, manifest)
    if not force and conflicts:
        p, diff = conflicts[0]
        more = f"; {len(conflicts) - 1} more points differ" if len(conflicts) > 1 else ""
        raise ConfigError("output_dir", os.path.basename(p.file),
                          f"holds a run of another config ({diff_text(diff)}){more}; use "
                          "--force to rerun the points that changed")
    if not force and changed:
        p, diff = changed[0]
        raise ConfigError("base", sw.base_file or "(inline)",
                          f"changed since the last run of this sweep in a way that changes "
                          f"results ({diff_text(diff, 'then', 'now')}; {len(changed)} of "
                          f"{len(points)} points); use --force to rerun them")
    for p, diff in changed:
        if states[p.index][0] in ("complete", "resumable", "failed"):
            states[p.index] = ("conflict", diff)
    return states


# ----------------------------------------------------------------------------------------------
# The manifest
# ----------------------------------------------------------------------------------------------

@dataclass
class PointState:
    """What the sweep knows of one point: its manifest entry (status, attempts, wall seconds,
    host, error), its summary row once done, the attempts of this invocation (the retry
    budget) and the action planned for it (ACTION's values, or retry)."""

    status: str = PENDING
    attempts: int = 0
    wall: float | None = None
    host: str | None = None
    error: str | None = None
    row: dict | None = None
    tries_now: int = 0
    action: str = "new"


def _plain(v):
    if isinstance(v, Mapping):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def _entry(p: Point, s: PointState, points):
    entry = {"name": p.name, "params": dict(p.params), "file": os.path.basename(p.file),
             "status": s.status, "attempts": s.attempts,
             "wall_seconds": None if s.wall is None else round(s.wall, 3),
             "host": s.host, "error": s.error}
    if p.prev is not None:
        entry["initial_from"] = os.path.basename(points[p.prev].file)
    if p.note:
        entry["note"] = p.note
    return entry


def write_manifest(sw: Sweep, points, states):
    """manifest.yaml, rewritten atomically: the sweep as run and every point's entry."""
    import yaml

    from sheargear._version import __version__
    doc = {
        "sweep": sw.path,
        "sheargear_version": __version__,
        "updated": now(),
        "base_file": sw.base_file,
        "base": _plain(sw.base),
        "axes": {k: list(v) for k, v in sw.axes},
        "combine": sw.combine,
        "ladder": sw.ladder,
        "points": [_entry(p, states[p.index], points) for p in points],
    }
    head = ("# sheargear sweep manifest, rewritten by `sheargear sweep` as points finish.\n"
            "# The run files are the record; this file says what happened to each point.\n")
    atomic_write(os.path.join(sw.output_dir, MANIFEST),
                 head + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None,
                                       width=100))


def read_manifest(output_dir):
    """The manifest's document, or None when there is none (or it cannot be read)."""
    from pathlib import Path
    try:
        doc = read_yaml(Path(output_dir) / MANIFEST)
    except ConfigError:
        return None
    return doc if isinstance(doc, dict) else None


def manifest_points(manifest):
    """{point name: its manifest entry} of a manifest document (empty without one)."""
    if not manifest:
        return {}
    return {e["name"]: e for e in manifest.get("points", [])
            if isinstance(e, Mapping) and "name" in e}
