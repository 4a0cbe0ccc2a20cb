"""The native FMU's step contract, warnings, log categories, status functions and memory (FMI 2.0).

The contract (docs/native_build.md): a non-finite input or step size answers fmi2Discard with the
reason logged, fmi2Terminated true and fmi2LastSuccessfulTime the end of the last good step, so
that fmpy.simulate_fmu and a host that loops as fmusim does (retry while not terminated) end
there. Each host runs in a subprocess with a timeout: a hang fails the test instead of the run.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest

pytest.importorskip("fmpy")

from aarwake.fmus import native  # noqa: E402
from aarwake.runtime import variables as declared  # noqa: E402
from aarwake.shipped import default_table_path  # noqa: E402
from aarwake.tanker.horseshoe import horseshoe_table  # noqa: E402

HOST_SOURCE = Path(__file__).parent / "c" / "aw_contract_host.c"
INPUTS = declared.names(declared.variables_of(declared.SINGLE_POINT_MODEL), "input")
needs_cc = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler 'cc' on PATH")

#: fmpy.simulate_fmu in a fresh Python: argv FMU CSV; prints the result's time and u_w, the
#: log (status, message) and fmpy's exception if it raised one, as JSON
SIMULATE = textwrap.dedent(
    """
    import json, sys
    from fmpy import simulate_fmu
    from fmpy.util import read_csv
    logs = []
    def logger(*args):  # FMI 2.0: (env, instance, status, category, message); FMI 3.0: (env, status, category, message)
        logs.append((int(args[-3]), args[-1].decode()))
    out = {"logs": logs}
    try:
        result = simulate_fmu(sys.argv[1], input=read_csv(sys.argv[2]), stop_time=1.0, output_interval=0.01,
                              output=["u_w"], logger=logger)
        out["time"] = [float(t) for t in result["time"]]
        out["u_w"] = [float(v) for v in result["u_w"]]
    except Exception as exc:
        out["exception"] = str(exc)
    print(json.dumps(out))
    """
)


def nan_row_csv(path, span_m):
    """The inputs every 0.01 s from 0 to 1 s, one span behind the tanker, y sweeping; the row at
    t = 0.5 s NaN (a gap in a recorded flight)."""
    rows = []
    for k in range(101):
        t = k / 100
        values = [-span_m, 2.0 * t, 3.0, 0.0, 0.0, 0.0] if k != 50 else [math.nan] * 6
        rows.append(",".join([repr(t)] + [repr(v) for v in values]))
    path.write_text(",".join(["time", *INPUTS]) + "\n" + "\n".join(rows) + "\n")
    return path


def simulate_with_a_nan_row(fmu, csv, timeout=10):
    """fmpy.simulate_fmu of ``fmu`` with the input ``csv`` in a subprocess that must end within
    ``timeout`` seconds (a hung host fails here)."""
    done = subprocess.run(
        [sys.executable, "-c", SIMULATE, str(fmu), str(csv)], capture_output=True, text=True, timeout=timeout
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.splitlines()[-1])


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("contract")


@pytest.fixture(scope="module")
def table_path(work):
    if default_table_path().is_file():
        return default_table_path()
    return horseshoe_table(work / "horseshoe.npz") and work / "horseshoe.npz"


@pytest.fixture(scope="module")
def native_fmu(work, table_path, native_point_fmu):
    if shutil.which("cc") is None:
        pytest.skip("no C compiler 'cc' on PATH: the native FMU cannot be built")
    if table_path == default_table_path():
        return native_point_fmu(2)  # the session's shared build
    return native.build_native_fmu(table_path, work / "AARWakeNative.fmu")


@pytest.fixture(scope="module")
def unzipped(native_fmu, work):
    folder = work / "unzipped"
    with zipfile.ZipFile(native_fmu) as zf:
        zf.extractall(folder)
    return folder


def compile_c_host(source, sources_dir, exe):
    """A test host of tests/c compiled against an unzipped FMU's sources/ (warnings are errors)."""
    subprocess.run(
        ["cc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{sources_dir}", "-o", str(exe)]
        + [str(source), "-ldl", "-lm"],
        check=True,
        capture_output=True,
        text=True,
    )
    return exe


@pytest.fixture(scope="module")
def host(unzipped, work):
    return compile_c_host(HOST_SOURCE, unzipped / "sources", work / "aw_contract_host")


