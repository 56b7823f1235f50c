"""Seconds to prepare an initial state (preparation.prepare_state) on one thread, compile
excluded, and what the state leaves: the paper's scenes at N = 512 crosses (phi = 0.85),
N = 1024 rods (0.92) and staples (0.85).

For each scene: random placement at phi (the first rule of prepare_state; its time whether it
places or stalls), the compression from the non-overlapping placement at PHI0 that
prepare_state falls back on (and that phi0 = PHI0 asks for), and the largest and mean overlap
1 - r/D_ij of each state.

Writes benchmarks/results/prepare_states.json and .md.

    python benchmarks/prepare_states.py [--seed 1]
"""

import time

import numba

from common import BIDISPERSE, MONO, machine, machine_line, parser, table, write_result
from sheargear.model import initial, preparation, shapes
from sheargear.model.simulation import Simulation
from sheargear.model.system import System

SCENES = [("cross beta = 0.25", shapes.cross(4.0, beta=0.25), MONO, 512, 0.85),
          ("cross beta = 0.5", shapes.cross(4.0, beta=0.5), MONO, 512, 0.85),
          ("cross beta = 1", shapes.cross(4.0, beta=1.0), MONO, 512, 0.85),
          ("rod", shapes.rod(4.0), BIDISPERSE, 1024, 0.92),
          ("staple", shapes.staple(4.0), MONO, 1024, 0.85)]


def overlaps(system, pos):
    """(largest, mean) of 1 - r/D_ij over the contacting arm pairs."""
    c = Simulation(system, gamma_dot=0.0, pos=pos).contacts()
    ov = 1.0 - c.r / (0.5 * (system.D[c.i] + system.D[c.j]))
    return float(ov.max()), float(ov.mean())


def main():
    ap = parser(__doc__)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    numba.set_num_threads(1)
    # compile (or load) every kernel the preparation uses, thinned relaxations included
    warm = System(shapes.staple(4.0), MONO, N=32, phi=0.8)
    preparation.prepare_state(warm, 1, phi0=preparation.PHI0)
    rows = []
    for name, shape, mixture, N, phi in SCENES:
        system = System(shape, mixture, N=N, phi=phi)
        t = time.perf_counter()
        try:
            pos = initial.random_state(system, args.seed)
            placed = "placed"
        except initial.PlacementError as e:
            pos, placed = None, f"stalled ({e.reason})"
        t_random = time.perf_counter() - t
        start = System(shape, mixture, N=N, phi=preparation.PHI0)
        t = time.perf_counter()
        pos0 = initial.random_state(start, args.seed, clearance=1.0)
        squeezed, stats = preparation.compress(system, pos0, start.L)
        t_compress = time.perf_counter() - t
        row = dict(scene=name, N=N, phi=phi, random=placed, random_s=round(t_random, 2),
                   compress_s=round(t_compress, 2), steps=stats["steps"],
                   rejected=stats["rejected"], width=stats["width"],
                   prepare_state_s=round(t_random + (0.0 if pos is not None else t_compress), 2))
        row["compressed_overlap_max"], row["compressed_overlap_mean"] = (
            round(v, 3) for v in overlaps(system, squeezed))
        if pos is not None:
            row["random_overlap_max"], row["random_overlap_mean"] = (
                round(v, 3) for v in overlaps(system, pos))
        rows.append(row)
        print(row, flush=True)
    result = {"machine": machine(), "threads": 1, "seed": args.seed, "rows": rows}
    write_result("prepare_states", result, markdown(result), args.out)


def markdown(res):
    lines = [f"# Preparing initial states (preparation.prepare_state, seed {res['seed']}, "
             "1 thread)", "", machine_line(res["machine"]) + " Random placement at phi (the "
             "first rule of prepare_state), and the compression from a non-overlapping "
             f"placement at phi0 = {preparation.PHI0} that it falls back on where placement "
             "stalls; seconds, compile excluded, and the overlaps 1 - r/D_ij the states leave.",
             "", f"Regenerate: `python benchmarks/prepare_states.py --seed {res['seed']}`.", ""]
    rows = []
    for r in res["rows"]:
        rnd = (f"{r['random_overlap_max']} / {r['random_overlap_mean']}"
               if "random_overlap_max" in r else "-")
        rows.append([r["scene"], r["N"], r["phi"], r["random"], r["random_s"], r["compress_s"],
                     f"{r['steps']} ({r['rejected']})", f"{r['width']:g}", r["prepare_state_s"],
                     f"{r['compressed_overlap_max']} / {r['compressed_overlap_mean']}", rnd])
    lines += table(["scene", "N", "phi", "random placement", "s", "compression from phi0, s",
                    "box steps (rejected)", "final width", "prepare_state, s",
                    "largest / mean overlap, compressed", "random"], rows)
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
