"""Build the native (C) single-point FMU, ``AARWakeNative.fmu``.

:func:`build_native_fmu` is what ``python build_fmu.py --native`` runs:

1. the table is loaded and validated (:func:`aarwake.runtime.table.load_table`) and written in
   the binary form the C code reads (:mod:`aarwake.fmus.awt`, docs/table_format.md) as
   ``resources/wake_table.awt``, with the table's wake landmarks (computed as the pythonfmu build
   does, :func:`aarwake.tanker.landmarks.table_landmarks`) and the region rule's sizes
   (:mod:`aarwake.runtime.trust_regions`);
2. two C headers are generated: ``aarwake_native_variables.h`` (value references, types,
   causalities, names, starts, the rate signs; the calculated parameters V_tanker_used and
   rho_used among them) from :mod:`aarwake.runtime.variables` and
   ``single_point._RATE_TERMS``, the one declaration (the C sources assert at compile time that
   they compute exactly the declared outputs in the declared order), and ``aarwake_awt_layout.h``
   (the binary table's offsets and limits) from :mod:`aarwake.fmus.awt`;
3. ``fmu_src/native/`` (the C sources, headers and CMakeLists.txt) and the generated headers go
   into ``sources/`` (the .c files listed in the model description's SourceFiles) and are built
   into ``binaries/<platform>/AARWakeNative.<ext>`` by cmake, or by one compiler call where cmake
   is not installed (:mod:`aarwake.fmus.cbuild`, docs/native_build.md);
4. the model description is generated from the same declaration (the pythonfmu FMU's
   variables, value references, units, descriptions and starts); the FMU is zipped atomically.

The native FMU reads ``.awt`` tables only; :func:`export_table` (``aarwake export-table``)
converts a ``.npz`` (what ``aarwake regenerate`` writes).
"""

from __future__ import annotations

import hashlib
import re
import shutil
import tempfile
import uuid
from pathlib import Path
from xml.etree import ElementTree as ET

from .. import __version__
from ..errors import FmuBuildError
from ..runtime import variables as declared
from ..runtime.single_point import _RATE_TERMS
from ..runtime.table import load_table
from ..shipped import default_table_path, fmu_source_path
from .awt import (
    BINARY_TABLE_SUFFIX,
    HEADER_BYTES,
    LAYOUT_HEADER,
    TABLE_MAGIC,
    TABLE_VERSION,
    export_table,
    landmark_section,
    layout_header,
    read_binary_table,
    table_bytes,
    write_binary_table,
)
from .build import write_fmu_zip
from .cbuild import compile_binary, compiler_command, platform_folder, shared_suffix
from .fmi3_description import build_description, model_description_fmi3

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
    "package_native_fmu",
    "native_sources",
]

#: the native FMU's model identifier (its binary's name); it carries the single-point variables
NATIVE_MODEL_IDENTIFIER = "AARWakeNative"
EMBEDDED_TABLE_FILE = "wake_table.awt"
GENERATED_HEADER = "aarwake_native_variables.h"
#: what the pythonfmu slave declares as its DefaultExperiment (fmu_src/aarwake_wake_slave.py)
DEFAULT_EXPERIMENT = {"startTime": "0.0", "stopTime": "10.0", "stepSize": "0.01"}
#: the one description that differs from the declaration's: the native FMU reads .awt tables
_NATIVE_DESCRIPTIONS = {
    "table": "path of another wake-table file to use instead of the embedded one, in its binary form (.awt, "
    "'aarwake export-table TABLE.npz' writes it; a .npz is refused with that advice); empty = embedded",
}


def default_native_fmu_path(fmi_version: int = 2) -> Path:
    """``build/AARWakeNative.fmu`` in the current directory (FMI 3.0: ``build/fmi3/AARWakeNative.fmu``,
    beside the FMI 2.0 build and named after the same model identifier)."""
    folder = Path("build") if fmi_version == 2 else Path("build") / f"fmi{fmi_version}"
    return folder / f"{NATIVE_MODEL_IDENTIFIER}.fmu"


# ---------------------------------------------------------------------- generated from the declaration
def _c_identifier(name):
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise FmuBuildError(f"variable name {name!r} is not a C identifier: the native FMU's header needs one")
    return name


