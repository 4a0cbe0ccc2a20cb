"""The native FMUs' parameters that mean one thing (docs/conventions.md, "FMU contract").

V_tanker (and the loads FMU's rho) start at 0, "the table's value"; the value in use is the
calculated parameter V_tanker_used (rho_used), read after initialization. A host that writes every
parameter's start value back gets the outputs and calculated parameters of a host that writes
none, with the embedded table and with other tables (the shipped wide table exported to .awt, and
a copy of it at another V_ref and density, which tells the table's values from the embedded
one's), for the single-point and the loads FMU, FMI 2.0 and 3.0. The calculated parameters are
the pythonfmu FMUs' (parity rule), they are InitialUnknowns and not Outputs, a host cannot set
them, and a V_tanker or rho that is neither 0 nor positive and finite fails initialization naming
the value.
"""

from __future__ import annotations

import json
import math
import shutil
import zipfile
from xml.etree import ElementTree as ET

import numpy as np
import pytest

pytest.importorskip("fmpy")
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE  # noqa: E402
from fmpy.fmi3 import FMU3Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from aarwake.fmus import awt, native  # noqa: E402
from aarwake.runtime import variables as declared  # noqa: E402
from aarwake.runtime.table import load_table  # noqa: E402
from aarwake.receiver.loads_model import receiver_lattice  # noqa: E402
from aarwake.receiver.model import Receiver, flight_condition  # noqa: E402
from aarwake.shipped import default_receiver_path, default_table_path, wide_table_path  # noqa: E402
from parity import assert_outputs_agree  # noqa: E402

pytestmark = [
    pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler 'cc' on PATH"),
    pytest.mark.skipif(not default_table_path().is_file(), reason="the shipped table is not checked out"),
]

MODELS = {"point": declared.SINGLE_POINT_MODEL, "loads": declared.LOADS_MODEL}
#: the parameters the FMU takes from the table in use: name -> (its value in use, the table's value of it)
FROM_TABLE = {"V_tanker": ("V_tanker_used", lambda t: t.V_ref_mps), "rho": ("rho_used", lambda t: t.meta["rho_kgpm3"])}


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("native_parameters")


@pytest.fixture(scope="module")
def tables(work):
    """name -> (the .npz, its .awt): the embedded table (None: the FMU's own), the shipped wide table, and a
    copy of the wide table at 0.97 times its V_ref and 1.1 times its density (the loads lattice's Mach)."""
    wide = wide_table_path()
    with np.load(wide, allow_pickle=False) as npz:
        data = {k: npz[k] for k in npz.files}
    meta = json.loads(str(data["meta"][()]))
    meta.update(V_ref_mps=0.97 * meta["V_ref_mps"], rho_kgpm3=1.1 * meta["rho_kgpm3"])
    data["meta"] = np.array(json.dumps(meta))
    other = work / "wide_other_speed.npz"
    np.savez(other, **data)
    return {
        "embedded": (None, None),
        "wide": (wide, awt.export_table(wide, work / "wide.awt")),
        "other_speed": (other, awt.export_table(other, work / "wide_other_speed.awt")),
    }


@pytest.fixture(scope="module")
def fmus(native_point_fmu, native_loads_fmu, pythonfmu_fmu, pythonfmu_loads_fmu):
    """(model, FMI version) -> the native FMU; (model, "python") -> the pythonfmu FMU; the shipped table, the
    Tornado (the session's shared builds)."""
    built = {}
    for version in (2, 3):
        built["point", version] = native_point_fmu(version)
        built["loads", version] = native_loads_fmu("tornado", version)
    built["point", "python"] = pythonfmu_fmu
    built["loads", "python"] = pythonfmu_loads_fmu("tornado")
    return built


