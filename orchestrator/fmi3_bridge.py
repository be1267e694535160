"""One of our components as an FMI 3.0 co-simulation FMU (pythonfmu3): a pythonfmu3
Fmi3Slave that holds the component's own slave (components.common.fmi_adapter's
ComponentSlave, the FMI 2.0 class, used as a plain Python object) and hands every call on.

Shipped inside each FMI 3.0 FMU by `build3.py` (as the module hht_<id>_fmi3, beside the
component's sources). The variables keep their value references (both libraries number
them in registration order):
Real -> Float64, Integer -> Int32, Boolean, String; fmi3Get/SetFloat64 go to the
component's get_real/set_real in one call, do_step's bool becomes ok or discard, the FMU
state is the component's (saved in memory, serialised as its exact JSON), and what the
component logs reaches the FMI 3.0 logger with its status. What pythonfmu3's
modelDescription lacks is added from the component's declared `VARIABLES` (`to_xml`):
units, nominal, min/max, each output's direct dependencies, the FilePath type of file
parameters, and the independent variable `time` that FMI 3.0 requires (the last value
reference, so the others keep theirs).
"""
from __future__ import annotations

from xml.etree.ElementTree import Element, SubElement

from pythonfmu3 import Boolean, Float64, Fmi3Causality, Fmi3Slave, Fmi3Status, \
    Fmi3Variability, Int32, String
from pythonfmu3.enums import Fmi3Initial
from pythonfmu3.fmi3slave import Fmi3StepResult

VENDOR_TOOL = "hht-cosim"          # the requirements' annotation (fmi_adapter's VendorAnnotation)
FMI3_TYPES = {"Real": Float64, "Integer": Int32, "Boolean": Boolean, "String": String}


class ForwardedLog(list):
    """The component's log queue: each message it logs goes to the FMI 3.0 logger."""

    def __init__(self, bridge):
        super().__init__()
        self.bridge = bridge

    def append(self, message):
        self.bridge.log(message.msg, Fmi3Status(int(message.status)), message.category)


class ComponentBridge(Fmi3Slave):
    """The FMU's slave class: a subclass sets `component`, its ComponentSlave class."""

    component = None
    requirements, python = (), ""     # (module, pip line) pairs and requires-python

    def __init__(self, **kwargs):
        component_class = type(self).component
        super().__init__(**kwargs)
        self.modelName = component_class.__name__
        self.author, self.license = component_class.author, component_class.license
        self.default_experiment = component_class.default_experiment
        self.inner = component_class(instance_name=kwargs["instance_name"],
                                     resources=kwargs.get("resources"),
                                     visible=kwargs.get("visible", False))
        self.inner.log_queue = ForwardedLog(self)
        self.inner.REQUIREMENTS, self.inner.PYTHON = type(self).requirements, type(self).python
        self.time = 0.0
        for reference, variable in self.inner.vars.items():
            options = dict(causality=getattr(Fmi3Causality, variable.causality.name),
                           variability=getattr(Fmi3Variability, variable.variability.name),
                           description=variable.description,
                           getter=lambda r=reference, v=variable: self._get_one(v, r),
                           setter=lambda value, r=reference, v=variable:
                           self._set_one(v, r, value))
            if variable.initial is not None:
                options["initial"] = getattr(Fmi3Initial, variable.initial.name)
            kind = type(variable).__name__
            self.register_variable(FMI3_TYPES[kind](variable.name, **options))
        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous,
                                       getter=lambda: self.time))

    # ----- values: the component's own typed calls, same value references -------------
    def _get_one(self, variable, reference):
        getter = {"Real": self.inner.get_real, "Integer": self.inner.get_integer,
                  "Boolean": self.inner.get_boolean,
                  "String": self.inner.get_string}[type(variable).__name__]
        return getter([reference])[0]

    def _set_one(self, variable, reference, value):
        setter = {"Real": self.inner.set_real, "Integer": self.inner.set_integer,
                  "Boolean": self.inner.set_boolean,
                  "String": self.inner.set_string}[type(variable).__name__]
        setter([reference], [value])

    def get_float64(self, vrs):
        time = len(self.inner.vars)
        if time in vrs:
            return [self.time if vr == time else self.inner.get_real([vr])[0] for vr in vrs]
        return self.inner.get_real(vrs)

    def set_float64(self, vrs, values):
        self.inner.set_real(vrs, values)

    # ----- modes, step, state -----------------------------------------------------------
    def enter_initialization_mode(self):
        self.inner.enter_initialization_mode()

    def exit_initialization_mode(self):
        self.inner.exit_initialization_mode()

    def setup_experiment(self, start_time):
        self.time = start_time
        self.inner.setup_experiment(start_time, None, None)

    def do_step(self, current_time, step_size):
        ok = self.inner.do_step(current_time, step_size)
        if ok:
            self.time = current_time + step_size
        return Fmi3StepResult(status=Fmi3Status.ok if ok else Fmi3Status.discard)

    def terminate(self):
        self.inner.terminate()

    def _get_fmu_state(self):
        return {"inner": self.inner._get_fmu_state(), "time": self.time}

    def _set_fmu_state(self, state):
        self.time = state["time"]
        self.inner._set_fmu_state(state["inner"])

    # ----- modelDescription.xml ---------------------------------------------------------
    def to_xml(self, model_options=dict()) -> Element:
        component_class = type(self).component
        root = super().to_xml(model_options)
        described = self.inner.to_xml(model_options)     # FMI 2.0: units, structure
        root.set("description", described.get("description", ""))
        declared = {v.name: v for v in component_class.VARIABLES}
        position = list(root).index(root.find(next(
            tag for tag in ("LogCategories", "DefaultExperiment", "ModelVariables")
            if root.find(tag) is not None)))
        units = described.find("UnitDefinitions")
        if units is not None and root.find("UnitDefinitions") is None:
            root.insert(position, units)
            position += 1
        file_types = sorted({v.declared_type for v in declared.values() if v.declared_type})
        if file_types:
            definitions = Element("TypeDefinitions")
            for name in file_types:
                SubElement(definitions, "StringType", name=name)
            root.insert(position, definitions)
        references = {}
        for node in root.find("ModelVariables"):
            references[node.get("name")] = node.get("valueReference")
            variable = declared.get(node.get("name"))
            if variable is None:
                continue
            if node.tag == "Float64":
                node.set("unit", variable.unit)
                if variable.nominal != 1.0:
                    node.set("nominal", repr(float(variable.nominal)))
            if variable.declared_type is not None:
                node.set("declaredType", variable.declared_type)
            number = float if node.tag == "Float64" else int
            for attribute, bound in (("min", variable.minimum), ("max", variable.maximum)):
                if node.tag in ("Float64", "Int32") and bound is not None:
                    node.set(attribute, repr(number(bound)))
        inputs = [v.name for v in component_class.VARIABLES if v.causality == "input"]
        for unknown in root.find("ModelStructure").findall("Output"):
            depends = declared[self.vars[int(unknown.get("valueReference"))].name].depends_on
            unknown.set("dependencies", " ".join(
                references[n] for n in (inputs if depends is None else depends)))
        requirements = described.find(f"VendorAnnotations/Tool[@name='{VENDOR_TOOL}']")
        if requirements is not None:
            annotation = SubElement(SubElement(root, "Annotations"), "Annotation",
                                    type=VENDOR_TOOL)
            annotation.extend(list(requirements))
        return root
