"""Build the AARWake FMI 2.0 co-simulation FMU from a wake table, and helpers to run it.

:func:`build_fmu` is what ``python build_fmu.py`` runs:

1. the table is loaded and validated (a bad table fails here, naming the file and problem);
2. the package's numpy-only modules ``table.py``, ``frames.py`` and ``single_point.py`` are
   copied verbatim into ``resources/aarwake_fmu_runtime/`` and the table into
   ``resources/wake_table.npz`` (the FMU runs this code and nothing else of the package: one
   implementation of the physics, no numba at run time);
3. pythonfmu 0.7.0 builds the FMU from the slave ``fmu_src/aarwake_wake_slave.py``;
4. :func:`complete_model_description` adds what pythonfmu leaves out (UnitDefinitions, a unit on
   every Real, InitialUnknowns, the DefaultExperiment check) so that ``fmpy.validate_fmu`` reports
   no problems, and rewrites the archive atomically;
5. the finished FMU replaces the output file atomically (a complete FMU or none).

Running it from Python: :mod:`aarwake.fmus.drive`. The FMU's variables and behaviour are
documented in ``docs/fmu.md``.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import stat
import sys
import tempfile
import time
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET


from .. import __version__
from .. import runtime
from ..runtime import variables as declared
from ..files import atomic_output, write_npz_atomically
from ..runtime.naming import name_disagreement
from ..runtime.table import load_table
from ..shipped import default_table_path, fmu_source_path
from ..errors import FmuBuildError

__all__ = [
    "MODEL_NAME",
    "VARIABLES",
    "INPUT_NAMES",
    "OUTPUT_NAMES",
    "UNITS",
    "FmuBuildError",
    "runtime_modules",
    "default_fmu_path",
    "slave_source_path",
    "embedded_code_digest",
    "build_fmu",
    "embed_landmarks",
    "package_fmu",
    "complete_model_description",
    "write_fmu_zip",
]

#: model name and model identifier (the FMU's binary is named after it)
MODEL_NAME = declared.SINGLE_POINT_MODEL
VARIABLES = declared.variables_of(MODEL_NAME)
INPUT_NAMES = declared.names(VARIABLES, "input")
OUTPUT_NAMES = declared.names(VARIABLES, "output")
#: the units in UnitDefinitions: name -> SI base-unit exponents
UNITS = declared.UNITS
#: the package's runtime folder, embedded in the FMU verbatim (every module of it)
RUNTIME_PACKAGE_DIR = Path(runtime.__file__).resolve().parent
RUNTIME_DIR = "aarwake_fmu_runtime"
TABLE_FILE = "wake_table.npz"
#: the build's record in the FMU's resources (:func:`write_build_record`)
BUILD_RECORD_FILE = "aarwake_fmu_build.json"
#: the embedded table's landmarks (aarwake/runtime/landmarks.py), as the slave's LANDMARKS_FILE
LANDMARKS_FILE = "wake_landmarks.npz"
SLAVE_MODULE = "aarwake_wake_slave"


def default_fmu_path() -> Path:
    """``build/AARWake.fmu`` in the current directory (the contract's default output)."""
    return Path("build") / f"{MODEL_NAME}.fmu"


def slave_source_path(slave_module=SLAVE_MODULE) -> Path:
    """``fmu_src/<slave_module>.py`` (default the single-point FMU's slave) of the source tree the
    package is installed from; :class:`FmuBuildError` if it is missing."""
    path = fmu_source_path(f"{slave_module}.py")
    if not path.is_file():
        raise FmuBuildError(
            f"the FMU's slave source {path} is missing: build the FMU from a source "
            "checkout of aarwake (pip install -e .)"
        )
    return path


def runtime_modules() -> list:
    """The ``.py`` files of :mod:`aarwake.runtime` and its ``.json`` data (the region rule's sizes): what the
    FMU embeds, sorted by name."""
    return sorted([*RUNTIME_PACKAGE_DIR.glob("*.py"), *RUNTIME_PACKAGE_DIR.glob("*.json")])


def stage_runtime_and_table(work, table_path):
    """Copy the runtime (every module, verbatim) and the table into the build folder ``work``, as every
    Python FMU embeds them; returns (the runtime folder, the embedded table) for pythonfmu's project files."""
    work = Path(work)
    runtime_copy = work / RUNTIME_DIR
    runtime_copy.mkdir()
    for module in runtime_modules():
        shutil.copy2(module, runtime_copy / module.name)
    embedded_table = work / TABLE_FILE
    shutil.copy2(table_path, embedded_table)
    return runtime_copy, embedded_table


def embedded_code_digest(slave_module=SLAVE_MODULE) -> str:
    """sha256 of the code an FMU of the slave ``fmu_src/<slave_module>.py`` embeds (every runtime module, then
    the slave): its build record's ``code_sha256``, so that an FMU built by other code (an older checkout)
    is told apart from one this code would build."""
    digest = hashlib.sha256()
    for path in runtime_modules() + [slave_source_path(slave_module)]:
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def fmu_is_current(fmu_path, table_path, geometry_path=None, slave_module=None) -> bool:
    """Whether the FMU at ``fmu_path`` is what a build now would make, so that a command may use it
    instead of building it again: it exists, is newer than the table (and, for a loads FMU, the
    geometry file ``geometry_path``), its build record names that table (and file), and, when
    ``slave_module`` is given and this checkout has its source, the code it embeds is this
    checkout's (:func:`embedded_code_digest`): an FMU an older checkout built is not current."""
    fmu_path = Path(fmu_path)
    sources = [Path(table_path)] + ([Path(geometry_path)] if geometry_path is not None else [])
    try:
        if any(fmu_path.stat().st_mtime < source.stat().st_mtime for source in sources):
            return False
        with zipfile.ZipFile(fmu_path) as zf:
            info = json.loads(zf.read(f"resources/{BUILD_RECORD_FILE}"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return False
    try:
        code = None if slave_module is None else embedded_code_digest(slave_module)
    except FmuBuildError:  # no slave source here (not a checkout): nothing could be built anew anyway
        code = None
    return (
        Path(info.get("table_source", "")) == Path(table_path).resolve()
        and (geometry_path is None or Path(info.get("receiver_source", "")) == Path(geometry_path).resolve())
        and (code is None or info.get("code_sha256") == code)
    )


def write_build_record(work, table_path, table, slave_module, **extra) -> Path:
    """``aarwake_fmu_build.json`` in the build folder ``work``: the version, the digest of the embedded code
    (:func:`embedded_code_digest` of ``slave_module``), the table embedded (its path, meta, grid and bounds)
    and ``extra`` fields; what ``aarwake info``, ``aarwake fly`` and the slaves read back."""
    record = Path(work) / BUILD_RECORD_FILE
    fields = {
        "aarwake_version": __version__,
        "code_sha256": embedded_code_digest(slave_module),
        "table_source": str(Path(table_path).resolve()),
        "table_meta": table.meta,
        "grid_shape": list(table.shape),
        "bounds_m": table.bounds_m,
    }
    record.write_text(json.dumps(dict(fields, **extra), indent=2, sort_keys=True, default=str))
    return record


def build_fmu(table_path=None, output_path=None, *, quiet=True) -> Path:
    """Build the AARWake FMU from a wake table and return the FMU's path.

    table_path: a ``.npz`` wake table (default: the shipped ``wake_tables/vc10_m0544_cl0335.npz``).
    output_path: where to write the FMU (default ``build/AARWake.fmu``); its folder is created.
    """
    table_path = Path(default_table_path() if table_path is None else table_path)
    output_path = Path(default_fmu_path() if output_path is None else output_path)
    if output_path.suffix != ".fmu":
        raise FmuBuildError(f"output path {output_path} must end in .fmu")
    loaded = load_table(table_path)  # fails here, naming the file and problem, if the table is bad
    slave_source_path()  # fails here, before any work, if the slave source is missing
    output_path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="aarwake_fmu_") as work:
        work = Path(work)
        runtime_copy, embedded_table = stage_runtime_and_table(work, table_path)
        project_files = [runtime_copy, embedded_table, work / BUILD_RECORD_FILE]
        project_files += embed_landmarks(loaded, work)
        write_build_record(work, table_path, loaded, SLAVE_MODULE)
        package_fmu(work, SLAVE_MODULE, MODEL_NAME, project_files, VARIABLES, loaded.meta, output_path)
    if not quiet:
        m = loaded.meta
        condition = ", ".join(
            f"{label} {m[key]:g}"
            for key, label in (("mach", "M"), ("CL", "CL"), ("altitude_m", "altitude (m)"))
            if isinstance(m.get(key), (int, float))
        )
        print(
            f"wrote {output_path}: it embeds {table_path} ({m.get('tanker', 'tanker ?')}, "
            f"{condition or 'no Mach or CL in meta'}, V_ref {loaded.V_ref_mps:g} m/s; grid {loaded.shape[0]} x "
            f"{loaded.shape[1]} x {loaded.shape[2]})"
        )
        problem = name_disagreement(table_path.name, m)
        if problem is not None:
            print(f"warning: the embedded table {table_path}: {problem}", file=sys.stderr)
    return output_path


def embed_landmarks(loaded, work) -> list:
    """Write the table's landmarks into ``work`` as :data:`LANDMARKS_FILE` and return [that file], or [] for a
    table without a marched wake (which has none). Computed here through the compiled kernel so that the FMU
    reads them instead of summing the segments in numpy at initialization; every aarwake FMU with the
    distance outputs embeds them so."""
    from ..runtime.landmarks import LandmarkError, landmark_arrays
    from ..tanker.landmarks import table_landmarks

    try:
        write_npz_atomically(Path(work) / LANDMARKS_FILE, landmark_arrays(table_landmarks(loaded)))
    except LandmarkError:
        return []
    return [Path(work) / LANDMARKS_FILE]


def package_fmu(work, slave_module, model_name, project_files, variables, meta, output_path) -> None:
    """Build the FMU of slave ``fmu_src/<slave_module>.py`` with pythonfmu in the folder ``work``, complete
    its model description (:func:`complete_model_description`) and write it atomically to ``output_path``.

    The part every aarwake FMU's build shares; ``project_files`` go into its resources.
    """
    import pythonfmu
    from pythonfmu import FmuBuilder  # lazy: only building needs it

    # pythonfmu's builder copies the binaries from beside its own module; a process that ran a Python
    # FMU before it first imported pythonfmu holds that FMU's copy, which has none
    binaries = Path(pythonfmu.__file__).parent / "resources" / "binaries"
    if not any(binaries.rglob("*.so")) and not any(binaries.rglob("*.dll")):
        raise FmuBuildError(
            f"cannot build the FMU: this process imported pythonfmu from {Path(pythonfmu.__file__).parent}, "
            "which holds no FMU binaries (a Python FMU's resources folder: an FMU ran before pythonfmu was "
            "imported); build in a new process, or import pythonfmu before running an FMU"
        )
    slave_path = slave_source_path(slave_module)
    raw_fmu = Path(work) / f"{model_name}.fmu"
    saved_path, saved_module = list(sys.path), sys.modules.get(slave_module)
    try:
        FmuBuilder.build_FMU(slave_path, dest=raw_fmu, project_files=list(project_files))
    finally:
        # pythonfmu puts fmu_src on sys.path and imports the slave: undo, so the host's
        # imports stay as they were
        sys.path[:] = saved_path
        if saved_module is None:
            sys.modules.pop(slave_module, None)
        else:
            sys.modules[slave_module] = saved_module
    # pythonfmu writes starts with 16 digits; the table-dependent ones must round-trip exactly
    complete_model_description(raw_fmu, variables, meta)
    with atomic_output(output_path) as out, open(raw_fmu, "rb") as src:
        shutil.copyfileobj(src, out)


# ---------------------------------------------------------------------- model description
def complete_model_description(fmu_path, variables, meta: dict) -> None:
    """Complete pythonfmu's modelDescription.xml inside ``fmu_path`` and rewrite the zip atomically.

    ``variables`` is the FMU's declaration (:mod:`aarwake.runtime.variables`), ``meta`` the
    embedded table's meta. Checks that the slave registered exactly the declared variables (name,
    value reference, causality, variability, type, description), then adds UnitDefinitions, the
    declared unit of every Real, ModelStructure/InitialUnknowns (every output and calculated
    parameter, which are calculated at initialization) and the table-dependent Real starts with all 17 digits, and
    checks that a DefaultExperiment is present.
    """
    fmu_path = Path(fmu_path)
    with zipfile.ZipFile(fmu_path) as zf:
        entries = [(info, zf.read(info)) for info in zf.infolist()]
    md_index = next((i for i, (info, _) in enumerate(entries) if info.filename == "modelDescription.xml"), None)
    if md_index is None:
        raise FmuBuildError(f"{fmu_path} has no modelDescription.xml")
    root = ET.fromstring(entries[md_index][1])

    unit_defs = ET.Element("UnitDefinitions")
    used = {v.unit for v in variables}
    for name, exponents in ((k, e) for k, e in declared.UNITS.items() if k in used):
        unit = ET.SubElement(unit_defs, "Unit", name=name)
        ET.SubElement(unit, "BaseUnit", exponents)
    # schema order: CoSimulation, UnitDefinitions, TypeDefinitions, LogCategories, DefaultExperiment, ...
    cosim_at = [child.tag for child in root].index("CoSimulation")
    for old in root.findall("UnitDefinitions"):
        root.remove(old)
    root.insert(cosim_at + 1, unit_defs)

    if root.find("DefaultExperiment") is None:
        raise FmuBuildError("the slave defines no DefaultExperiment")
    registered = list(root.find("ModelVariables"))
    if [v.get("name") for v in registered] != [v.name for v in variables]:
        raise FmuBuildError(
            f"the slave registered {[v.get('name') for v in registered]}, the declaration "
            f"says {[v.name for v in variables]}"
        )
    starts = declared.start_values(variables, meta)
    output_indices, initial_indices = [], []
    for index, (xml, var) in enumerate(zip(registered, variables), start=1):
        seen = (
            int(xml.get("valueReference")),
            xml.get("causality"),
            xml.get("variability", "continuous"),
            xml[0].tag,
            xml.get("description"),
        )
        if seen != (index - 1, var.causality, var.variability, var.type, var.description):
            raise FmuBuildError(
                f"variable '{var.name}' in the slave is {seen}, the declaration says "
                f"{(index - 1, var.causality, var.variability, var.type, var.description)}"
            )
        if var.type == "Real":
            xml[0].set("unit", var.unit)
            if var.start_from is not None:
                if xml[0].get("start") is None:
                    raise FmuBuildError(f"variable '{var.name}' has no start value to set")
                if float(xml[0].get("start")) != float(f"{starts[var.name]:.16g}"):  # pythonfmu's rounding
                    raise FmuBuildError(
                        f"start of '{var.name}' is {xml[0].get('start')} in the slave, "
                        f"{starts[var.name]!r} from the table"
                    )
                xml[0].set("start", repr(float(starts[var.name])))
        if var.causality == "output":
            output_indices.append(index)
        if var.causality in ("output", "calculatedParameter"):
            initial_indices.append(index)

    structure = root.find("ModelStructure")
    for old in structure.findall("InitialUnknowns"):
        structure.remove(old)
    outputs = structure.find("Outputs")
    listed = sorted(int(u.get("index")) for u in outputs) if outputs is not None else []
    if listed != output_indices:
        raise FmuBuildError(f"ModelStructure/Outputs lists {listed}, the variables say {output_indices}")
    # FMI 2.0: InitialUnknowns lists the outputs and the calculated parameters, by index
    initial = ET.Element("InitialUnknowns")
    for index in initial_indices:
        ET.SubElement(initial, "Unknown", index=str(index))
    # schema order: Outputs, Derivatives, InitialUnknowns
    structure.append(initial)

    ET.indent(root)
    xml = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
    write_fmu_zip(fmu_path, [(info.filename, xml if i == md_index else data) for i, (info, data) in enumerate(entries)])


#: the modes of an FMU's entries: readable by everyone (an ``unzip`` as root leaves files other
#: users can read), directories searchable
FILE_MODE, DIRECTORY_MODE = 0o644, 0o755


def write_fmu_zip(fmu_path, entries) -> None:
    """Write the FMU ``fmu_path`` atomically from ``entries`` ((name, bytes), in order; a name
    ending in "/" is a directory): an entry for every directory (those given and every file's
    parents) before the files, directories mode 0755, files 0644, deflated."""
    files = [(name, data) for name, data in entries if not name.endswith("/")]
    parents = {"/".join(name.split("/")[:k]) + "/" for name, _ in files for k in range(1, name.count("/") + 1)}
    directories = sorted(parents | {name for name, _ in entries if name.endswith("/")})
    now = time.localtime()[:6]
    with atomic_output(fmu_path) as fh, zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED) as out:
        for name in directories:
            info = zipfile.ZipInfo(name, now)
            info.create_system = 3  # Unix: the mode bits below are read by unzip
            info.external_attr = (stat.S_IFDIR | DIRECTORY_MODE) << 16 | 0x10  # 0x10: MS-DOS directory flag
            out.writestr(info, b"")
        for name, data in files:
            info = zipfile.ZipInfo(name, now)
            info.create_system = 3
            info.external_attr = (stat.S_IFREG | FILE_MODE) << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            out.writestr(info, data)
