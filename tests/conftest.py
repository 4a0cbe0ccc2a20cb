"""Shared fixtures: the stand-in horseshoe tables, each built once per test run (read-only)."""

import pytest

from aarwake.tanker.horseshoe import horseshoe_table


@pytest.fixture(scope="session")
def small_table(tmp_path_factory):
    """A coarse horseshoe table (2.5 m spacing): seconds to build, enough for the CLI, plots and examples."""
    path = tmp_path_factory.mktemp("table") / "small.npz"
    horseshoe_table(path, spacing_m=2.5)
    return path


@pytest.fixture(scope="session")
def horseshoe_path(tmp_path_factory):
    """The default horseshoe table (1.5 m spacing, a finer core), for the FMU's validation."""
    path = tmp_path_factory.mktemp("fmu") / "horseshoe.npz"
    horseshoe_table(path)
    return path
