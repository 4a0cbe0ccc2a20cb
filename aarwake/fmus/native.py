"""Build the native (C) single-point FMU, ``AARWakeNative.fmu``, and write its binary wake table.

:func:`build_native_fmu` is what ``python build_fmu.py --native`` runs:

1. the table is loaded and validated (:func:`aarwake.runtime.table.load_table`) and written in
   the binary form the C code reads (:func:`write_binary_table`, docs/table_format.md) as
   ``resources/wake_table.awt``, with the table's wake landmarks (computed as the pythonfmu build
   does, :func:`aarwake.tanker.landmarks.table_landmarks`) and the region rule's sizes
   (:mod:`aarwake.runtime.trust_regions`);
2. the C header ``aarwake_native_variables.h`` (value references, types, causalities, names,
   starts, the rate signs) is generated from :mod:`aarwake.runtime.variables` and
   ``single_point._RATE_TERMS``, the one declaration; the C sources assert at compile time that
   they compute exactly the declared outputs in the declared order;
3. ``fmu_src/native/*.c *.h`` and the generated header go into ``sources/`` (listed in the
   model description's SourceFiles) and are compiled with ``$CC`` or ``cc`` into
   ``binaries/<platform>/AARWakeNative.so``;
4. the model description is generated from the same declaration (the pythonfmu FMU's
   variables, value references, units, descriptions and starts); the FMU is zipped atomically.

:func:`export_table` converts a ``.npz`` table (what ``aarwake regenerate`` writes) into the
binary form (``aarwake export-table``); the native FMU's ``table`` parameter takes either (the C
reader of a ``.npz`` is ``fmu_src/native/aarwake_npz.c``; a ``.npz`` without the landmark record
needs the conversion for the landmark outputs, which only Python can compute).
"""

from __future__ import annotations

import hashlib
import math
import os
import platform
import re
import shlex
import shutil
import struct
import subprocess
import sys
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

from .. import __version__
from ..files import atomic_output
from ..runtime import variables as declared
from ..runtime.single_point import _RATE_TERMS
from ..runtime.table import WakeTable, WakeTableError, load_table
from ..shipped import default_table_path, fmu_source_path
from ..errors import FmuBuildError

__all__ = [
    "NATIVE_MODEL_IDENTIFIER",
    "TABLE_MAGIC",
    "TABLE_VERSION",
    "HEADER_BYTES",
    "BINARY_TABLE_SUFFIX",
    "default_native_fmu_path",
    "write_binary_table",
    "read_binary_table",
    "export_table",
    "variables_header",
    "model_description",
    "compiler_command",
    "compile_binary",
    "build_native_fmu",
    "native_sources",
]

#: the native FMU's model identifier (its binary's name); it carries the single-point variables
NATIVE_MODEL_IDENTIFIER = "AARWakeNative"
#: binary table file (docs/table_format.md): magic, format version, fixed header length
TABLE_MAGIC = b"AARWAKET"
TABLE_VERSION = 2
HEADER_BYTES = 128
BINARY_TABLE_SUFFIX = ".awt"
EMBEDDED_TABLE_FILE = "wake_table.awt"
GENERATED_HEADER = "aarwake_native_variables.h"
#: the header layout after the magic: version, byte-order mark, nx, ny, nz, value bytes,
#: V_ref, span, file size, header size, reserved, then (version 2) mach, CL, landmark stations,
#: sheet points, rule planes, bytes of the no-landmark reason, span-ratio limit, 24 reserved bytes
#: (little-endian, 128 bytes in all)
_HEADER = struct.Struct("<8sIIIIIIddQIIddIIIId24x")
#: what the pythonfmu slave declares as its DefaultExperiment (fmu_src/aarwake_wake_slave.py)
DEFAULT_EXPERIMENT = {"startTime": "0.0", "stopTime": "10.0", "stepSize": "0.01"}
#: the one description that differs from the declaration's: the native FMU also reads .awt tables
_NATIVE_DESCRIPTIONS = {
    "table": "path of another wake-table file to use instead of the embedded one: a .npz as 'aarwake regenerate' "
    "writes it, or its binary form (.awt, 'aarwake export-table'); empty = embedded",
}


