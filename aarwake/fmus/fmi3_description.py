"""The FMI 3.0 model description and build description of a native FMU, from the one declaration.

The FMI 2.0 build's variables (:mod:`aarwake.runtime.variables`) in FMI 3.0's terms: a Real is a
``Float64`` with the same name, value reference, unit, description and start; a Boolean a
``Boolean``; a String a ``String`` with a ``Start`` element; a calculated parameter (V_tanker_used,
rho_used) keeps its causality and fixed variability and is an InitialUnknown, not an Output.
FMI 3.0 asks for one independent variable: ``time``, value reference one past the declared ones
(the glue, aarwake_fmi3.c, answers it). The ``instantiationToken`` is the FMI 2.0 build's GUID rule. The C sources are listed in
``sources/buildDescription.xml`` (FMI 3.0 has no SourceFiles element).
"""

from __future__ import annotations

from xml.etree import ElementTree as ET

from .. import __version__
from ..runtime import variables as declared

__all__ = ["model_description_fmi3", "build_description", "TIME_NAME"]

TIME_NAME = "time"
#: the FMI 3.0 type element of each declared type
_TYPES = {"Real": "Float64", "Boolean": "Boolean", "String": "String"}
#: the libraries the sources link beside libc (the CMakeLists.txt links them too)
_LIBRARIES = ("m",)


def model_description_fmi3(
    variables,
    meta: dict,
    token: str,
    model_identifier: str,
    description: str,
    default_experiment: dict,
    descriptions=None,
) -> bytes:
    """modelDescription.xml (FMI 3.0, co-simulation without event mode) of ``variables``;
    descriptions: name -> a variable's description where it differs from the declaration's."""
    descriptions = descriptions or {}
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": "3.0",
            "modelName": model_identifier,
            "instantiationToken": token,
            "description": description,
            "author": "aarwake developers",
            "license": "MIT",
            "generationTool": f"aarwake {__version__} (native, FMI 3.0)",
            "variableNamingConvention": "structured",
        },
    )
    ET.SubElement(
        root,
        "CoSimulation",
        {
            "modelIdentifier": model_identifier,
            "needsExecutionTool": "false",
            "canBeInstantiatedOnlyOncePerProcess": "false",
            "canGetAndSetFMUState": "false",
            "canSerializeFMUState": "false",
            "providesDirectionalDerivatives": "false",
            "providesAdjointDerivatives": "false",
            "providesPerElementDependencies": "false",
            "maxOutputDerivativeOrder": "0",
            "providesIntermediateUpdate": "false",
            "mightReturnEarlyFromDoStep": "false",
            "canReturnEarlyAfterIntermediateUpdate": "false",
            "hasEventMode": "false",
            "providesEvaluateDiscreteStates": "false",
            "canHandleVariableCommunicationStepSize": "true",
        },
    )
    units = ET.SubElement(root, "UnitDefinitions")
    used = {v.unit for v in variables if v.unit is not None} | {"s"}
    for name, exponents in [*declared.UNITS.items(), ("s", {"s": "1"})]:
        if name in used and units.find(f"Unit[@name='{name}']") is None:
            ET.SubElement(ET.SubElement(units, "Unit", name=name), "BaseUnit", exponents)
    categories = ET.SubElement(root, "LogCategories")
    for status in ("Warning", "Discard", "Error"):
        ET.SubElement(
            categories, "Category", name=f"logStatus{status}", description=f"Log messages with fmi3{status} status."
        )
    ET.SubElement(root, "DefaultExperiment", default_experiment)
    model_variables = ET.SubElement(root, "ModelVariables")
    starts = declared.start_values(variables, meta)
    outputs, initial_unknowns = [], []
    for vr, v in enumerate(variables):
        attributes = {
            "name": v.name,
            "valueReference": str(vr),
            "description": descriptions.get(v.name, v.description),
            "causality": v.causality,
        }
        if v.variability != "continuous" or v.type != "Real":
            attributes["variability"] = v.variability
        if v.type == "Real":
            attributes["unit"] = v.unit
        if v.name in starts and v.type != "String":
            attributes["start"] = repr(float(starts[v.name])) if v.type == "Real" else str(starts[v.name]).lower()
        element = ET.SubElement(model_variables, _TYPES[v.type], attributes)
        if v.type == "String" and v.name in starts:
            ET.SubElement(element, "Start", value=str(starts[v.name]))
        if v.causality == "output":
            outputs.append(vr)
        if v.causality in ("output", "calculatedParameter"):  # both are calculated at initialization
            initial_unknowns.append(vr)
    ET.SubElement(
        model_variables,
        "Float64",
        name=TIME_NAME,
        valueReference=str(len(variables)),
        causality="independent",
        variability="continuous",
        unit="s",
        description="simulation time, s",
    )
    structure = ET.SubElement(root, "ModelStructure")
    for tag, vrs in (("Output", outputs), ("InitialUnknown", initial_unknowns)):
        for vr in vrs:
            ET.SubElement(structure, tag, valueReference=str(vr))
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def build_description(model_identifier: str, c_files) -> bytes:
    """sources/buildDescription.xml: the C99 sources and the libraries of the binary."""
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    configuration = ET.SubElement(root, "BuildConfiguration", modelIdentifier=model_identifier)
    files = ET.SubElement(configuration, "SourceFileSet", language="C99")
    for name in c_files:
        ET.SubElement(files, "SourceFile", name=name)
    for library in _LIBRARIES:
        ET.SubElement(configuration, "Library", name=library)
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)
