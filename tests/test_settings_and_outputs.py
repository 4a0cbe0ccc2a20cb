"""Honest inputs and safe outputs: unknown settings refused, no file replaced without --force, true FMU advice."""

import hashlib
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from aarwake.cli import describe_table, main
from aarwake.errors import GeometryError, TankerError
from aarwake.lattice.geometry import load_aircraft
from aarwake.runtime.naming import condition_in_name, name_disagreement, table_file_name
from aarwake.runtime.table import load_table
from aarwake.shipped import default_receiver_path, default_table_path, default_tanker_path
from aarwake.tanker.model import load_tanker
from aarwake.tanker.tablegen import parse_overrides, read_tanker

ROOT = Path(__file__).resolve().parents[1]
#: a coarse regeneration (seconds), as test_cli.py's
COARSE = [
    "--set=planform.n_span_per_side=6",
    "--set=wake.step_mean_chords=2.0",
    "--set=wake.rollup_spans=3.5",
    "--set=grid.x_spans=[-3.0, -0.5]",
    "--set=grid.h_fine_y_m=3.0",
    "--set=grid.h_fine_z_m=3.0",
    "--set=grid.h_x_upstream_m=20.0",
    "--set=grid.h_x_downstream_m=30.0",
    "--accuracy",
    "0",
    "--quiet",
]


def _error_line(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def _digests(folder):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(Path(folder).iterdir()) if p.is_file()}


# ---------------------------------------------------------------------- unknown keys
@pytest.mark.parametrize(
    "item, key, near",
    [
        ("flight.cl=0.30", "'cl'", "did you mean 'CL'?"),
        ("flight.mack=0.5", "'mack'", "did you mean 'mach'?"),
        ("planform.spn_m=40", "'spn_m'", "did you mean 'span_m'?"),
        ("flite.CL=0.42", "[flite]", "did you mean 'flight'?"),
        ("grid.h_fine_y=0.6", "'h_fine_y'", "did you mean 'h_fine_y_m'?"),
        ("wake.rolup_spans=3", "'rolup_spans'", "did you mean 'rollup_spans'?"),
    ],
)
def test_a_misspelt_override_is_refused_naming_the_key_and_the_closest_match(item, key, near):
    with pytest.raises(TankerError) as info:
        read_tanker(default_tanker_path(), parse_overrides([item]))
    message = str(info.value)
    assert key in message and near in message and "--set" in message and str(default_tanker_path()) in message


def test_an_override_given_twice_with_two_values_is_refused():
    with pytest.raises(TankerError, match="given twice"):
        parse_overrides(["flight.CL=0.3", "flight.CL=0.4"])
    assert parse_overrides(["flight.CL=0.3", "flight.CL=0.3"]) == {"flight": {"CL": 0.3}}


def test_a_misspelt_override_stops_the_command_before_anything_is_written(tmp_path, capsys):
    out = tmp_path / "t.npz"
    assert main(["regenerate", "--set", "flight.cl=0.30", "-o", str(out)]) == 2
    line = _error_line(capsys)
    assert "'cl'" in line and "did you mean 'CL'?" in line and "mach, CL, altitude_m" in line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "table, old, new, key, near",
    [
        ("flight", "\nCL = ", "\ncl = ", "'cl'", "'CL'"),
        ("flight", "\nmach = ", "\nmack = ", "'mack'", "'mach'"),
        ("planform", "\nspan_m = ", "\nspn_m = ", "'spn_m'", "'span_m'"),
        ("flight", "\n[flight]", "\n[flite]", "[flite]", "'flight'"),
        ("grid", "\nh_fine_y_m = ", "\nh_fine_y = ", "'h_fine_y'", "'h_fine_y_m'"),
    ],
)
def test_a_misspelt_key_in_the_tanker_file_is_refused(tmp_path, table, old, new, key, near):
    text = default_tanker_path().read_text()
    assert old in text
    path = tmp_path / "my_tanker.toml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(TankerError) as info:
        load_tanker(path)
    message = str(info.value)
    assert str(path) in message and key in message and f"did you mean {near}?" in message


def test_a_field_outside_any_table_is_refused(tmp_path):
    path = tmp_path / "my_tanker.toml"
    path.write_text("CL = 0.42\n" + default_tanker_path().read_text())
    with pytest.raises(TankerError, match="field 'CL' stands outside any table"):
        load_tanker(path)