class Host:
    """fmpy's FMU2Slave or FMU3Slave behind one interface; the logger keeps (status, message)."""

    def __init__(self, fmu_path, name):
        self.md = read_model_description(str(fmu_path))
        self.version = int(self.md.fmiVersion[0])
        self.by_name = {v.name: v for v in self.md.modelVariables}
        self.logs = []
        cls = FMU2Slave if self.version == 2 else FMU3Slave
        self.fmu = cls(
            guid=self.md.guid,
            unzipDirectory=extract(str(fmu_path)),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        if self.version == 2:

            def logger(env, instance, status, category, message):
                self.logs.append((int(status), message.decode()))

            self._callbacks = fmi2CallbackFunctions()
            self._callbacks.logger = fmi2CallbackLoggerTYPE(logger)
            self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        else:
            self.fmu.instantiate(
                logMessage=lambda env, status, category, message: self.logs.append((int(status), message.decode()))
            )

    def names(self, causality, types=("Real", "Float64")):
        return [v.name for v in self.md.modelVariables if v.causality == causality and v.type in types]

    def set(self, name, value):
        v = self.by_name[name]
        if v.type in ("Real", "Float64"):
            setter = self.fmu.setReal if self.version == 2 else self.fmu.setFloat64
            value = float(value)
        elif v.type == "String":
            setter = self.fmu.setString
        else:
            setter = self.fmu.setBoolean
        setter([v.valueReference], [value])

    def reals(self, names):
        getter = self.fmu.getReal if self.version == 2 else self.fmu.getFloat64
        return list(getter([self.by_name[n].valueReference for n in names]))

    def booleans(self, names):
        return list(self.fmu.getBoolean([self.by_name[n].valueReference for n in names]))

    def enter(self):
        if self.version == 2:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(startTime=0.0)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def typed_start(variable):
    """A parameter's start as the host reads it from the model description and writes it back."""
    if variable.type in ("Real", "Float64"):
        return float(variable.start)
    if variable.type == "Boolean":
        return variable.start in (True, "true")
    return "" if variable.start is None else str(variable.start)


#: a few poses one span behind the tanker (x, y, z, phi, theta, psi) and the loads' body rates
POSES = ((-44.0, -6.0, 2.5, 0.0, 0.0, 0.0), (-44.0, 0.5, 2.5, 0.1, -0.05, 0.02), (-60.0, 4.0, 1.0, -0.2, 0.1, 0.0))
RATES = (0.05, -0.02, 0.01)


def run(fmu_path, table, write_starts, name="host"):
    """(the calculated parameters by name, the parameters V_tanker and rho read back, rows of every Real and
    Boolean output at POSES) of one run; table: the `table` parameter (None: the embedded one);
    write_starts: set every parameter but `table` to its start first."""
    s = Host(fmu_path, name)
    s.enter()
    if write_starts:
        for v in s.md.modelVariables:
            if v.causality == "parameter" and v.name != "table":
                s.set(v.name, typed_start(v))
    if table is not None:
        s.set("table", str(table))
    s.fmu.exitInitializationMode()
    calculated = dict(zip(s.names("calculatedParameter"), s.reals(s.names("calculatedParameter"))))
    kept_names = [n for n in FROM_TABLE if n in s.by_name]
    kept = dict(zip(kept_names, s.reals(kept_names)))
    inputs, reals, bools = s.names("input"), s.names("output"), s.names("output", ("Boolean",))
    rows = []
    for k, pose in enumerate(POSES):
        state = pose + RATES if len(inputs) == 9 else pose
        for n, value in zip(inputs, state):
            s.set(n, value)
        s.fmu.doStep(k * 0.01, 0.01)
        rows.append(s.reals(reals) + s.booleans(bools))
    s.close()
    return calculated, kept, rows


@pytest.mark.parametrize("model", ["point", "loads"])
@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("which", ["embedded", "wide", "other_speed"])
def test_writing_every_parameter_start_value_back_changes_nothing(fmus, tables, model, version, which):
    npz, table = tables[which]
    untouched = run(fmus[model, version], table, write_starts=False, name="untouched")
    written_back = run(fmus[model, version], table, write_starts=True, name="written_back")
    assert written_back == untouched
    calculated, kept, rows = untouched
    # the values in use are the table's, as calculated parameters; the parameters keep their start 0
    used = load_table(default_table_path() if npz is None else npz)
    want = {used_name: value(used) for name, (used_name, value) in FROM_TABLE.items() if name in kept}
    assert calculated == want and set(want) == {FROM_TABLE[n][0] for n in kept}
    assert kept == {name: declared.FROM_TABLE for name in kept}
    assert all(math.isfinite(x) for row in rows for x in row)


@pytest.mark.parametrize("model", ["point", "loads"])
# the pythonfmu FMU takes some 10 s to read the wide table and find its landmarks
@pytest.mark.parametrize("which", ["embedded", pytest.param("other_speed", marks=pytest.mark.slow)])
@pytest.mark.parametrize("parameters", [{}, {"V_tanker": 150.0, "rho": 0.5}], ids=["from_table", "set"])
def test_the_calculated_parameters_and_outputs_are_the_pythonfmu_fmus(fmus, tables, model, which, parameters):
    npz, awt_path = tables[which]
    results = {}
    for kind, table in (("native", awt_path), ("python", npz)):
        s = Host(fmus[model, 2 if kind == "native" else "python"], kind)
        s.enter()
        for name, value in parameters.items():
            if name in s.by_name:
                s.set(name, value)
        if table is not None:
            s.set("table", str(table))
        s.fmu.exitInitializationMode()
        calculated = s.names("calculatedParameter")
        inputs, reals = s.names("input"), s.names("output")
        rows = []
        for k, pose in enumerate(POSES):
            for n, value in zip(inputs, pose + RATES if len(inputs) == 9 else pose):
                s.set(n, value)
            s.fmu.doStep(k * 0.01, 0.01)
            rows.append(s.reals(reals))
        results[kind] = dict(zip(calculated, s.reals(calculated))), rows, s.booleans(s.names("output", ("Boolean",)))
        s.close()
    (ours, our_rows, our_flags), (theirs, their_rows, their_flags) = results["native"], results["python"]
    assert set(ours) == set(theirs) and ours
    for name, value in theirs.items():  # the parity rule's 4 ulp: the same double from the same table or host
        assert abs(ours[name] - value) <= 4.0 * math.ulp(value), (name, ours[name], value)
    table = load_table(default_table_path() if npz is None else npz)
    want_V = parameters.get("V_tanker", table.V_ref_mps)
    assert ours["V_tanker_used"] == want_V
    variables = [v for v in declared.variables_of(MODELS[model]) if v.causality == "output" and v.type == "Real"]
    if model == "point":
        assert_outputs_agree(variables, our_rows, their_rows, want_V, table.span_m)
    else:
        rho = parameters.get("rho", table.meta["rho_kgpm3"])
        assert ours["rho_used"] == rho
        lattice = receiver_lattice(Receiver.from_file(default_receiver_path(), flight_condition(table).mach)).meta
        qS = 0.5 * rho * want_V**2 * lattice["S_ref_m2"]
        assert_outputs_agree(variables, our_rows, their_rows, want_V, table.span_m, qS, lattice["b_ref_m"])
    assert our_flags == their_flags


@pytest.mark.parametrize("model", ["point", "loads"])
@pytest.mark.parametrize("version", [2, 3])
def test_the_model_description_lists_the_calculated_parameters_as_initial_unknowns_only(fmus, model, version):
    fmu = fmus[model, version]
    assert validate_fmu(str(fmu)) == []
    root = ET.fromstring(zipfile.ZipFile(fmu).read("modelDescription.xml"))
    variables = declared.variables_of(MODELS[model])
    vrs = declared.value_references(variables)
    calculated = [v for v in variables if v.causality == "calculatedParameter"]
    outputs = {vrs[v.name] for v in variables if v.causality == "output"}
    assert {v.name for v in calculated} >= {"V_tanker_used"}
    structure = root.find("ModelStructure")
    if version == 2:
        listed = {tag: {int(u.get("index")) - 1 for u in structure.find(tag)} for tag in ("Outputs", "InitialUnknowns")}
        elements = {sv.get("name"): sv for sv in root.find("ModelVariables")}
    else:
        listed = {
            tag: {int(u.get("valueReference")) for u in structure.findall(tag)} for tag in ("Output", "InitialUnknown")
        }
        listed = {"Outputs": listed["Output"], "InitialUnknowns": listed["InitialUnknown"]}
        elements = {e.get("name"): e for e in root.find("ModelVariables")}
    assert listed["Outputs"] == outputs
    assert listed["InitialUnknowns"] == outputs | {vrs[v.name] for v in calculated}
    for v in calculated:
        e = elements[v.name]
        assert (e.get("causality"), e.get("variability"), e.get("valueReference")) == (
            "calculatedParameter",
            "fixed",
            str(vrs[v.name]),
        )
        assert e.get("start") is None and all(child.get("start") is None for child in e)
    header = zipfile.ZipFile(fmu).read(f"sources/{native.GENERATED_HEADER}").decode()
    for v in calculated:
        assert f"#define AW_VR_{v.name} {vrs[v.name]}\n" in header


@pytest.mark.parametrize("model", ["point", "loads"])
@pytest.mark.parametrize("version", [2, 3])
def test_a_calculated_parameter_cannot_be_set(fmus, model, version):
    s = Host(fmus[model, version], "setter")
    s.enter()
    with pytest.raises(FMICallException) as refused:
        s.set("V_tanker_used", 150.0)
    assert refused.value.status == 3  # Error, not Fatal
    assert any("'V_tanker_used' is a calculated parameter and cannot be set" in m for _, m in s.logs), s.logs
    s.fmu.freeInstance()  # the instance is in the error state: it is only freed


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize(
    ("model", "name", "value"),
    [("point", "V_tanker", -1.0), ("point", "V_tanker", math.nan), ("loads", "V_tanker", math.inf)]
    + [("loads", "rho", -0.5), ("loads", "rho", math.nan)],
)
def test_a_bad_value_fails_initialization_naming_it(fmus, model, version, name, value):
    s = Host(fmus[model, version], "bad")
    s.enter()
    s.set(name, value)
    with pytest.raises(FMICallException) as failed:
        s.fmu.exitInitializationMode()
    assert failed.value.status == 3  # Error, not Fatal
    errors = [m for status, m in s.logs if status == 3]
    words = f"{name} must be 0 (the start: the table's value) or a positive finite number, got {value:.15g}"
    assert len(errors) == 1 and words in errors[0], errors
    s.fmu.freeInstance()
