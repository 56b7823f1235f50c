"""snapshot_fields: per-particle force, torque and contact number, and the contact list,
stored with every snapshot. They are the force evaluation at the snapshot's positions
(recomputed here through the Simulation API), measuring them never changes the trajectory,
the contact list and the per-particle fields agree (z and F summed from the list), and they
survive a resume and an extension bit for bit."""

import pytest
from click.testing import CliRunner

from sheargear.cli import main
from sheargear.config import ConfigError, load_config

BASE = {"shape": {"name": "cross", "alpha": 4.0, "beta": 0.5}, "N": 24, "phi": 0.6,
        "gamma_dot": 0.01, "dt": 0.02, "integrator": "heun", "strain": 0.3,
        "transient": 0.05, "sample_interval": 0.01, "snapshot_interval": 0.05, "seed": 2}


# ----------------------------------------------------------------------------------------------
# the config key
# ----------------------------------------------------------------------------------------------

def test_snapshot_fields_default_and_order():
    assert load_config(BASE).snapshot_fields == ()
    assert "snapshot_fields" not in load_config(BASE).to_dict()
    cfg = load_config(dict(BASE, snapshot_fields=["contacts", "forces", "contacts"]))
    assert cfg.snapshot_fields == ("forces", "contacts")
    assert load_config(cfg.to_dict()) == cfg
    assert load_config(dict(BASE, snapshot_fields=None)).snapshot_fields == ()


@pytest.mark.parametrize("value, words", [
    (["force"], "did you mean 'forces'?"),
    ("forces", "must be a list of 'forces', 'contacts'"),
    ([3], "3 is not one of them"),
])
def test_bad_snapshot_fields(value, words):
    with pytest.raises(ConfigError) as e:
        load_config(dict(BASE, snapshot_fields=value))
    assert e.value.key == "snapshot_fields" and words in str(e.value)
    assert "\n" not in str(e.value)


def test_snapshot_fields_need_snapshots():
    with pytest.raises(ConfigError, match="set snapshot_interval"):
        load_config(dict(BASE, snapshot_fields=["forces"], snapshot_interval=0))


def test_bad_snapshot_fields_exit_2(tmp_path):
    import yaml
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(dict(BASE, snapshot_fields=["torques"])))
    res = CliRunner().invoke(main, ["validate", str(path)])
    assert res.exit_code == 2
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].count("snapshot_fields = ['torques']") == 1
    assert "'forces', 'contacts'" in lines[0]