def test_a_tanker_file_with_two_wings_is_refused(tmp_path):
    receiver = default_receiver_path().read_text()
    path = tmp_path / "two_wings.toml"
    path.write_text(default_tanker_path().read_text() + "\n" + receiver[receiver.index("[[surfaces]]") :])
    with pytest.raises(TankerError, match=r"both \[planform\] and \[aircraft\]/\[\[surfaces\]\]"):
        load_tanker(path)


@pytest.mark.parametrize(
    "old, new, key, near",
    [
        ("\nmass_kg = ", "\nmas_kg = ", "'mas_kg'", "'mass_kg'"),
        ("\nn_span = ", "\nn_spam = ", "'n_spam'", "'n_span'"),
        (" chord_m = ", " chord = ", "'chord'", "'chord_m'"),
        ("\n[[surfaces]]", "\n[airkraft]\nx = 1\n\n[[surfaces]]", "[airkraft]", "'aircraft'"),
    ],
)
def test_a_misspelt_key_in_the_receiver_file_is_refused(tmp_path, old, new, key, near):
    text = default_receiver_path().read_text()
    assert old in text
    path = tmp_path / "my_receiver.toml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(GeometryError) as info:
        load_aircraft(path)
    message = str(info.value)
    assert str(path) in message and key in message and f"did you mean {near}?" in message


# ---------------------------------------------------------------------- outputs
def test_regenerate_without_o_writes_the_named_table_here_and_never_the_shipped_one(tmp_path, monkeypatch, capsys):
    shipped = _digests(default_table_path().parent)
    monkeypatch.chdir(tmp_path)
    args = ["regenerate", *COARSE, "--set", "flight.mach=0.5", "--set", "flight.CL=0.42"]
    assert main(args) == 0
    made = tmp_path / table_file_name("vc10", 0.5, 0.42)
    assert made.name == "vc10_m0500_cl0420.npz"
    assert f"wrote {made}" in capsys.readouterr().out
    meta = load_table(made).meta
    assert (meta["mach"], meta["CL"]) == (0.5, 0.42)
    assert _digests(default_table_path().parent) == shipped
    assert sorted(p.name for p in tmp_path.iterdir()) == [made.name]
    # the same run again: refused, naming the file and --force, the file untouched
    before = made.read_bytes()
    assert main(args) == 2
    line = _error_line(capsys)
    assert str(made) in line and "--force" in line
    assert made.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == [made.name]


def test_regenerate_onto_the_shipped_table_needs_force(capsys):
    shipped = default_table_path()
    if not shipped.is_file():
        pytest.skip("the shipped table is not there")
    digest = hashlib.sha256(shipped.read_bytes()).hexdigest()
    assert main(["regenerate", "-o", str(shipped), *COARSE]) == 2
    line = _error_line(capsys)
    assert str(shipped) in line and "--force" in line
    assert hashlib.sha256(shipped.read_bytes()).hexdigest() == digest
    assert not list(shipped.parent.glob("*.part"))


def test_regenerate_without_o_refuses_to_add_a_table_to_the_shipped_folder(monkeypatch, capsys):
    before = _digests(default_table_path().parent)
    monkeypatch.chdir(default_table_path().parent)
    assert main(["regenerate", *COARSE, "--set", "flight.CL=0.40"]) == 2
    assert "-o" in _error_line(capsys)
    assert _digests(default_table_path().parent) == before


def test_force_replaces_a_table(tmp_path, capsys):
    out = tmp_path / "t.npz"
    out.write_bytes(b"not mine")
    assert main(["regenerate", "-o", str(out), *COARSE]) == 2
    assert out.read_bytes() == b"not mine"
    capsys.readouterr()
    assert main(["regenerate", "-o", str(out), "--force", *COARSE]) == 0
    assert load_table(out).meta["mach"] == 0.544


@pytest.mark.slow
def test_plot_refuses_to_replace_a_file_without_force_but_replaces_build_outputs(tmp_path, monkeypatch, capsys):
    out = tmp_path / "plots"
    assert main(["plot", "--which", "axes", "--out-dir", str(out)]) == 0
    png = out / "axes_and_signs.png"
    before = png.read_bytes()
    capsys.readouterr()
    assert main(["plot", "--which", "axes", "--out-dir", str(out)]) == 2
    line = _error_line(capsys)
    assert str(png) in line and "--force" in line and png.read_bytes() == before
    assert main(["plot", "--which", "axes", "--out-dir", str(out), "--force"]) == 0
    monkeypatch.chdir(tmp_path)
    assert main(["plot", "--which", "axes", "--out-dir", "build"]) == 0
    assert main(["plot", "--which", "axes", "--out-dir", "build"]) == 0  # build/ holds build outputs


