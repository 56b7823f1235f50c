"""schema: the one table of config keys, and what reads it (the checks, docs/config.md).

Expected values come from interval notation itself (which ends a range holds), from
RunConfig's own fields (the table must name each once), and from the committed reference,
which must be the text the table generates.
"""

import dataclasses
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from sheargear.config import (
    ConfigError,
    RunConfig,
    load_config,
    reference,
    rules,
    schema,
)
from sheargear.config.yamlfile import split_key
from sheargear.kernels import layout

ROOT = Path(__file__).resolve().parents[1]
BASE = {"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 512, "phi": 0.72,
        "gamma_dot": 1e-4, "strain": 100.0, "integrator": "heun"}


def test_docs_config_md_is_the_generated_reference():
    committed = (ROOT / "docs" / "config.md").read_text(encoding="utf-8")
    assert committed == reference.reference_markdown(), (
        "docs/config.md differs from the schema: python -m sheargear.config.reference > "
        "docs/config.md")


def test_the_reference_explains_every_derived_value():
    """docs/config.md has a row for each quantity that `sheargear validate` derives, with its
    unit and meanings (the controller's as well)."""
    from sheargear.config.derived import QUANTITIES
    text = reference.reference_markdown()
    for q in QUANTITIES:
        row = next(line for line in text.splitlines() if line.startswith(f"| `{q.name}` |"))
        assert row.split(" | ")[1] == q.unit
        for meaning in filter(None, (q.meaning, q.controller)):
            assert meaning.replace("<", "\\<") in row


def test_the_reference_module_writes_the_reference():
    res = subprocess.run([sys.executable, "-m", "sheargear.config.reference"], capture_output=True,
                         text=True, env=dict(os.environ, PYTHONPATH=str(ROOT / "src")),
                         check=False)
    assert res.returncode == 0, res.stderr
    assert res.stdout == reference.reference_markdown()


def test_every_runconfig_field_is_one_schema_key():
    fields = [k.field for k in schema.KEYS if k.field]
    assert sorted(fields) == sorted(f.name for f in dataclasses.fields(RunConfig))
    assert len({k.name for k in schema.KEYS}) == len(schema.KEYS)
    # to_dict writes every top-level key (time only for a relaxation; pair_kernel,
    # snapshot_fields, rkc_damping and stability only when set; the last two belong to two
    # schemes)
    chosen = load_config(BASE, [("pair_kernel", "branched"), ("snapshot_fields", ["forces"]),
                                ("integrator", "rkc"), ("dt", None), ("rkc_damping", 5.0)])
    assert set(chosen.to_dict()) == set(schema.TOP_KEYS) - {"time", "stability"}
    measured = load_config(BASE, [("integrator", "adaptive"), ("dt", None),
                                  ("stability", "measured")])
    assert "stability" in measured.to_dict()
    # every key can be named on the command line as it is in the table
    assert all(split_key(k.name) is not None for k in schema.KEYS)


def test_the_reference_names_every_key_shape_and_rule():
    text = reference.reference_markdown()
    for key in schema.KEYS:
        assert f"| `{key.name}` |" in text
    for key in schema.MIXTURE_KEYS:
        assert f"| `mixture[i].{key.name}` |" in text
    for name in schema.SHAPE_DOCS:
        assert f"| `{name}` |" in text
    for rule in (rules.fits_in_memory, rules.box_holds_the_particles, rules.one_run_length,
                 rules.dt_within_stability_bound, rules.strain_per_step_within_bound,
                 rules.step_count_fits):
        assert f"- `{rule.__name__}`" in text


@pytest.mark.parametrize("r, text, inside, outside", [
    (schema.Range(0, 1, True, True), "in (0, 1)", [1e-300, 0.5, 1 - 1e-16], [0.0, 1.0, -1.0]),
    (schema.Range(0, 1, lo_open=True), "in (0, 1]", [1.0, 1e-300], [0.0, 1.0 + 1e-15]),
    (schema.Range(0), ">= 0", [0.0, math.inf], [-1e-300]),
    (schema.Range(1), ">= 1", [1, 2], [0, -5]),
    (schema.Range(0, lo_open=True), "> 0", [5e-324, math.inf], [0.0, -1.0]),
    (schema.Range(hi=2, hi_open=True), "< 2", [1.999, -math.inf], [2, 3]),
])
def test_range_reads_and_holds_as_interval_notation(r, text, inside, outside):
    assert r.text() == text
    assert all(r.holds(x, None) for x in inside)
    assert not any(r.holds(x, None) for x in outside)


def test_ranges_with_bounds_read_their_values_in_a_context():
    cfg = load_config(BASE)
    ctx = schema.Context()
    ctx.values.update(gamma_dot=cfg.gamma_dot, strain=cfg.strain, dt=cfg.dt,
                      integrator=cfg.integrator)
    interval = next(k for k in schema.KEYS if k.name == "sample_interval")
    assert interval.range.text() == "between one step and total"
    # one step of heun at gamma_dot = 1e-4, dt = 0.02: 2e-6 of strain
    assert interval.range.text(ctx) == ("between one step's strain (gamma_dot*dt = 2e-06) and "
                                        "the total strain (100)")
    assert interval.range.holds(2e-6, ctx) and interval.range.holds(100.0, ctx)
    assert not interval.range.holds(1e-6, ctx) and not interval.range.holds(100.1, ctx)
    seed = next(k for k in schema.KEYS if k.name == "seed")
    assert seed.range.text(ctx) == "in [0, 2^63)"
    assert seed.range.holds(2**63 - 1, ctx) and not seed.range.holds(2**63, ctx)


def test_a_new_layout_entry_is_allowed_and_documented_without_a_schema_edit(monkeypatch):
    monkeypatch.setitem(layout.INTEGRATORS, "rkc", 98)
    monkeypatch.setitem(layout.NORMS, "l3", 7)
    assert "'rkc'" in reference.reference_markdown()
    with pytest.raises(ConfigError) as err:
        load_config(BASE, [("integrator", "rk5")])
    assert "'rkc'" in str(err.value)
    assert load_config(BASE, [("integrator", "adaptive"), ("error_norm", "l3")]).error_norm \
        == "l3"


def test_resolved_rows_say_which_keys_were_given():
    given = dict(BASE, snapshot_interval=0, checkpoint={"minutes": 5.0})
    cfg = load_config(given)
    rows = {row[0]: row[1:] for row in reference.resolved_rows(cfg.to_dict(), given)}
    assert "time" not in rows and "checkpoint" not in rows     # a sheared run; a section
    assert rows["phi"] == ("0.72", "", "given")
    assert rows["dt"] == ("0.02", "t0", "default")              # heun's default step
    assert rows["snapshot_interval"] == ("null: none", "strain", "given")
    assert rows["checkpoint.minutes"] == ("5.0", "wall minutes", "given")
    assert rows["checkpoint.strain"][2] == "default"
    assert rows["pair_kernel"] == ("null: auto", "", "default")