def default_native_fmu_path() -> Path:
    """``build/AARWakeNative.fmu`` in the current directory."""
    return Path("build") / f"{NATIVE_MODEL_IDENTIFIER}.fmu"


# ---------------------------------------------------------------------- the binary table
def _meta_float(meta, key):
    """meta[key] as a float, NaN when absent or not a number (the slave's speed_warning then says less)."""
    try:
        return float(meta[key])
    except (KeyError, TypeError, ValueError):
        return math.nan


def _landmark_section(table: WakeTable):
    """(landmarks or None, the reason there are none or ""): the table's landmark record, computed as
    the pythonfmu build does (:func:`aarwake.tanker.landmarks.table_landmarks`, the compiled kernel)."""
    from ..runtime.landmarks import LandmarkError
    from ..tanker.landmarks import table_landmarks

    try:
        return table_landmarks(table), ""
    except LandmarkError as exc:
        return None, str(exc)


def _table_bytes(table: WakeTable, landmarks=None, reason="") -> bytes:
    """The binary form of ``table``: float32 values if both vel and grad are float32 (as the
    generator writes them), else float64; either way the C code reads exactly the values the
    Python runtime uses (it converts to float64, which is exact). ``landmarks`` (a
    :class:`~aarwake.runtime.landmarks.Landmarks`, or None with the ``reason`` there are none)
    and the region rule of :mod:`aarwake.runtime.trust_regions` follow the grid."""
    vel, grad = np.asarray(table.vel), np.asarray(table.grad)
    dtype = np.float32 if vel.dtype == np.float32 and grad.dtype == np.float32 else np.float64
    axes = [np.ascontiguousarray(a, dtype="<f8") for a in (table.x_m, table.y_m, table.z_m)]
    arrays = axes + [
        np.ascontiguousarray(vel, dtype=np.dtype(dtype).newbyteorder("<")),
        np.ascontiguousarray(grad, dtype=np.dtype(dtype).newbyteorder("<")),
    ]
    n_lm = n_f = 0
    if landmarks is not None:
        n_lm, n_f = landmarks.sheet_yz_m.shape[:2]
        arrays += [
            np.ascontiguousarray(a, dtype="<f8")
            for a in (landmarks.x_m, landmarks.tip_yz_m, landmarks.kink_yz_m, landmarks.sheet_yz_m)
        ]
        reason = ""
    n_rule, rule_sizes, ratio_limit = _rule_planes()
    arrays.append(np.asarray(rule_sizes, dtype="<f8"))
    # the C reader takes at most 4096 bytes (a message, not data): cut at a character boundary
    reason_bytes = reason.encode("utf-8")[:2000].decode("utf-8", "ignore").encode("utf-8")
    body = b"".join(a.tobytes() for a in arrays) + reason_bytes
    nx, ny, nz = table.shape
    header = _HEADER.pack(
        TABLE_MAGIC,
        TABLE_VERSION,
        0x01020304,
        nx,
        ny,
        nz,
        np.dtype(dtype).itemsize,
        table.V_ref_mps,
        table.span_m,
        HEADER_BYTES + len(body),
        HEADER_BYTES,
        0,
        _meta_float(table.meta, "mach"),
        _meta_float(table.meta, "CL"),
        n_lm,
        n_f,
        n_rule,
        len(reason_bytes),
        ratio_limit,
    )
    assert len(header) == HEADER_BYTES
    return header + body


def write_binary_table(table: WakeTable, path, landmarks=None) -> Path:
    """Write ``table`` in the native FMU's binary form (docs/table_format.md) atomically.

    ``landmarks``: the table's landmark record; None computes it (:func:`_landmark_section`), False
    writes none (the FMU then warns, gives distances 0 and single_point_trusted false)."""
    path = Path(path)
    if landmarks is None:
        landmarks, reason = _landmark_section(table)
    else:
        landmarks, reason = (landmarks or None), ("" if landmarks else "the table was written without landmarks")
    with atomic_output(path) as fh:
        fh.write(_table_bytes(table, landmarks, reason))
    return path


