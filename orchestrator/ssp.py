"""SSP 1.0 (System Structure and Parameterization) export and import.

`hht export-ssp SCENARIO -o X.ssp` writes an archive with SystemStructure.ssd (components,
their connectors, inline parameter bindings, connections, default experiment) and every
FMU under resources/; libcosim and OMSimulator load it. `hht run X.ssp` turns an SSP back
into a scenario (fixed step; the step from the experiment annotation or --set) and runs it
with our master.
"""
from __future__ import annotations

import tempfile
import zipfile
from pathlib import Path
from xml.dom import minidom
from xml.etree import ElementTree as ET

import yaml

from .scenario import load_scenario

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
ET.register_namespace("ssd", SSD)
ET.register_namespace("ssc", SSC)
ET.register_namespace("ssv", SSV)
TYPES = {"Real": "Real", "Integer": "Integer", "Boolean": "Boolean", "String": "String",
         "Enumeration": "Integer"}


def tag(namespace, name):
    return f"{{{namespace}}}{name}"


def system_structure(scenario) -> bytes:
    root = ET.Element(tag(SSD, "SystemStructureDescription"), version="1.0", name=scenario.name)
    system = ET.SubElement(root, tag(SSD, "System"), name=scenario.name)
    elements = ET.SubElement(system, tag(SSD, "Elements"))
    for spec in scenario.components:
        component = ET.SubElement(elements, tag(SSD, "Component"), name=spec.name,
                                  source=f"resources/{spec.name}.fmu",
                                  type="application/x-fmu-sharedlibrary")
        connectors = ET.SubElement(component, tag(SSD, "Connectors"))
        for variable in spec.description.modelVariables:
            if variable.causality not in ("input", "output", "parameter"):
                continue
            connector = ET.SubElement(connectors, tag(SSD, "Connector"), name=variable.name,
                                      kind=variable.causality)
            attributes = {"unit": variable.unit} if getattr(variable, "unit", None) else {}
            ET.SubElement(connector, tag(SSC, TYPES[variable.type]), attributes)
        if spec.parameters:
            variables = {v.name: v for v in spec.description.modelVariables}
            bindings = ET.SubElement(component, tag(SSD, "ParameterBindings"))
            binding = ET.SubElement(bindings, tag(SSD, "ParameterBinding"))
            values = ET.SubElement(binding, tag(SSD, "ParameterValues"))
            parameter_set = ET.SubElement(values, tag(SSV, "ParameterSet"), version="1.0",
                                          name=f"{spec.name}_parameters")
            parameters = ET.SubElement(parameter_set, tag(SSV, "Parameters"))
            for name, value in spec.parameters.items():
                parameter = ET.SubElement(parameters, tag(SSV, "Parameter"), name=name)
                kind = TYPES[variables[name].type]
                text = {"Real": lambda v: repr(float(v)), "Integer": lambda v: str(int(v)),
                        "Boolean": lambda v: str(bool(v)).lower()}.get(kind, str)(value)
                ET.SubElement(parameter, tag(SSV, kind), value=text)
    connections = ET.SubElement(system, tag(SSD, "Connections"))
    for connection in scenario.connections:
        ET.SubElement(connections, tag(SSD, "Connection"), startElement=connection.source,
                      startConnector=connection.output, endElement=connection.target,
                      endConnector=connection.input)
    experiment = scenario.experiment
    ET.SubElement(root, tag(SSD, "DefaultExperiment"), startTime=repr(experiment["start_time"]),
                  stopTime=repr(experiment["stop_time"]))
    return minidom.parseString(ET.tostring(root, "utf-8")).toprettyxml(
        indent="  ", encoding="UTF-8")


def export_ssp(scenario_path, output, overrides=()) -> Path:
    scenario = load_scenario(scenario_path, overrides)
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(output, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("SystemStructure.ssd", system_structure(scenario))
        for spec in scenario.components:
            archive.write(spec.fmu, f"resources/{spec.name}.fmu")
    return output


def scenario_from_ssp(path, step: float, folder: Path) -> Path:
    """Unpack an SSP and write the equivalent scenario YAML (fixed step) into `folder`."""
    with zipfile.ZipFile(path) as archive:
        archive.extractall(folder)
    root = ET.parse(folder / "SystemStructure.ssd").getroot()
    system = root.find(tag(SSD, "System"))
    components = []
    for component in system.find(tag(SSD, "Elements")).findall(tag(SSD, "Component")):
        parameters = {}
        for parameter in component.iter(tag(SSV, "Parameter")):
            value_node = next(iter(parameter))
            kind, value = value_node.tag.split("}")[1], value_node.get("value")
            parameters[parameter.get("name")] = (float(value) if kind == "Real" else
                                                 int(value) if kind == "Integer" else
                                                 value == "true" if kind == "Boolean" else value)
        components.append({"name": component.get("name"),
                           "fmu": str(folder / component.get("source")),
                           "parameters": parameters})
    connections = [f"{c.get('startElement')}.{c.get('startConnector')} -> "
                   f"{c.get('endElement')}.{c.get('endConnector')}"
                   for c in system.find(tag(SSD, "Connections")) or []]
    default = root.find(tag(SSD, "DefaultExperiment"))
    experiment = {"start_time": float(default.get("startTime", 0.0)) if default is not None
                  else 0.0, "stop_time": float(default.get("stopTime")) if default is not None
                  else 1.0, "step": step, "algorithm": "fixed"}
    scenario = {"name": Path(path).stem, "components": components, "connections": connections,
                "experiment": experiment,
                "logging": {"output": str(Path("logs") / f"{Path(path).stem}.mcap")}}
    target = folder / f"{Path(path).stem}.yaml"
    target.write_text(yaml.safe_dump(scenario, sort_keys=False))
    return target


def unpack_for_run(path, step: float = 1e-3) -> Path:
    return scenario_from_ssp(path, step, Path(tempfile.mkdtemp(prefix="hht_ssp_")))
