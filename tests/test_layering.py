"""the package's layers: imports run one way, from kernels up to the command line.

kernels -> model -> config -> analysis -> runs -> sweep -> viz -> cli: a module may import
modules of its own layer and of the layers before it, never after (ARCHITECTURE.md). Also: no
import cycle between modules, no private name imported from another module, matplotlib only in
viz, and reading a config imports no numba.
"""

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "src" / "sheargear"
LAYERS = ("kernels", "model", "config", "analysis", "runs", "sweep", "viz", "cli")
# top-level modules: _startup (runs first) and _version import nothing of the package; the
# package itself and __main__ stand above every layer (the public API, the command line)
TOP = {"sheargear._startup": -1, "sheargear._version": -1, "sheargear": len(LAYERS),
       "sheargear.__main__": len(LAYERS)}


def _is_module(dotted):
    p = ROOT.parent.joinpath(*dotted.split("."))
    return p.with_suffix(".py").exists() or (p / "__init__.py").exists()


def module_name(path):
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(path):
    """(imported sheargear module, [names], line) for every import statement of the file,
    at any depth (imports inside functions count: they run too)."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(a.name, [], node.lineno) for a in node.names
                    if a.name.startswith("sheargear")]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if not mod.startswith("sheargear"):
                continue
            names = [a.name for a in node.names]
            # "from sheargear.kernels import layout": the names may be modules themselves
            subs = [n for n in names if _is_module(f"{mod}.{n}")]
            out.append((mod, [n for n in names if n not in subs], node.lineno))
            out += [(f"{mod}.{n}", [], node.lineno) for n in subs]
    return out


def layer(module):
    if module in TOP:
        return TOP[module]
    return LAYERS.index(module.split(".")[1])


MODULES = {module_name(p): p for p in ROOT.rglob("*.py")}


def edges():
    return [(m, imp, names, line) for m, p in MODULES.items() for imp, names, line in imports(p)]


def back_edges(graph):
    """Imports that point to a later layer."""
    return [(m, imp, line) for m, imp, _, line in graph
            if imp in MODULES and layer(imp) > layer(m)]


def cycles(graph):
    """Every module that can reach itself through imports (a cycle), as the smallest set."""
    nxt = {}
    for m, imp, _, _ in graph:
        # a package's own __init__ is run by every import of its modules: not an edge back
        if imp in MODULES and imp != m and not m.startswith(imp + "."):
            nxt.setdefault(m, set()).add(imp)
    found = set()
    for start in nxt:
        seen, stack = set(), list(nxt[start])
        while stack:
            x = stack.pop()
            if x == start:
                found.add(start)
                break
            if x not in seen:
                seen.add(x)
                stack += nxt.get(x, ())
    return sorted(found)


def test_every_module_is_in_a_layer():
    assert {m for m in MODULES if m not in TOP and m.split(".")[1] not in LAYERS} == set()


def test_imports_run_one_way():
    assert back_edges(edges()) == []


def test_kernels_import_only_kernels_and_layout_imports_nothing():
    for m, imp, _, line in edges():
        if m.startswith("sheargear.kernels"):
            assert imp.startswith("sheargear.kernels"), (m, imp, line)
    tree = ast.parse((ROOT / "kernels" / "layout.py").read_text())
    assert not [n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))]


def test_no_import_cycles():
    assert cycles(edges()) == []


def test_no_private_name_is_imported_from_another_module():
    private = [(m, imp, n, line) for m, imp, names, line in edges() for n in names
               if n.startswith("_") and not n.startswith("__")]
    assert private == []


def test_matplotlib_only_in_viz():
    for m, p in MODULES.items():
        for node in ast.walk(ast.parse(p.read_text())):
            mods = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                    [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            if any(x.split(".")[0] == "matplotlib" for x in mods):
                assert m.startswith("sheargear.viz"), (m, node.lineno)


def test_the_checks_see_a_back_edge_and_a_cycle():
    """The checkers themselves, on a made-up graph: a kernel importing the model is a back
    edge, two modules importing each other a cycle."""
    fake = [("sheargear.kernels.box", "sheargear.model.system", [], 1),
            ("sheargear.model.system", "sheargear.model.shapes", [], 1),
            ("sheargear.model.shapes", "sheargear.model.system", [], 1)]
    assert back_edges(fake) == [("sheargear.kernels.box", "sheargear.model.system", 1)]
    assert cycles(fake) == ["sheargear.model.shapes", "sheargear.model.system"]


DEMO = Path(__file__).resolve().parents[1] / "configs" / "demo.yaml"


@pytest.mark.parametrize("code", [
    f"import sheargear.config as c; c.load_config({str(DEMO)!r})",
    "import sheargear; sheargear.load_config",
    "import sheargear.config.reference as r; r.reference_markdown()",
    "from sheargear.cli import main",
    # validate reads and explains a config: numba only with --estimate
    ("from click.testing import CliRunner; from sheargear.cli import main; "
     f"r = CliRunner().invoke(main, ['validate', {str(DEMO)!r}]); assert r.exit_code == 0, r.output"),
])
def test_reading_a_config_loads_no_numba(code):
    code += "; import sys; assert 'numba' not in sys.modules, sorted(m for m in sys.modules if m.startswith('sheargear'))"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=str(ROOT.parent)))
    assert res.returncode == 0, res.stderr


def test_importing_the_kernels_leaves_numbas_cache_settings_alone(tmp_path):
    """sheargear's kernels are cached in a folder of their own; numba's configuration, and
    where it caches other code, stay as they were."""
    (tmp_path / "user_code.py").write_text(
        "import numba\n\n@numba.njit(cache=True)\ndef f(x):\n    return x + 1\n")
    code = ("import numba; before = numba.config.CACHE_DIR\n"
            "from sheargear.kernels import contacts, jit\n"
            "import user_code\n"
            "assert numba.config.CACHE_DIR == before, numba.config.CACHE_DIR\n"
            "ours = contacts.pair_extras._cache._cache_path\n"
            "theirs = user_code.f._cache._cache_path\n"
            "assert ours.startswith(jit.kernel_cache_dir()), ours\n"
            "assert not theirs.startswith(jit.kernel_cache_dir()), theirs\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT.parent), str(tmp_path)]))
    env.pop("NUMBA_CACHE_DIR", None)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         cwd=tmp_path)
    assert res.returncode == 0, res.stderr


@pytest.mark.parametrize("env,want", [({}, "1000"), ({"GOMP_SPINCOUNT": "50000"}, "50000"),
                                      ({"OMP_WAIT_POLICY": "PASSIVE"}, None)])
def test_the_openmp_threads_spin_briefly_unless_the_user_sets_their_wait(env, want):
    """Importing the kernels sets libgomp's spin count in the C environment that libgomp reads
    when the first parallel kernel loads it (docs/performance.md: a step on a busy machine),
    and leaves a user's own GOMP_SPINCOUNT or OMP_WAIT_POLICY alone."""
    code = ("import ctypes\nfrom sheargear.kernels import jit\n"
            "getenv = ctypes.CDLL(None).getenv\ngetenv.restype = ctypes.c_char_p\n"
            "v = getenv(b'GOMP_SPINCOUNT')\nprint(v.decode() if v else None)\n")
    run_env = {k: v for k, v in os.environ.items()
               if k not in ("GOMP_SPINCOUNT", "OMP_WAIT_POLICY")}
    run_env.update(env, PYTHONPATH=str(ROOT.parent))
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=run_env)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == str(want)
