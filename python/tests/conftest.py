"""Shared fixtures of the meniscus test suite."""

import os
import pathlib
import shutil

import pytest

import meniscus

ROOT = pathlib.Path(__file__).resolve().parents[2]

# A particle scenario small enough for a few steps in a test: a 2D square of liquid in a
# periodic box (drop-2d), to a fixed number of steps.
SMALL = """
name = "small"
description = "a 2D square of liquid, a few steps"
dim = 2

[domain]
lo = [0.0, 0.0]
hi = [6.0, 6.0]
periodic = [true, true]

[eos]
kt = 0.08
attraction = 0.0075
covolume = 0.017

[time]
steps = 6
dt = 0.02

[output]
snapshot_every = 1000
vtu = false
png = false

[[kinds]]
name = "liquid"
viscosity = 1.0
mobile = true

[[interactions]]
between = ["liquid", "liquid"]
strength = 0.003

[[particles]]
kind = "liquid"
fill = "lattice"
spacing = 0.15
velocity = [0.01, -0.02]
shape = { type = "box", lo = [1.5, 1.5], hi = [4.5, 4.5] }
"""


@pytest.fixture
def small():
    """The small particle scenario."""
    return meniscus.Scenario.from_toml(SMALL)


def meniscus_binary():
    """The `meniscus` command built by cargo, if there is one (MENISCUS_BIN, or the root's
    target folders). Under CI it must exist."""
    given = os.environ.get("MENISCUS_BIN")
    if given:
        return given
    for profile in ("release", "debug"):
        for target in (os.environ.get("CARGO_TARGET_DIR"), str(ROOT / "target")):
            if target and (pathlib.Path(target) / profile / "meniscus").is_file():
                return str(pathlib.Path(target) / profile / "meniscus")
    return shutil.which("meniscus")


@pytest.fixture
def cli():
    """The `meniscus` command; skipped without one, except under CI (where it is a failure)."""
    b = meniscus_binary()
    if b is None:
        if os.environ.get("CI"):
            pytest.fail("no `meniscus` binary (set MENISCUS_BIN): the CLI comparison needs it")
        pytest.skip("no `meniscus` binary (set MENISCUS_BIN or cargo build -p meniscus)")
    return b