def _c_string(text):
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def variables_header(
    variables, meta: dict, guid: str, table_source: str = "", model_identifier: str = NATIVE_MODEL_IDENTIFIER
) -> str:
    """The C header of a native FMU: value references, types, causalities, names and starts of
    ``variables`` (the declaration), the rate signs, the GUID, the embedded table's name, the
    name of the table it was built from (``table_source``, for the table-naming warning) and the
    model identifier (the library's name, the messages' first word)."""
    starts = declared.start_values(variables, meta)
    lines = [
        "/* Generated by aarwake.fmus.native from aarwake/runtime/variables.py and single_point.py's",
        " * _RATE_TERMS at FMU build time: do not edit; edit the declaration and rebuild. */",
        "#ifndef AARWAKE_NATIVE_VARIABLES_H",
        "#define AARWAKE_NATIVE_VARIABLES_H",
        "",
        f"#define AW_MODEL_IDENTIFIER {_c_string(_c_identifier(model_identifier))}",
        f"#define AW_GUID {_c_string(guid)}",
        f"#define AW_EMBEDDED_TABLE {_c_string(EMBEDDED_TABLE_FILE)}",
        f"#define AW_EMBEDDED_TABLE_SOURCE {_c_string(Path(table_source).name)}",
        f"#define AW_N_VARIABLES {len(variables)}",
        f"#define AW_N_INPUTS {len(declared.names(variables, 'input'))}",
        f"#define AW_N_REAL_OUTPUTS {len(declared.names(variables, 'output', 'Real'))}",
        f"#define AW_N_BOOLEAN_OUTPUTS {len(declared.names(variables, 'output', 'Boolean'))}",
        f"#define AW_N_OTHER_OUTPUTS {len(declared.names(variables, 'output')) - len(declared.names(variables, 'output', 'Real')) - len(declared.names(variables, 'output', 'Boolean'))}",
        f"#define AW_N_PARAMETERS {len(declared.names(variables, 'parameter'))}",
        f"#define AW_N_CALCULATED_PARAMETERS {len(declared.names(variables, 'calculatedParameter'))}",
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


#: the single-point native FMU's description (the model description's)
NATIVE_DESCRIPTION = (
    "Tanker wake for air-to-air refuelling: wake velocity and Etkin's equivalent rates at the receiver CG, from a "
    "tabulated vortex-lattice free wake (aarwake; native C, no Python)"
)


def model_description(
    variables,
    meta: dict,
    guid: str,
    source_files,
    model_identifier: str = NATIVE_MODEL_IDENTIFIER,
    description: str = NATIVE_DESCRIPTION,
    descriptions=None,
) -> bytes:
    """modelDescription.xml (FMI 2.0) of a native FMU, from the declaration (as the pythonfmu FMU's).

    descriptions: name -> a variable's description where the native FMU's differs (default
    the single-point FMU's, :data:`_NATIVE_DESCRIPTIONS`)."""
    descriptions = _NATIVE_DESCRIPTIONS if descriptions is None else descriptions
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": "2.0",
            "modelName": model_identifier,
            "guid": guid,
            "description": description,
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
            "modelIdentifier": model_identifier,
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
    outputs, initial_unknowns = [], []
    for vr, v in enumerate(variables, start=0):
        attributes = {
            "name": v.name,
            "valueReference": str(vr),
            "description": descriptions.get(v.name, v.description),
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
        if v.causality in ("output", "calculatedParameter"):  # both are calculated at initialization
            initial_unknowns.append(vr + 1)
    structure = ET.SubElement(root, "ModelStructure")
    for tag, indices in (("Outputs", outputs), ("InitialUnknowns", initial_unknowns)):
        element = ET.SubElement(structure, tag)
        for index in indices:
            ET.SubElement(element, "Unknown", index=str(index))
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


# ---------------------------------------------------------------------- the FMU
#: the models of fmu_src/native/ (aarwake_<model>_model.c implements aarwake_model_api.h) and the
#: glue of each FMI version; an FMU's sources/ hold one of each and the files they share
MODEL_SOURCE = "aarwake_{model}_model"
GLUE_SOURCE = {2: "aarwake_fmi2.c", 3: "aarwake_fmi3.c"}
FMI_HEADER_PREFIX = {2: "fmi2", 3: "fmi3"}


def native_sources(model: str = "point", fmi_version: int = 2) -> list:
    """The files of ``fmu_src/native/`` that go into the FMU's ``sources/``: the C sources and
    headers and CMakeLists.txt of ``model`` (``point``: AARWakeNative) with the glue and headers
    of ``fmi_version`` (2 or 3); not the other models' or the other version's files, and not the
    generated headers."""
    folder = fmu_source_path("native/aarwake_model.c").parent
    if fmi_version not in GLUE_SOURCE:
        raise FmuBuildError(f"FMI version {fmi_version!r}: the native FMUs are built for FMI 2 or 3")
    own_model = MODEL_SOURCE.format(model=model)
    glue = GLUE_SOURCE[fmi_version]

    def belongs(p):
        other = re.fullmatch(r"aarwake_(\w+?)_model(_\w+)?\.[ch]", p.name)
        if other and other.group(1) != model:
            return False  # another model's (aarwake_<model>_model.c and its aarwake_<model>_model_*.c helpers)
        glue_file = re.fullmatch(r"aarwake_fmi(\d)\w*\.[ch]", p.name)
        if glue_file and int(glue_file.group(1)) != fmi_version:
            return False  # the other standard's glue (aarwake_fmiN.c and its aarwake_fmiN_*.c)
        if re.fullmatch(r"fmi\d\w*\.h", p.name) and not p.name.startswith(FMI_HEADER_PREFIX[fmi_version]):
            return False  # the other standard's headers
        return p.suffix in (".c", ".h") or p.name == "CMakeLists.txt"

    files = sorted(p for p in folder.iterdir() if belongs(p))
    names = {p.name for p in files}
    if glue not in names or own_model + ".c" not in names or "CMakeLists.txt" not in names:
        raise FmuBuildError(
            f"the native FMU's C sources ({glue}, {own_model}.c, CMakeLists.txt) are missing from {folder}: "
            "build from a source checkout of aarwake (pip install -e .)"
        )
    return files


def build_native_fmu(table_path=None, output_path=None, *, quiet=True, cmake=None, fmi_version=2) -> Path:
    """Build ``AARWakeNative.fmu`` from a ``.npz`` wake table and return its path.

    table_path: default the shipped table; output_path: default ``build/AARWakeNative.fmu``;
    cmake: build with cmake (True), with one compiler call (False), or cmake when it is
    installed (None); fmi_version: 2 (FMI 2.0) or 3 (FMI 3.0, the same model source). A bad
    table, a missing compiler or a compile error raises (WakeTableError, FmuBuildError) and
    leaves the output as it was.
    """
    table_path = Path(default_table_path() if table_path is None else table_path)
    output_path = Path(default_native_fmu_path(fmi_version) if output_path is None else output_path)
    table = load_table(table_path)
    # the landmarks as the pythonfmu build embeds them (a table without a marched wake has none)
    table_data = table_bytes(table, *landmark_section(table))
    package_native_fmu(
        model="point",
        model_identifier=NATIVE_MODEL_IDENTIFIER,
        variables=declared.variables_of(declared.SINGLE_POINT_MODEL),
        meta=table.meta,
        table_source=table_path,
        resources=[(EMBEDDED_TABLE_FILE, table_data)],
        output_path=output_path,
        fmi_version=fmi_version,
        cmake=cmake,
    )
    if not quiet:
        nx, ny, nz = table.shape
        print(
            f"wrote {output_path} from {table_path} (native C, FMI {fmi_version}.0, grid {nx} x {ny} x {nz}, "
            f"V_ref {table.V_ref_mps:g} m/s)"
        )
    return output_path


def package_native_fmu(
    *,
    model: str,
    model_identifier: str,
    variables,
    meta: dict,
    resources,
    output_path,
    table_source="",
    description: str = NATIVE_DESCRIPTION,
    descriptions=None,
    fmi_version: int = 2,
    cmake=None,
    generated=(),
) -> Path:
    """Compile the native model ``model`` (``fmu_src/native/aarwake_<model>_model.c``) with the glue
    of ``fmi_version`` and zip the FMU ``output_path`` atomically.

    variables: the declaration (:mod:`aarwake.runtime.variables`) the generated header and the
    model description are made from; meta: the table's meta (table-dependent starts);
    resources: (file name, bytes) pairs written into ``resources/``; table_source: the table the
    embedded one was made from (for the table-naming warning); description, descriptions: the
    model description's text and per-variable overrides (:func:`model_description`); generated: more
    generated headers of the model, (file name, text) pairs written beside the sources."""
    output_path = Path(output_path)
    if output_path.suffix != ".fmu":
        raise FmuBuildError(f"output path {output_path} must end in .fmu")
    sources = native_sources(model, fmi_version)
    resources = list(resources)
    descriptions = _NATIVE_DESCRIPTIONS if descriptions is None else descriptions
    # a GUID that names exactly this build's code, declaration, resources and standard (reproducible)
    digest = hashlib.sha256(f"FMI {fmi_version}".encode())
    for name, data in resources:
        digest.update(name.encode() + b"\0" + data)
    for path in sources:
        digest.update(path.read_bytes())
    digest.update(variables_header(variables, meta, "", table_source, model_identifier).encode())
    digest.update(layout_header().encode())
    for name, text in generated:
        digest.update(name.encode() + b"\0" + text.encode())
    guid = str(uuid.uuid5(uuid.NAMESPACE_OID, digest.hexdigest()))
    folder = platform_folder(fmi_version)
    with tempfile.TemporaryDirectory(prefix="aarwake_native_") as work:
        work = Path(work)
        src = work / "sources"
        src.mkdir()
        for path in sources:
            shutil.copy2(path, src / path.name)
        (src / GENERATED_HEADER).write_text(variables_header(variables, meta, guid, table_source, model_identifier))
        (src / LAYOUT_HEADER).write_text(layout_header())
        for name, text in generated:
            (src / name).write_text(text)
        c_files = sorted(p.name for p in src.glob("*.c"))
        if fmi_version == 3:
            xml = model_description_fmi3(
                variables, meta, guid, model_identifier, description, DEFAULT_EXPERIMENT, descriptions
            )
            (src / "buildDescription.xml").write_bytes(build_description(model_identifier, c_files))
        else:
            xml = model_description(variables, meta, guid, c_files, model_identifier, description, descriptions)
        binary = work / "binaries" / folder / (model_identifier + shared_suffix())
        compile_binary(src, binary, cmake=cmake, fmi_version=fmi_version)
        entries = [("modelDescription.xml", xml)]
        entries += [(f"resources/{name}", data) for name, data in resources]
        entries.append((f"binaries/{folder}/{binary.name}", binary.read_bytes()))
        entries += [(f"sources/{p.name}", p.read_bytes()) for p in sorted(src.iterdir())]
        write_fmu_zip(output_path, entries)
    return output_path
