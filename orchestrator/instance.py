"""One FMI 2.0 co-simulation instance through fmpy, with its log captured.

The master and the tests talk to FMUs only through this class: typed get/set by variable
name, the FMU's log messages collected (status, text) instead of printed, and the FMU
state calls. Works for any FMI 2.0 CS FMU, not only ours.
"""
from __future__ import annotations

from ctypes import byref

from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2Boolean, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE,
                       fmi2Integer, fmi2Real, fmi2True, fmi2ValueReference)
from fmpy.logging import addLoggerProxy

STATUS_NAMES = ("ok", "warning", "discard", "error", "fatal", "pending")
C_TYPES = {"Real": fmi2Real, "Integer": fmi2Integer, "Enumeration": fmi2Integer,
           "Boolean": fmi2Boolean}


class FmuInstance:
    """An instantiated FMU; `messages` holds (status, text) of everything it logged."""

    def __init__(self, path, instance_name: str, description=None, unzip_directory=None):
        self.path = str(path)
        self.name = instance_name
        self.description = description or read_model_description(self.path)
        self.variables = {v.name: v for v in self.description.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = self._logger
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self._callbacks))
        self.fmu = FMU2Slave(guid=self.description.guid,
                             unzipDirectory=unzip_directory or extract(self.path),
                             modelIdentifier=self.description.coSimulation.modelIdentifier,
                             instanceName=instance_name)
        try:
            self.fmu.instantiate(loggingOn=True, callbacks=self._callbacks)
        except Exception as error:
            raise RuntimeError(f"{instance_name}: could not instantiate {self.path}: "
                               + ("; ".join(self.errors()) or str(error))) from None

    def _log(self, environment, instance, status, category, message):
        self.messages.append((int(status), message.decode(errors="replace") if message else ""))

    def initialize(self, parameters: dict | None = None, start_time: float = 0.0,
                   stop_time: float | None = None):
        self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
        self.fmu.enterInitializationMode()
        self.set(parameters or {})
        self.fmu.exitInitializationMode()

    def set(self, values: dict):
        """Set variables by name, one fmi2Set<Type> call per type."""
        batches = {}
        for name, value in values.items():
            variable = self.variables[name]
            batches.setdefault(variable.type, ([], []))
            batches[variable.type][0].append(variable.valueReference)
            batches[variable.type][1].append(value)
        for kind, (references, items) in batches.items():
            if kind == "Real":
                self.fmu.setReal(references, [float(v) for v in items])
            elif kind in ("Integer", "Enumeration"):
                self.fmu.setInteger(references, [int(v) for v in items])
            elif kind == "Boolean":
                self.fmu.setBoolean(references, [bool(v) for v in items])
            else:
                self.fmu.setString(references, [str(v) for v in items])

    def reader(self, names):
        """A function returning the values of `names` (the hot path of the master): one
        direct fmi2GetReal/Integer/Boolean per type on preallocated ctypes arrays."""
        names = list(names)
        if not names:
            return lambda: []
        kinds = {}
        for position, name in enumerate(names):
            kinds.setdefault(self.variables[name].type, []).append(position)
        if "String" in kinds:
            return lambda: self.get_many(names)
        if list(kinds) == ["Real"]:
            function, component, references, count, buffer = self._typed_call(
                "fmi2GetReal", "Real", names)

            def read():
                status = function(component, references, count, buffer)
                if status > 1:
                    raise FMICallException(function="fmi2GetReal", status=status)
                return buffer[:]
            return read
        calls = []
        for kind, positions in kinds.items():
            function_name = "fmi2Get" + ("Integer" if kind == "Enumeration" else kind)
            calls.append((positions, kind == "Boolean", function_name,
                          self._typed_call(function_name, kind, [names[p] for p in positions])))

        def read_mixed():
            values = [None] * len(names)
            for positions, boolean, function_name, (function, component, references, count,
                                                   buffer) in calls:
                status = function(component, references, count, buffer)
                if status > 1:
                    raise FMICallException(function=function_name, status=status)
                for position, value in zip(positions, buffer):
                    values[position] = bool(value) if boolean else value
            return values
        return read_mixed

    def writer(self, names):
        """A function setting `names` to a list of values (direct fmi2SetReal when Real)."""
        names = list(names)
        if not names or {self.variables[n].type for n in names} != {"Real"}:
            return lambda values: self.set(dict(zip(names, values)))
        function, component, references, count, buffer = self._typed_call("fmi2SetReal", "Real",
                                                                          names)

        def write(values):
            buffer[:] = values
            status = function(component, references, count, buffer)
            if status > 1:
                raise FMICallException(function="fmi2SetReal", status=status)
        return write

    def _typed_call(self, function_name, kind, names):
        """(C function, component, value references, count, value buffer) for a direct
        fmi2Get/Set<kind> of `names` on preallocated ctypes arrays."""
        count = len(names)
        references = (fmi2ValueReference * count)(*[self.variables[n].valueReference
                                                    for n in names])
        return (self.fmu._functions[function_name], self.fmu.component, references, count,
                (C_TYPES[kind] * count)())

    def stepper(self):
        """A function do_step(t, h) -> fmi2Status calling fmi2DoStep directly."""
        function, component = self.fmu._functions["fmi2DoStep"], self.fmu.component
        return lambda time, step: function(component, time, step, fmi2True)

    def get(self, name: str):
        return self.get_many([name])[0]

    def get_many(self, names) -> list:
        """Values of the named variables, one fmi2Get<Type> call per type."""
        names = list(names)
        positions, results = {}, [None] * len(names)
        for position, name in enumerate(names):
            variable = self.variables[name]
            positions.setdefault(variable.type, []).append((position, variable.valueReference))
        for kind, entries in positions.items():
            references = [reference for _, reference in entries]
            if kind == "Real":
                values = self.fmu.getReal(references)
            elif kind in ("Integer", "Enumeration"):
                values = self.fmu.getInteger(references)
            elif kind == "Boolean":
                values = [bool(v) for v in self.fmu.getBoolean(references)]
            else:
                values = [v.decode() for v in self.fmu.getString(references)]
            for (position, _), value in zip(entries, values):
                results[position] = value
        return results

    def errors(self) -> list[str]:
        """Messages logged with status error or fatal."""
        return [text for status, text in self.messages if status >= 3]

    def close(self):
        try:
            self.fmu.terminate()
        finally:
            self.fmu.freeInstance()
