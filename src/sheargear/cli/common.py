"""what the commands share: one-line errors, the config loader, the override options."""

import sys
from importlib import resources

import click

DEMO = "demo.yaml"


def fail(msg, code=2):
    click.echo(f"error: {msg}", err=True)
    sys.exit(code)


def load(config_path, overrides):
    from sheargear.run.config import ConfigError, load_config, parse_set_option
    try:
        pairs = [parse_set_option(s) for s in overrides]
        if config_path is None:
            import yaml
            text = resources.files("sheargear").joinpath("data", DEMO).read_text()
            return load_config(yaml.safe_load(text), pairs)
        return load_config(config_path, pairs)
    except ConfigError as e:
        fail(str(e))


def common_overrides(phi, gamma_dot, seed, output, threads, sets):
    pairs = []
    for key, value in (("phi", phi), ("gamma_dot", gamma_dot), ("seed", seed),
                       ("output", output), ("threads", threads)):
        if value is not None:
            pairs.append(f"{key}={value}")
    return pairs + list(sets)


def override_options(f):
    f = click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
                     help="Override any config key (dotted for nested keys, e.g. "
                          "shape.beta=0.25; values parsed as YAML). Repeatable.")(f)
    f = click.option("--threads", type=int, default=None, help="Numba threads (0: all cores).")(f)
    f = click.option("-o", "--output", default=None, help="Output HDF5 file.")(f)
    f = click.option("--seed", type=int, default=None, help="Seed of the initial state.")(f)
    f = click.option("--gamma-dot", type=float, default=None, help="Strain rate [1/t0].")(f)
    f = click.option("--phi", type=float, default=None, help="Packing fraction.")(f)
    return f
