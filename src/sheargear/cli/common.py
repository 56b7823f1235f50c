"""what the commands share: one-line errors, the config loader, the override options."""

import sys
from importlib import resources

import click

DEMO = "demo.yaml"


def fail(msg, code=2):
    click.echo(f"error: {msg}", err=True)
    sys.exit(code)


def load(config_path, overrides, with_raw=False, hint=None):
    """The checked RunConfig of config_path (None: the embedded demo) with the --set style
    overrides; with_raw: (RunConfig, the mapping it was checked from). Bad input: fail, the
    error followed by hint(error) when that is a text."""
    from sheargear.config import (
        ConfigError,
        load_config,
        load_raw,
        parse_set_option,
    )
    try:
        pairs = [parse_set_option(s) for s in overrides]
        if config_path is None:
            import yaml
            text = resources.files("sheargear").joinpath("data", DEMO).read_text()
            raw = load_raw(yaml.safe_load(text), pairs)
        else:
            raw = load_raw(config_path, pairs)
        cfg = load_config(raw)
    except ConfigError as e:
        more = hint(e) if hint is not None else None
        fail(f"{e}; {more}" if more else str(e))
    return (cfg, raw) if with_raw else cfg


def common_overrides(sets, **options):
    """KEY=VALUE texts of the options given (None: not given), then the --set ones."""
    return [f"{key}={value}" for key, value in options.items() if value is not None] + \
        list(sets)


def override_options(f):
    """--phi, --gamma-dot, --seed and --set: options of every command that reads a config."""
    f = click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
                     help="Override any config key (dotted for nested keys, e.g. "
                          "shape.beta=0.25; values parsed as YAML). Repeatable.")(f)
    f = click.option("--seed", type=int, default=None, help="Seed of the initial state.")(f)
    f = click.option("--gamma-dot", type=float, default=None, help="Strain rate [1/t0].")(f)
    f = click.option("--phi", type=float, default=None, help="Packing fraction.")(f)
    return f


def output_options(f):
    """-o and --threads: options of the commands that run (a check writes nothing)."""
    f = click.option("--threads", type=int, default=None, help="Numba threads (0: all cores).")(f)
    f = click.option("-o", "--output", default=None, help="Output HDF5 file.")(f)
    return f