def read_binary_table(path) -> dict:
    """The header fields and arrays of a binary table (for checks and ``aarwake info``); raises
    :class:`WakeTableError` naming the file if it is not one."""
    path = Path(path)
    data = path.read_bytes()
    if len(data) < HEADER_BYTES or data[:8] != TABLE_MAGIC:
        raise WakeTableError(f"wake table {path}: not an aarwake binary table (no AARWAKET header)")
    if len(data) < 12 or int.from_bytes(data[8:12], "little") != TABLE_VERSION or len(data) < HEADER_BYTES:
        raise WakeTableError(
            f"wake table {path}: format version {int.from_bytes(data[8:12], 'little')}, "
            f"this aarwake reads version {TABLE_VERSION} (re-export it with 'aarwake export-table')"
        )
    (
        magic,
        version,
        bom,
        nx,
        ny,
        nz,
        value_bytes,
        V_ref,
        span,
        size,
        header,
        _,
        mach,
        CL,
        n_lm,
        n_f,
        n_rule,
        n_reason,
        ratio_limit,
    ) = _HEADER.unpack_from(data)
    if (
        version != TABLE_VERSION
        or bom != 0x01020304
        or header != HEADER_BYTES
        or size != len(data)
        or value_bytes not in (4, 8)
    ):
        raise WakeTableError(
            f"wake table {path}: header does not match the file (version {version}, "
            f"{size} bytes declared, {len(data)} found)"
        )
    offset = HEADER_BYTES
    out = {
        "V_ref_mps": V_ref,
        "span_m": span,
        "value_bytes": value_bytes,
        "mach": mach,
        "CL": CL,
        "span_ratio_limit": ratio_limit,
    }
    for key, n in (("x", nx), ("y", ny), ("z", nz)):
        out[key] = np.frombuffer(data, "<f8", n, offset)
        offset += 8 * n
    dtype = "<f4" if value_bytes == 4 else "<f8"
    for key, shape in (("vel", (nx, ny, nz, 3)), ("grad", (nx, ny, nz, 3, 3))):
        count = int(np.prod(shape))
        out[key] = np.frombuffer(data, dtype, count, offset).reshape(shape)
        offset += value_bytes * count
    sections = []
    if n_lm:
        sections += [
            ("landmark_x_m", (n_lm,)),
            ("landmark_tip_yz_m", (n_lm, 2, 2)),
            ("landmark_kink_yz_m", (n_lm, 2, 2)),
            ("landmark_sheet_yz_m", (n_lm, n_f, 2)),
        ]
    sections += [(f"rule_{k}", (n_rule,)) for k in _RULE_KEYS]
    for key, shape in sections:
        count = int(np.prod(shape))
        out[key] = np.frombuffer(data, "<f8", count, offset).reshape(shape)
        offset += 8 * count
    out["no_landmarks_reason"] = data[offset : offset + n_reason].decode("utf-8")
    return out


def export_table(npz_path, output_path=None) -> Path:
    """Convert a ``.npz`` wake table into the native FMU's binary form; returns the file written.

    ``output_path`` defaults to the table's path with the suffix ``.awt``. The table is
    validated first (a bad one raises :class:`WakeTableError` naming the file and problem), and
    the output is written atomically.
    """
    npz_path = Path(npz_path)
    output_path = Path(npz_path.with_suffix(BINARY_TABLE_SUFFIX) if output_path is None else output_path)
    if output_path.suffix != BINARY_TABLE_SUFFIX:
        raise FmuBuildError(f"output path {output_path} must end in {BINARY_TABLE_SUFFIX}")
    return write_binary_table(load_table(npz_path), output_path)


# ---------------------------------------------------------------------- generated from the declaration
def _c_identifier(name):
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise FmuBuildError(f"variable name {name!r} is not a C identifier: the native FMU's header needs one")
    return name


def _c_string(text):
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _rule_planes():
    """The region rule of :mod:`aarwake.runtime.trust_regions` as the binary table carries it: the
    planes' count, their 4 x n sizes (x_spans, then the three radii, each over the planes) and the
    span-ratio limit; the .awt's section and the generated header both come from here."""
    from ..runtime.trust_regions import RULE

    n = len(RULE["x_spans"])
    sizes = [float(v) for k in _RULE_KEYS for v in RULE[k]]
    if any(len(RULE[k]) != n for k in _RULE_KEYS):
        raise FmuBuildError("trust_regions.RULE's lists differ in length: regenerate it with 'aarwake trust-regions'")
    return n, sizes, float(RULE["span_ratio_limit"])


