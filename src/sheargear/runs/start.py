"""a run that starts from another run's state: the state read, checked, mapped onto the box.

`sheargear run NEW.yaml --from OLD.h5 [--frame K] [--rescale]` and the ladders of a sweep
start a new run from a state of an earlier one instead of a random placement (driver.run's
start). read_source
reads that state (OLD's last checkpoint, exactly, or its snapshot K), check_particles refuses
another shape, mixture or N, and another phi unless the box is rescaled; Start.positions
gives the new run's state at step 0: the same positions when phi is the same, else
preparation.compress's affine steps to the new box (positions scaled, angles kept, overlaps
relaxed after each step, the last step onto the new box itself, so phi is exactly the new
run's), the particles numbered as in OLD; a sweep's phi ladder maps its predecessor's
state in one affine step instead, unrelaxed (handed_on).

The Lees-Edwards box strain is not carried over: the new run's clock starts at 0 and with it
its box strain (its offset is computed from its own clock, box.box_strain). A state taken at
an integer strain of OLD (box strain 0) starts continuously; from any other, the images
across the top and bottom edges move by the old offset (box strain x L), and the run says so.
"""

import os
from dataclasses import dataclass

import numpy as np
import yaml

from sheargear.config import ConfigError, RunConfig

from . import metadata, output
from .reader import RunFile

# |box strain| below this counts as an integer strain (the counter times the strain per tick
# lands within round-off of a whole number)
INTEGER_STRAIN = 1e-9


@dataclass(frozen=True)
class Source:
    """A state of another run to start from.

    path: the run file (absolute); frame: the snapshot index (>= 0) or None for the last
    checkpoint; pos: (N, 3) [D, D, rad] the state; step: its clock tick in that run; strain:
    its clock value there (strain, or time of a relaxation); box_strain: gamma mod 1 in
    [-1/2, 1/2) there; config: that run's RunConfig; version: the sheargear that wrote it.
    """

    path: str
    frame: int | None
    pos: np.ndarray
    step: int
    strain: float
    box_strain: float
    config: RunConfig
    version: str


def read_source(path, frame=None):
    """The Source at path: its last checkpoint (frame None) or snapshot `frame` (Python
    indexing, negative allowed). ConfigError (one line, key --from or --frame) when path is
    not a sheargear run file, holds no state yet, or has no such snapshot."""
    try:
        output.check_run_file(path, key="--from")
        run = RunFile(os.path.abspath(path))
        cfg = run.config
        if frame is None:
            last = run.last_state
        else:
            snaps = run.snapshots
    except output.NotARun as e:
        raise ConfigError("--from", path, str(e).split(": ", 1)[1]) from None
    except (OSError, RuntimeError, KeyError, ValueError, yaml.YAMLError) as e:   # corrupted
        raise ConfigError("--from", path, f"cannot be read as a run to start from "
                          f"({' '.join(str(e).split())})") from None
    version = str(run.attrs.get("sheargear_version", "unknown"))
    spt = cfg.gamma_dot * cfg.tick
    if frame is None:
        if last is None:
            raise ConfigError("--from", path, "holds no state yet (no checkpoint)")
        pos, step = last
        box = float(metadata.box_strain_at([step], spt)[0])
        return Source(run.path, None, pos.copy(), step, float(cfg.clock_at(step)), box, cfg,
                      version)
    m = len(snaps)
    if m == 0:
        raise ConfigError("--frame", frame, f"{path} holds no snapshots (snapshot_interval: "
                          f"{cfg.snapshot_interval}); leave out --frame to start from its "
                          "last checkpoint")
    if not -m <= frame < m:
        raise ConfigError("--frame", frame, f"out of range: {path} holds {m} snapshots "
                          f"(frames 0 to {m - 1}, or -{m} to -1 from the end)")
    k = frame % m
    step = int(snaps.step[k])
    return Source(run.path, k, np.array(snaps.pos[k], dtype=np.float64), step,
                  float(cfg.clock_at(step)), float(snaps.box_strain[k]), cfg, version)


# the keys that make the particles: a state belongs to these
PARTICLE_KEYS = ("shape", "mixture", "N")