def test_study_and_build_fmu_refuse_an_existing_output(tmp_path, small_table, capsys):
    study = tmp_path / "study"
    study.mkdir()
    (study / "study.json").write_text("{}")
    assert main(["study", "--table", str(small_table), "--quick", "-o", str(study)]) == 2
    assert str(study / "study.json") in _error_line(capsys)
    assert (study / "study.json").read_text() == "{}"
    fmu = tmp_path / "mine.fmu"
    fmu.write_bytes(b"x")
    assert main(["build-fmu", "--table", str(small_table), "-o", str(fmu)]) == 2
    assert "--force" in _error_line(capsys) and fmu.read_bytes() == b"x"


# ---------------------------------------------------------------------- the name and the meta
@pytest.fixture(scope="module")
def conditioned_table(tmp_path_factory, small_table):
    """The small stand-in table with a flight condition in its meta (the stand-in has none)."""
    from aarwake.files import save_table

    table = load_table(small_table)
    table.meta.update(mach=0.544, CL=0.335, altitude_m=3048.0)
    return save_table(table, tmp_path_factory.mktemp("conditioned") / "stand_in.npz")


def test_the_naming_rule_round_trips_and_a_wrong_name_is_warned_about(tmp_path, conditioned_table):
    small_table = conditioned_table
    assert condition_in_name(table_file_name("kc135", 0.7, 0.5)) == (0.7, 0.5)
    meta = load_table(small_table).meta
    right = table_file_name("t", meta["mach"], meta["CL"])
    assert name_disagreement(right, meta) is None and name_disagreement("mine.npz", meta) is None
    wrong = tmp_path / table_file_name("t", meta["mach"] + 0.1, meta["CL"])
    wrong.write_bytes(small_table.read_bytes())
    lines = describe_table(wrong)
    warning = [line for line in lines if line.startswith("WARNING")]
    assert len(warning) == 1 and wrong.name in warning[0] and f"M {meta['mach']:.4g}" in warning[0]
    assert not [line for line in describe_table(small_table) if line.startswith("WARNING")]


# ---------------------------------------------------------------------- the FMU's messages
@pytest.fixture(scope="module")
def wrongly_named_fmu(tmp_path_factory, conditioned_table):
    """An FMU built from the small table under a name stating another Mach, and its build output."""
    small_table = conditioned_table
    from aarwake.fmus.build import build_fmu

    work = tmp_path_factory.mktemp("named")
    meta = load_table(small_table).meta
    table = work / table_file_name("t", meta["mach"] + 0.1, meta["CL"])
    table.write_bytes(small_table.read_bytes())
    return build_fmu(table, work / "AARWake.fmu"), table


def test_the_fmu_build_prints_the_table_and_condition_it_embeds(tmp_path, conditioned_table, capsys):
    from aarwake.fmus.build import build_fmu

    small_table = conditioned_table
    meta = load_table(small_table).meta
    build_fmu(small_table, tmp_path / "a.fmu", quiet=False)
    out = capsys.readouterr()
    assert f"embeds {small_table}" in out.out and f"M {meta['mach']:g}, CL {meta['CL']:g}" in out.out
    assert "warning" not in out.err
    wrong = tmp_path / table_file_name("t", meta["mach"], meta["CL"] + 0.1)
    wrong.write_bytes(small_table.read_bytes())
    build_fmu(wrong, tmp_path / "b.fmu", quiet=False)
    assert "warning" in capsys.readouterr().err


_BLOCKED_NUMPY = """
import sys, importlib.abc
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "numpy" or name.startswith("numpy."):
            raise ModuleNotFoundError("No module named 'numpy'", name="numpy")
        return None
sys.meta_path.insert(0, Block())
sys.path.insert(0, sys.argv[2])
import aarwake_wake_slave as slave
try:
    slave.AARWake(instance_name="probe", resources=sys.argv[1])
except slave.AARWakeInitializationError as exc:
    print(exc)
"""