_RULE_KEYS = ("x_spans", "tip_radius_spans", "kink_radius_spans", "sheet_half_thickness_spans")


def variables_header(variables, meta: dict, guid: str, table_source: str = "") -> str:
    """The C header of the native FMU: value references, types, causalities, names and starts of
    ``variables`` (the declaration), the rate signs, the GUID, the embedded table's name and the
    name of the table it was built from (``table_source``, for the table-naming warning), and the
    region rule a ``.npz`` given through ``table`` is used with (:func:`_rule_planes`)."""
    starts = declared.start_values(variables, meta)
    n_rule, rule_sizes, ratio_limit = _rule_planes()
    lines = [
        "/* Generated by aarwake.fmus.native from aarwake/runtime/variables.py and single_point.py's",
        " * _RATE_TERMS at FMU build time: do not edit; edit the declaration and rebuild. */",
        "#ifndef AARWAKE_NATIVE_VARIABLES_H",
        "#define AARWAKE_NATIVE_VARIABLES_H",
        "",
        f"#define AW_MODEL_IDENTIFIER {_c_string(NATIVE_MODEL_IDENTIFIER)}",
        f"#define AW_GUID {_c_string(guid)}",
        f"#define AW_EMBEDDED_TABLE {_c_string(EMBEDDED_TABLE_FILE)}",
        f"#define AW_EMBEDDED_TABLE_SOURCE {_c_string(Path(table_source).name)}",
        f"#define AW_RULE_PLANES {n_rule}",
        "#define AW_RULE {" + ", ".join(repr(v) for v in rule_sizes) + "}",
        f"#define AW_SPAN_RATIO_LIMIT {ratio_limit!r}",
        f"#define AW_N_VARIABLES {len(variables)}",
        f"#define AW_N_INPUTS {len(declared.names(variables, 'input'))}",
        f"#define AW_N_REAL_OUTPUTS {len(declared.names(variables, 'output', 'Real'))}",
        f"#define AW_N_BOOLEAN_OUTPUTS {len(declared.names(variables, 'output', 'Boolean'))}",
        f"#define AW_N_OTHER_OUTPUTS {len(declared.names(variables, 'output')) - len(declared.names(variables, 'output', 'Real')) - len(declared.names(variables, 'output', 'Boolean'))}",
        f"#define AW_N_PARAMETERS {len(declared.names(variables, 'parameter'))}",
        "",
    ]
    if any(v.type != "Real" for v in variables if v.causality == "input"):
        raise FmuBuildError("the native FMU takes Real inputs only; the declaration has another")
    for vr, v in enumerate(variables):
        lines.append(f"#define AW_VR_{_c_identifier(v.name)} {vr}")
    lines.append("")
    for k, name in enumerate(declared.names(variables, "output", "Real")):
        lines.append(f"#define AW_REAL_OUTPUT_INDEX_{name} {k}")
    lines += [
        "",
        f"#define AW_VARIABLE_TYPES {_c_string(''.join(v.type[0] for v in variables))}",
        f"#define AW_VARIABLE_CAUSALITIES {_c_string(''.join(v.causality[0] for v in variables))}",
        "#define AW_VARIABLE_NAMES {" + ", ".join(_c_string(v.name) for v in variables) + "}",
        # repr: the shortest decimal that reads back as the same double (strtod is exact)
        "#define AW_REAL_STARTS {"
        + ", ".join(repr(float(starts[v.name])) if v.type == "Real" and v.name in starts else "0.0" for v in variables)
        + "}",
        "#define AW_RATE_TERMS {" + ", ".join(f"{{{i}, {j}, {sign!r}}}" for i, j, sign in _RATE_TERMS) + "}",
        "",
        "#endif",
        "",
    ]
    return "\n".join(lines)