def check_particles(source, config, rescale):
    """ConfigError unless config's particles are source's (PARTICLE_KEYS), and its phi is
    source's or rescale is given; and unless config writes somewhere else than source."""
    old = source.config
    where = source.path
    diff = [k for k in PARTICLE_KEYS if getattr(old, k) != getattr(config, k)]
    if diff:
        what = ", ".join(f"{k}: {_plain(getattr(old, k))} there, {_plain(getattr(config, k))}"
                         " here" for k in diff)
        raise ConfigError("--from", where, f"holds other particles ({what}); a run starts "
                          "only from a state of the same shape, mixture and N")
    if old.phi != config.phi and not rescale:
        raise ConfigError("--from", where, f"is at phi = {old.phi!r}, this run at phi = "
                          f"{config.phi!r}; give --rescale to map its state onto this box "
                          "(positions scaled affinely, angles kept, overlaps relaxed)")
    if os.path.abspath(str(config.output)) == where:
        raise ConfigError("--from", where, "is this run's output; choose another output")


def _plain(value):
    """A shape, mixture or N as the message shows it."""
    if isinstance(value, tuple):   # the mixture: Species(D, fraction)
        return "[" + ", ".join(f"D {s.D:g} x {s.fraction:g}" for s in value) + "]"
    if hasattr(value, "items"):
        return "{" + ", ".join(f"{k}: {v}" for k, v in value.items()) + "}"
    return repr(value)


def handed_on(pos, scale, L):
    """(N, 3) [D, D, rad]: pos mapped by x, y times scale (L_new / L_old) into [0, L)^2,
    angles kept, with nothing relaxed (a sweep's phi ladder: sweep/__init__.py says when
    that is sound)."""
    initial = np.array(pos, dtype=np.float64)
    if scale != 1.0:
        xy = initial[:, :2] * scale
        xy -= np.floor(xy / L) * L   # the offset is 0 at step 0: a plain wrap
        xy[xy >= L] = 0.0
        initial[:, :2] = xy
    return initial


@dataclass(frozen=True)
class Start:
    """A new run's start from source (read_source), its box rescaled to the run's phi if
    that differs (check_particles allowed it): by preparation.compress when scale is None,
    by handed_on(scale) when it is given (a sweep's ladder)."""

    source: Source
    scale: float | None = None

    def positions(self, system, log):
        """(N, 3) [D, D, rad] the run's state at step 0 in system's box (module docstring);
        log says what the start changed. ConfigError when the state cannot be rescaled."""
        src = self.source
        if abs(src.box_strain) > INTEGER_STRAIN:
            log(f"{src.path} at {src.config.clock} {src.strain:.6g} has box strain "
                f"{src.box_strain:+.4g}; this run starts at box strain 0, which moves the "
                f"images across the top and bottom edges by {abs(src.box_strain) * system.L:.4g}"
                " D (a state at an integer strain starts continuously)")
        if self.scale is not None:
            return handed_on(src.pos, self.scale, system.L)
        old = src.config.system()
        if old.L == system.L:
            return src.pos.copy()
        return _rescaled(src, old, system, log)

    def attrs(self):
        """The root attributes that say where the run started (from.*, docs/output.md)."""
        src = self.source
        return {"from.path": src.path,
                "from.frame": "checkpoint" if src.frame is None else int(src.frame),
                "from.step": int(src.step), "from.strain": float(src.strain),
                "from.box_strain": float(src.box_strain), "from.phi": float(src.config.phi),
                "from.sheargear_version": src.version}


def _rescaled(src, old, system, log):
    """src's state compressed or expanded from old's box to system's (preparation.compress,
    the particles numbered as before)."""
    from sheargear.model.preparation import compress, spine_gap
    from sheargear.model.simulation import Simulation
    _, crossed = spine_gap(Simulation(old, gamma_dot=0.0, pos=src.pos))
    if crossed:
        raise ConfigError("--rescale", f"phi {src.config.phi!r} -> {system.phi!r}",
                          f"the state from {src.path} has {crossed} crossed arm pairs at box "
                          "strain 0, which an affine map carries along; start from another "
                          "frame (one at an integer strain), or at the same phi")
    pos, stats = compress(system, src.pos, old.L, order=False)
    log(f"rescaled the state from phi = {src.config.phi:g} to {system.phi:g} in "
        f"{stats['steps']} box steps ({stats['rejected']} retried)")
    return pos
