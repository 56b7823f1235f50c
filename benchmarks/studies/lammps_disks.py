"""The LAMMPS side of disks_vs_lammps.py: the same disk scene, driven over a pipe.

Run by a Python that has the `lammps` package (its own environment: it needs neither numba
nor sheargear). Reads one JSON object a line on stdin and answers each with one JSON line:

    {"cmd": "setup", "L", "pos" (N, 2), "types" (N,) 1 or 2, "D" (2,), "gamma_dot", "dt",
     "skin"}                            builds the scene; answers the forces (N, 3) at pos
    {"cmd": "run", "steps"}             answers {"wall": s, "cpu": s} of `run steps`
    {"cmd": "sections", "steps"}        the same run, with LAMMPS's own timing breakdown
    {"cmd": "positions"}                answers the positions (N, 2) and the box tilt xy
    {"cmd": "quit"}

The scene is sheargear's Eq. (1) for disks: harmonic/cut with k = 1/(2 D_ij^2), cut D_ij, so
F = (1 - r/D_ij)/D_ij; overdamped motion dr = dt F / A_i (fix brownian, noise off, gamma_t =
A_i = pi D_i^2/4, one fix per species); simple shear by fix deform (xy erate, remap x), which
tilts the triclinic box as sheargear's Lees-Edwards offset moves and flips it at half a box.
"""

import json
import math
import os
import sys
import tempfile
import time

from lammps import lammps


def setup(lmp, msg):
    L, D, pos, types = msg["L"], msg["D"], msg["pos"], msg["types"]
    for line in ("units lj", "dimension 2", "boundary p p p", "atom_style sphere",
                 f"region box prism 0 {L!r} 0 {L!r} -0.5 0.5 0 0 0", "create_box 2 box"):
        lmp.command(line)
    n = len(pos)
    x = []
    for p in pos:
        x += [p[0], p[1], 0.0]
    lmp.create_atoms(n, list(range(1, n + 1)), list(types), x)
    cmds = [f"set type {t + 1} diameter {D[t]!r}" for t in range(2)]
    cmds += ["pair_style harmonic/cut"]
    for a in range(2):
        for b in range(a, 2):
            Dij = 0.5 * (D[a] + D[b])
            cmds.append(f"pair_coeff {a + 1} {b + 1} {1.0 / (2.0 * Dij * Dij)!r} {Dij!r}")
    cmds += [f"neighbor {msg['skin']!r} bin", "neigh_modify every 1 delay 0 check yes",
             "group small type 1", "group big type 2",
             f"fix b1 small brownian 1.0 1 rng none gamma_t {math.pi / 4 * D[0] ** 2!r}",
             f"fix b2 big brownian 1.0 1 rng none gamma_t {math.pi / 4 * D[1] ** 2!r}",
             f"fix shear all deform 1 xy erate {msg['gamma_dot']!r} remap x",
             f"timestep {msg['dt']!r}", "thermo 0", "run 0"]
    for line in cmds:
        lmp.command(line)
    f = lmp.gather_atoms("f", 1, 3)
    return {"forces": [[f[3 * i], f[3 * i + 1], 0.0] for i in range(n)]}


def run(lmp, steps, post="no"):
    """`run steps`, timed. With its setup (pre yes, a list build and a force evaluation): fix
    deform takes the span of its tilt from the run's setup, and without one it keeps the box
    as it was."""
    t0, c0 = time.perf_counter(), time.process_time()
    lmp.command(f"run {int(steps)} post {post}")
    return {"wall": time.perf_counter() - t0, "cpu": time.process_time() - c0}


def sections(lmp, log, steps):
    """run with post yes; LAMMPS's breakdown ("Pair | min | avg | ...") in seconds."""
    with open(log) as fh:
        fh.seek(0, os.SEEK_END)
        start = fh.tell()
    out = run(lmp, steps, "yes")
    lmp.flush_buffers()
    with open(log) as fh:
        fh.seek(start)
        text = fh.read()
    parts = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.split("|")]
        if len(cells) == 6 and cells[0] and cells[0] != "Section":
            try:
                parts[cells[0].lower()] = float(cells[2])
            except ValueError:
                pass
    out["sections"] = parts
    return out


def main():
    log = os.path.join(tempfile.mkdtemp(), "log.lammps")
    lmp = lammps(cmdargs=["-log", log, "-screen", "none", "-nocite"])
    for line in sys.stdin:
        msg = json.loads(line)
        cmd = msg["cmd"]
        if cmd == "quit":
            break
        if cmd == "setup":
            answer = setup(lmp, msg)
        elif cmd == "run":
            answer = run(lmp, msg["steps"])
        elif cmd == "sections":
            answer = sections(lmp, log, msg["steps"])
        elif cmd == "positions":
            x = lmp.gather_atoms("x", 1, 3)
            answer = {"pos": [[x[3 * i], x[3 * i + 1]] for i in range(len(x) // 3)],
                      "xy": lmp.extract_box()[2]}
        else:
            answer = {"error": f"unknown command {cmd!r}"}
        answer["version"] = lmp.version()
        print(json.dumps(answer), flush=True)
    lmp.close()


if __name__ == "__main__":
    main()