def model_description(variables, meta: dict, guid: str, source_files) -> bytes:
    """modelDescription.xml of the native FMU, from the declaration (as the pythonfmu FMU's)."""
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": "2.0",
            "modelName": NATIVE_MODEL_IDENTIFIER,
            "guid": guid,
            "description": "Tanker wake for air-to-air refuelling: wake velocity and Etkin's equivalent rates at the "
            "receiver CG, from a tabulated vortex-lattice free wake (aarwake; native C, no Python)",
            "author": "aarwake developers",
            "license": "MIT",
            "generationTool": f"aarwake {__version__} (native)",
            "variableNamingConvention": "structured",
            "numberOfEventIndicators": "0",
        },
    )
    cosim = ET.SubElement(
        root,
        "CoSimulation",
        {
            "modelIdentifier": NATIVE_MODEL_IDENTIFIER,
            "needsExecutionTool": "false",
            "canHandleVariableCommunicationStepSize": "true",
            "canInterpolateInputs": "false",
            "maxOutputDerivativeOrder": "0",
            "canRunAsynchronuously": "false",
            "canBeInstantiatedOnlyOncePerProcess": "false",
            "canNotUseMemoryManagementFunctions": "true",
            "canGetAndSetFMUstate": "false",
            "canSerializeFMUstate": "false",
            "providesDirectionalDerivative": "false",
        },
    )
    sources = ET.SubElement(cosim, "SourceFiles")
    for name in source_files:
        ET.SubElement(sources, "File", name=name)
    units = ET.SubElement(root, "UnitDefinitions")
    for name, exponents in declared.UNITS.items():
        ET.SubElement(ET.SubElement(units, "Unit", name=name), "BaseUnit", exponents)
    categories = ET.SubElement(root, "LogCategories")
    for status in ("Warning", "Discard", "Error"):
        ET.SubElement(
            categories, "Category", name=f"logStatus{status}", description=f"Log messages with fmi2{status} status."
        )
    ET.SubElement(root, "DefaultExperiment", DEFAULT_EXPERIMENT)
    model_variables = ET.SubElement(root, "ModelVariables")
    starts = declared.start_values(variables, meta)
    outputs = []
    for vr, v in enumerate(variables, start=0):
        attributes = {
            "name": v.name,
            "valueReference": str(vr),
            "description": _NATIVE_DESCRIPTIONS.get(v.name, v.description),
            "causality": v.causality,
        }
        if v.variability != "continuous":
            attributes["variability"] = v.variability
        scalar = ET.SubElement(model_variables, "ScalarVariable", attributes)
        typed = {}
        if v.name in starts:
            typed["start"] = repr(float(starts[v.name])) if v.type == "Real" else str(starts[v.name])
        if v.type == "Real":
            typed["unit"] = v.unit
        ET.SubElement(scalar, v.type, typed)
        if v.causality == "output":
            outputs.append(vr + 1)
    structure = ET.SubElement(root, "ModelStructure")
    for tag in ("Outputs", "InitialUnknowns"):  # every output is calculated at initialization too
        element = ET.SubElement(structure, tag)
        for index in outputs:
            ET.SubElement(element, "Unknown", index=str(index))
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


# ---------------------------------------------------------------------- compiling
def native_sources() -> list:
    """The C sources and headers of ``fmu_src/native/`` (the generated header is not among them)."""
    folder = fmu_source_path("native/aarwake_model.c").parent
    files = sorted(p for p in folder.iterdir() if p.suffix in (".c", ".h"))
    if not any(p.name == "aarwake_fmi2.c" for p in files):
        raise FmuBuildError(
            f"the native FMU's C sources are missing from {folder}: build from a source checkout "
            "of aarwake (pip install -e .)"
        )
    return files


def compiler_command() -> list:
    """The C compiler to use: ``$CC`` (split like a shell would) or ``cc``; FmuBuildError if neither is there."""
    cc = os.environ.get("CC", "").strip()
    command = shlex.split(cc) if cc else ["cc"]
    if shutil.which(command[0]) is None:
        where = f"CC={cc!r}" if cc else "'cc' on PATH"
        raise FmuBuildError(
            f"no C compiler: {where} was not found; install one (e.g. 'apt-get install gcc') or "
            "set CC to a C99 compiler"
        )
    return command


