"""docs/performance.md, assembled from the result files in benchmarks/results.

Each study's section is the text its own script renders from its stored result (its
`markdown`, or for the studies whose result files hold many tables, its `summary`), so the
document says what the results say and nothing else. Run it after a benchmark has written
new results; --check only compares (exit 1 if the document differs).

    python benchmarks/report.py [--check]
"""

import argparse
import importlib.util
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "results")
DOC = os.path.join(os.path.dirname(HERE), "docs", "performance.md")

# (result name, script under benchmarks/, the function that renders its section)
SPEED = [("throughput", "throughput.py", "markdown"),
         ("disks_vs_lammps", "studies/disks_vs_lammps.py", "markdown"),
         ("two_threads", "two_threads.py", "markdown"),
         ("busy_machine", "busy_machine.py", "markdown"),
         ("scaling", "scaling.py", "markdown"),
         ("stages", "stages.py", "markdown"),
         ("branch_predictor", "branch_predictor.py", "markdown"),
         ("compile_cache", "compile_cache.py", "markdown"),
         ("prepare_states", "prepare_states.py", "markdown")]
STUDIES = [("speed_vs_error", "studies/speed_vs_error.py", "summary"),
           ("default_vs_paper", "studies/default_vs_paper.py", "summary"),
           ("budget", "studies/budget.py", "markdown"),
           ("rkc_cost", "studies/rkc_cost.py", "markdown"),
           ("rkc_vs_default", "studies/rkc_vs_default.py", "markdown"),
           ("error_norms", "studies/error_norms.py", "markdown"),
           ("heun_bias", "studies/heun_bias.py", "markdown"),
           ("coupled_bias", "studies/coupled_bias.py", "markdown"),
           ("coupled_bias_shapes", "studies/coupled_bias.py", "markdown"),
           ("coupled_bias_beta0.25", "studies/coupled_bias.py", "markdown"),
           ("coupled_bias_rods", "studies/coupled_bias.py", "markdown"),
           ("coupled_bias_rods_1e-4", "studies/coupled_bias.py", "markdown"),
           ("coupled_bias_rods_0.7", "studies/coupled_bias.py", "markdown"),
           ("coupled_bias_staples", "studies/coupled_bias.py", "markdown"),
           ("coupled_bias_disks", "studies/coupled_bias.py", "markdown"),
           ("coupled_bias_1e-6", "studies/coupled_bias.py", "markdown"),
           ("sampled_rotation", "studies/sampled_rotation.py", "markdown"),
           ("slow_rate_point", "studies/slow_rate_point.py", "markdown")]

INTRO = """\
# Performance

The figures below are the stored results of the scripts in `benchmarks/` (every number is in
`benchmarks/results/`); this file is generated from them by `python benchmarks/report.py`.
Each section names the machine it was measured on and the command that measures it again.
The development machine is a shared virtual machine with 2 cores, whose speed drifts from
hour to hour: the scripts keep the best of interleaved repetitions, take every ratio from
one run, and record the CPU time the hypervisor stole meanwhile.

- Speed: `benchmarks/*.py`, micro-benchmarks of the engine (throughput, threads, scaling
  with N, the step's stages, compilation, state preparation), and
  `benchmarks/studies/disks_vs_lammps.py`, the disk path against LAMMPS on the same scene.
- Accuracy and cost: `benchmarks/studies/*.py`, what the integration schemes cost against
  what they change in the physics.
"""


def importable():
    """Put benchmarks/ on the import path, where the scripts find common."""
    if HERE not in sys.path:
        sys.path.insert(0, HERE)


def load(script):
    """The benchmark module at benchmarks/<script>, imported from its file."""
    importable()
    name = "benchmark_" + os.path.splitext(os.path.basename(script))[0]
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, os.path.join(HERE, script))
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


def section(name, script, renderer, results):
    """A study's section: its rendered result with headings one level down."""
    importable()
    from common import load_result
    result = load_result(name, results)
    if result is None:
        text = (f"# {name}\n\nNo stored result: run `python benchmarks/{script}`, then "
                "`python benchmarks/report.py`.\n")
    else:
        text = getattr(load(script), renderer)(result)
    head, _, body = text.rstrip("\n").partition("\n")
    lines = [head, "", f"Stored result: `benchmarks/results/{name}.json`.", *body.split("\n")]
    return "\n".join("##" + line if line.startswith("#") else line for line in lines)


def render(results=RESULTS):
    """The text of docs/performance.md from the result files in results."""
    parts = [INTRO, "## Speed"]
    parts += [section(*s, results) for s in SPEED]
    parts += ["## Accuracy and cost"]
    parts += [section(*s, results) for s in STUDIES]
    return "\n\n".join(p.rstrip("\n") for p in parts) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true",
                    help="compare only: exit 1 if docs/performance.md differs")
    args = ap.parse_args()
    text = render()
    if args.check:
        with open(DOC) as f:
            same = f.read() == text
        print(f"{DOC}: " + ("up to date" if same else "differs from the results; run "
                            "python benchmarks/report.py"))
        sys.exit(0 if same else 1)
    os.makedirs(os.path.dirname(DOC), exist_ok=True)
    with open(DOC, "w") as f:
        f.write(text)
    print(f"wrote {DOC}")


if __name__ == "__main__":
    main()