def test_a_python_without_numpy_is_named_with_the_fix(wrongly_named_fmu, tmp_path):
    fmu, _ = wrongly_named_fmu
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(tmp_path)
    resources = tmp_path / "resources"
    done = subprocess.run(
        [sys.executable, "-c", _BLOCKED_NUMPY, str(resources), str(resources)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    message = done.stdout.strip()
    assert "cannot import numpy" in message, done.stderr
    assert repr(sys.executable) in message and sys.prefix in message and "PYTHONHOME" in message
    assert "pip install numpy" in message and "damaged" in message and "not damaged" in message


def test_the_loads_fmu_names_a_python_without_numpy_too(tmp_path, pythonfmu_loads_fmu):
    """The receiver-loads FMU's slave gives the same message (the one text, in the shared slave support)."""
    fmu = pythonfmu_loads_fmu("tornado")
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(tmp_path / "x")
    resources = tmp_path / "x" / "resources"
    probe = _BLOCKED_NUMPY.replace("import aarwake_wake_slave as slave", "import aarwake_loads_slave as slave")
    probe = probe.replace("slave.AARWake(", "slave.AARWakeLoads(").replace(
        "except slave.AARWakeInitializationError as exc:", "except Exception as exc:"
    )
    done = subprocess.run(
        [sys.executable, "-c", probe, str(resources), str(resources)], capture_output=True, text=True, timeout=60
    )
    message = done.stdout.strip()
    assert message.startswith(
        "AARWakeLoads 'probe': instantiation failed: the Python this FMU runs in cannot import numpy"
    ), message + done.stderr
    assert repr(sys.executable) in message and "pip install numpy" in message and "not damaged" in message


def _logged_start(fmu, **parameters):
    from test_fmu import LoggedSlave

    s = LoggedSlave(fmu).start(inputs=[-40.0, 0.0, 2.0, 0.0, 0.0, 0.0], **parameters)
    logs = list(s.logs)
    s.close()
    return logs


def test_a_v_tanker_far_from_v_ref_is_warned_about(wrongly_named_fmu, conditioned_table):
    fmu, table = wrongly_named_fmu
    small_table = conditioned_table
    meta = load_table(small_table).meta
    V_ref = meta["V_ref_mps"]
    # a knots value for a m/s one: 1.944 times V_ref
    logs = _logged_start(fmu, V_tanker=V_ref * 1.944, table=str(small_table))
    warned = [m for status, m in logs if "V_tanker" in m]
    assert len(warned) == 1 and "the table's Mach no longer matches" in warned[0] and "knots" in warned[0]
    mach_now = meta["mach"] * 1.944
    assert f"M {mach_now:.3f}" in warned[0]
    assert ("aarwake regenerate --set flight.mach" in warned[0]) == (mach_now < 0.95)
    near = _logged_start(fmu, V_tanker=V_ref * 1.05, table=str(small_table))
    assert not [m for status, m in near if "V_tanker" in m]


def test_the_fmu_warns_when_the_embedded_table_name_disagrees_with_its_meta(wrongly_named_fmu):
    fmu, table = wrongly_named_fmu
    logs = _logged_start(fmu)
    named = [m for status, m in logs if table.name in m]
    assert len(named) == 1 and "meta" in named[0]


def test_the_build_record_names_the_table(wrongly_named_fmu):
    fmu, table = wrongly_named_fmu
    with zipfile.ZipFile(fmu) as zf:
        record = json.loads(zf.read("resources/aarwake_fmu_build.json"))
    assert Path(record["table_source"]).name == table.name


# ---------------------------------------------------------------------- progress output
def test_a_cold_kernel_cache_is_announced_as_compiling(tmp_path):
    code = (
        "import io; from aarwake.tanker.tablegen import announce_compilation; s = io.StringIO(); "
        "cold = announce_compilation(s); print(len(cold)); print(s.getvalue())"
    )
    env = dict(__import__("os").environ, NUMBA_CACHE_DIR=str(tmp_path / "empty_cache"))
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env, cwd=ROOT)
    n_cold, _, said = done.stdout.partition("\n")
    assert int(n_cold) == 5, done.stderr
    assert said.startswith("compiling the numba kernels (first run only") and "segment_velocity_gradient" in said


@pytest.mark.slow
def test_the_study_bar_has_a_total_and_counts_resamplings_beside_it(tmp_path, capsys):
    from aarwake.receiver.study import StudySettings
    from aarwake.study_sources import run_study
    from aarwake.tanker.tablegen import regenerate

    coarse = parse_overrides([item.partition("=")[2] for item in COARSE if item.startswith("--set=")])
    table = regenerate(
        default_tanker_path(), tmp_path / "coarse.npz", overrides=coarse, progress=False, accuracy_points=0
    )
    settings = StudySettings(n_y=2, heights_m=(-2.0, 4.0), fig4_heights_m=(-2.0, 4.0))
    run_study(table.source, None, tmp_path / "study", settings, span_ratio=False, plots=False, progress=True)
    err = capsys.readouterr().err
    assert "map: trims of 4 positions (models)" in err and "/3 " in err and "trim resamplings" in err
    assert "map: trim resamplings" not in err