def platform_folder() -> str:
    """The FMI 2.0 binaries folder of this machine (linux64, darwin64, win64, ...)."""
    bits = "64" if sys.maxsize > 2**32 else "32"
    system = {"linux": "linux", "darwin": "darwin", "win32": "win"}.get(sys.platform)
    if system is None:
        raise FmuBuildError(f"no FMI 2.0 platform name for {sys.platform} ({platform.machine()})")
    return system + bits


def _shared_suffix():
    return {"darwin": ".dylib", "win32": ".dll"}.get(sys.platform, ".so")


def compile_binary(sources_dir, output_path, extra_flags=()) -> Path:
    """Compile every ``.c`` file of ``sources_dir`` into the shared library ``output_path``."""
    sources_dir, output_path = Path(sources_dir), Path(output_path)
    c_files = sorted(str(p) for p in sources_dir.glob("*.c"))
    # -ffp-contract=off: no fused multiply-adds, so the C code rounds as numpy does term by term;
    # -pthread: the shared embedded table's mutex (aarwake_table_cache.c; in libc itself on
    # glibc, macOS and the BSDs' libc links it with this flag)
    command = compiler_command() + [
        "-std=c99",
        "-O2",
        "-fPIC",
        "-shared",
        "-fvisibility=hidden",
        "-ffp-contract=off",
        "-pthread",
        "-Wall",
        "-Wextra",
        *extra_flags,
        f"-I{sources_dir}",
        "-o",
        str(output_path),
        *c_files,
        "-lm",
    ]
    output_path.parent.mkdir(parents=True, exist_ok=True)
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise FmuBuildError(f"compiling the native FMU failed ({' '.join(command)}):\n{done.stderr.strip()}")
    return output_path


# ---------------------------------------------------------------------- the FMU
def build_native_fmu(table_path=None, output_path=None, *, quiet=True) -> Path:
    """Build ``AARWakeNative.fmu`` from a ``.npz`` wake table and return its path.

    table_path: default the shipped table; output_path: default ``build/AARWakeNative.fmu``.
    A bad table, a missing compiler or a compile error raises (WakeTableError, FmuBuildError)
    and leaves the output as it was.
    """
    table_path = Path(default_table_path() if table_path is None else table_path)
    output_path = Path(default_native_fmu_path() if output_path is None else output_path)
    if output_path.suffix != ".fmu":
        raise FmuBuildError(f"output path {output_path} must end in .fmu")
    table = load_table(table_path)
    variables = declared.variables_of(declared.SINGLE_POINT_MODEL)
    sources = native_sources()
    # the landmarks as the pythonfmu build embeds them (a table without a marched wake has none)
    table_bytes = _table_bytes(table, *_landmark_section(table))
    # a GUID that names exactly this build's code, declaration and table (reproducible)
    digest = hashlib.sha256(table_bytes)
    for path in sources:
        digest.update(path.read_bytes())
    digest.update(variables_header(variables, table.meta, "", table_path).encode())
    guid = str(uuid.uuid5(uuid.NAMESPACE_OID, digest.hexdigest()))
    header = variables_header(variables, table.meta, guid, table_path)
    with tempfile.TemporaryDirectory(prefix="aarwake_native_") as work:
        work = Path(work)
        src = work / "sources"
        src.mkdir()
        for path in sources:
            shutil.copy2(path, src / path.name)
        (src / GENERATED_HEADER).write_text(header)
        binary = work / "binaries" / platform_folder() / (NATIVE_MODEL_IDENTIFIER + _shared_suffix())
        compile_binary(src, binary)
        c_files = sorted(p.name for p in src.glob("*.c"))
        entries = [
            ("modelDescription.xml", model_description(variables, table.meta, guid, c_files)),
            (f"resources/{EMBEDDED_TABLE_FILE}", table_bytes),
            (f"binaries/{platform_folder()}/{binary.name}", binary.read_bytes()),
        ]
        entries += [(f"sources/{p.name}", p.read_bytes()) for p in sorted(src.iterdir())]
        with atomic_output(output_path) as fh, zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED) as zf:
            for name, data in entries:
                zf.writestr(name, data)
    if not quiet:
        nx, ny, nz = table.shape
        print(
            f"wrote {output_path} from {table_path} (native C, grid {nx} x {ny} x {nz}, V_ref {table.V_ref_mps:g} m/s)"
        )
    return output_path