def run_host(host, unzipped, *args, timeout=60):
    done = subprocess.run([str(host), str(unzipped), *map(str, args)], capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def answers(output):
    """The host's "NAME STATUS" lines as {name: status}."""
    return {line.rsplit(" ", 1)[0]: int(line.rsplit(" ", 1)[1]) for line in output.splitlines()}


# ---------------------------------------------------------------------- the step contract in hosts
def test_simulate_fmu_with_a_nan_row_ends_at_the_last_good_time_with_the_reason(native_fmu, work, table_path):
    from aarwake.runtime.table import load_table

    csv = nan_row_csv(work / "nan_row.csv", load_table(table_path).span_m)
    got = simulate_with_a_nan_row(native_fmu, csv)
    assert "exception" not in got, got.get("exception")
    assert max(got["time"]) == pytest.approx(0.5) and min(got["time"]) == 0.0
    assert all(math.isfinite(v) for v in got["u_w"])
    discards = [m for status, m in got["logs"] if status == 2]
    assert len(discards) == 1 and "non-finite input x = nan, y = nan" in discards[0], discards
    assert "the simulation ends at t = 0.5 s" in discards[0]


@needs_cc
def test_a_host_that_retries_while_not_terminated_ends_at_the_nan(host, unzipped):
    out = run_host(host, unzipped, "loop", timeout=30)
    loop = re.search(
        r"loop: (\d+) steps, (\d+) retries, last status (\d), terminated (\d), last successful time ([\d.]+)", out
    )
    assert loop, out
    steps, retries, status, terminated, last = loop.groups()
    assert (int(steps), int(retries), int(status), int(terminated)) == (50, 0, 2, 1), out
    assert float(last) == pytest.approx(0.5) and "terminate 0" in out  # fmi2Terminate is allowed after it


@needs_cc
def test_the_status_functions_answer_as_fmi_2_asks_in_every_state(host, unzipped):
    got = answers(run_host(host, unzipped, "status"))
    ok, discard, error = 0, 2, 3
    for state in ("instantiated", "initialization", "null"):  # before stepping, or no instance: a caller's mistake
        assert {k: v for k, v in got.items() if k.startswith(state + " ")} == {
            f"{state} {f}": error
            for f in (
                "GetStatus",
                "GetRealStatus",
                "GetRealStatus_other",
                "GetIntegerStatus",
                "GetBooleanStatus",
                "GetBooleanStatus_other",
                "GetStringStatus",
                "GetBooleanStatus_null",
            )
        }
    for state in ("stepComplete", "stepFailed", "terminated"):
        assert got[f"{state} GetRealStatus"] == ok and got[f"{state} GetBooleanStatus"] == ok
        for kind in (
            "GetStatus",
            "GetRealStatus_other",
            "GetIntegerStatus",
            "GetBooleanStatus_other",
            "GetStringStatus",
        ):
            assert got[f"{state} {kind}"] == discard, (state, kind)  # a status this FMU cannot give
        assert got[f"{state} GetBooleanStatus_null"] == error


# ---------------------------------------------------------------------- warnings and log categories
@needs_cc
def test_each_call_that_warns_returns_fmi2warning_even_when_silenced(host, unzipped):
    got = answers(run_host(host, unzipped, "warnings"))
    warning, ok, error = 1, 0, 3
    for case in ("step_outside", "init_speed", "init_outside", "init_outside_silenced"):
        assert got[case] == warning, (case, got)
    # once per excursion: the steps that did not warn return fmi2OK
    assert got["step_still_outside"] == ok and got["step_back_inside"] == ok
    assert got["silenced_logged"] == 0 and got["unknown_category"] == error


@needs_cc
def test_with_only_log_status_error_a_million_random_steps_log_nothing(host, unzipped):
    out = run_host(host, unzipped, "silent", 1_000_000, timeout=120)
    got = re.search(r"(\d+) steps, (\d+) returned fmi2Warning, (\d+) messages logged", out)
    steps, warned, logged = map(int, got.groups())
    assert steps == 1_000_000 and warned > 10_000 and logged == 0, out


@needs_cc
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/statm")
def test_a_million_steps_logging_warnings_keep_memory_flat(host, unzipped):
    out = run_host(host, unzipped, "soak", 1_000_000, timeout=120)
    got = re.search(r"\((\d+) warnings in the measured part\), resident memory (\d+) kB -> (\d+) kB", out)
    warnings, before, after = map(int, got.groups())
    assert warnings > 100_000 and after - before < 1024, out


def test_a_bad_log_category_is_an_error_not_a_crash(native_fmu):
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(native_fmu))
    declared_categories = [c.name for c in md.logCategories]
    assert declared_categories == ["logStatusWarning", "logStatusDiscard", "logStatusError"]
    fmu = FMU2Slave(
        guid=md.guid, unzipDirectory=extract(str(native_fmu)), modelIdentifier=md.coSimulation.modelIdentifier
    )
    fmu.instantiate()
    fmu.setDebugLogging(True, declared_categories)
    with pytest.raises(FMICallException, match=r"status 3 \(error\)"):
        fmu.setDebugLogging(True, ["logEverything"])
    fmu.freeInstance()
