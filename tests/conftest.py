"""Shared fixtures, each built once per test run and read-only: the stand-in horseshoe tables and the FMUs.

Every FMU a test module would otherwise build for itself from the shipped table (the pythonfmu FMUs,
the native single-point and loads FMUs in FMI 2.0 and 3.0, the shipped table exported to ``.awt``) is
built here on first use and shared: the fixtures hand out a function of the build's arguments
(``native_point_fmu(fmi_version)``, ``native_loads_fmu(receiver, fmi_version)``, ...), so a session
builds each distinct FMU once. A test that needs an FMU built its own way (another table, a prefixed
build, cmake against the compiler call) keeps its own build. Tests must not write into these FMUs'
folders: unzip or copy into a folder of their own.
"""

import shutil
from pathlib import Path

import pytest

from aarwake.tanker.horseshoe import horseshoe_table

ROOT = Path(__file__).resolve().parent.parent
#: the receivers the shared loads FMUs are built for: name -> its geometry file
RECEIVERS = {"tornado": ROOT / "aarwake/aircraft/tornado.toml", "c130": ROOT / "aarwake/aircraft/c130.toml"}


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


def _built_once(build):
    """build(folder, *key) -> path, called once per distinct key in a folder of its own; skips without the table."""
    from aarwake.shipped import default_table_path

    done = {}

    def get(folder, *key):
        if not default_table_path().is_file():
            pytest.skip("the shipped table is not checked out")
        if key not in done:
            where = folder / "-".join(str(k) for k in key) if key else folder
            done[key] = build(where, *key)
        return done[key]

    return get


def _needs_cc():
    if shutil.which("cc") is None:
        pytest.skip("no C compiler 'cc' on PATH: the native FMU cannot be built")


@pytest.fixture(scope="session")
def pythonfmu_fmu(tmp_path_factory):
    """The pythonfmu single-point FMU (AARWake.fmu) of the shipped table: its path."""
    from aarwake.fmus.build import build_fmu

    get = _built_once(lambda folder: build_fmu(None, folder / "AARWake.fmu"))
    return get(tmp_path_factory.mktemp("shared_pythonfmu"))


@pytest.fixture(scope="session")
def pythonfmu_loads_fmu(tmp_path_factory):
    """receiver ("tornado", "c130") -> the pythonfmu loads FMU (AARWakeLoads.fmu) of it in the shipped table."""
    from aarwake.fmus.loads import build_loads_fmu

    folder = tmp_path_factory.mktemp("shared_pythonfmu_loads")
    get = _built_once(lambda where, receiver: build_loads_fmu(RECEIVERS[receiver], None, where / "AARWakeLoads.fmu"))
    return lambda receiver="tornado": get(folder, receiver)


@pytest.fixture(scope="session")
def native_point_fmu(tmp_path_factory):
    """fmi_version (2, 3) -> the native single-point FMU (AARWakeNative.fmu) of the shipped table."""
    from aarwake.fmus import native

    folder = tmp_path_factory.mktemp("shared_native")
    get = _built_once(
        lambda where, version: native.build_native_fmu(None, where / "AARWakeNative.fmu", fmi_version=version)
    )

    def fmu(fmi_version=2):
        _needs_cc()
        return get(folder, fmi_version)

    return fmu


@pytest.fixture(scope="session")
def native_loads_fmu(tmp_path_factory):
    """(receiver, fmi_version) -> the native loads FMU (AARWakeLoadsNative.fmu) of it in the shipped table."""
    from aarwake.fmus import native_loads

    folder = tmp_path_factory.mktemp("shared_native_loads")
    get = _built_once(
        lambda where, receiver, version: native_loads.build_native_loads_fmu(
            RECEIVERS[receiver], None, where / "AARWakeLoadsNative.fmu", fmi_version=version
        )
    )

    def fmu(receiver="tornado", fmi_version=2):
        _needs_cc()
        return get(folder, receiver, fmi_version)

    return fmu


@pytest.fixture(scope="session")
def receiver_lattices(tmp_path_factory):
    """name -> (the receiver's .awl lattice file in the shipped table, the runtime's ReceiverLattice) of both receivers."""
    from aarwake.runtime.table import load_table
    from aarwake.shipped import default_table_path
    from test_native_loads import write_lattices

    if not default_table_path().is_file():
        pytest.skip("the shipped table is not checked out")
    return write_lattices(load_table(default_table_path()), tmp_path_factory.mktemp("shared_lattices"))


@pytest.fixture(scope="session")
def shipped_awt(tmp_path_factory):
    """landmarks (None: computed, False: none) -> the shipped table written as a native ``.awt`` file."""
    from aarwake.fmus import awt
    from aarwake.runtime.table import load_table
    from aarwake.shipped import default_table_path

    folder = tmp_path_factory.mktemp("shared_awt")

    def write(where, landmarks):
        where.mkdir(parents=True, exist_ok=True)
        return awt.write_binary_table(load_table(default_table_path()), where / "wake_table.awt", landmarks=landmarks)

    get = _built_once(write)
    return lambda landmarks=None: get(folder, landmarks)
