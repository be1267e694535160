"""Warnings and errors to the host's FMI logger even when its debug logging is off.

pythonfmu 0.7 passes an FMU's messages to the host's fmi2CallbackLogger only when the host
instantiated it with loggingOn (its C++ PyLogger drops the rest), so by default a host
(fmpy, libcosim, the FMU compliance checker) shows none of them, not even the error that
fails fmi2Instantiate. FMI 2.0 (§2.1.5) makes loggingOn a switch of *debug* logging; like the
Reference FMUs, ours report warnings and errors always.

pythonfmu hands the slave the address of that C++ logger (`logger` keyword); its object
(pythonfmu 0.7 fmi2.cpp, `Fmi2Logger`, Linux x86-64 libstdc++ layout) holds the host's
fmi2CallbackFunctions. The route is taken only when the object reads back as expected
(pythonfmu 0.7, Linux x86-64, its instance name equal to ours, a logger function set);
otherwise messages take pythonfmu's own route alone (and the caller prints errors to stderr).
"""
from __future__ import annotations

import ctypes
import platform
import sys

from pythonfmu import __version__ as PYTHONFMU_VERSION


class CallbackFunctions(ctypes.Structure):
    """fmi2CallbackFunctions (fmi2FunctionTypes.h)."""
    _fields_ = [("logger", ctypes.c_void_p), ("allocate_memory", ctypes.c_void_p),
                ("free_memory", ctypes.c_void_p), ("step_finished", ctypes.c_void_p),
                ("component_environment", ctypes.c_void_p)]


class StdString(ctypes.Structure):
    """std::string of libstdc++ (pointer, length, 16-byte local buffer)."""
    _fields_ = [("data", ctypes.c_void_p), ("size", ctypes.c_size_t),
                ("local", ctypes.c_char * 16)]


class PythonFmuLogger(ctypes.Structure):
    """pythonfmu 0.7's Fmi2Logger: vtable, PyLogger's debugLogging_, instanceName_ and
    categories_ (a std::vector: three pointers), then the host's callbacks."""
    _fields_ = [("vtable", ctypes.c_void_p), ("debug_logging", ctypes.c_bool),
                ("instance_name", StdString), ("categories", ctypes.c_void_p * 3),
                ("functions", ctypes.POINTER(CallbackFunctions))]


WARNING, ERROR = 1, 3        # fmi2Status values

# fmi2CallbackLogger(componentEnvironment, instanceName, status, category, message, ...)
LOGGER_FUNCTION = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int,
                                   ctypes.c_char_p, ctypes.c_char_p)


def layout_known() -> bool:
    return (PYTHONFMU_VERSION.startswith("0.7.") and sys.platform.startswith("linux")
            and platform.machine() == "x86_64")


class HostLogger:
    """The host's fmi2CallbackLogger, reached through pythonfmu's logger object."""

    def __init__(self, logger: PythonFmuLogger, instance_name: str):
        self.logger = logger
        self.instance_name = instance_name.encode()
        self.call = LOGGER_FUNCTION(logger.functions.contents.logger)

    @classmethod
    def of(cls, address, instance_name: str) -> "HostLogger | None":
        """The host's logger behind pythonfmu's logger object at `address`, or None when
        it cannot be reached safely (in process, another pythonfmu or platform)."""
        if not isinstance(address, int) or address == 0 or not layout_known():
            return None
        logger = PythonFmuLogger.from_address(address)
        name = logger.instance_name
        expected = instance_name.encode()
        if (name.size != len(expected) or not name.data
                or ctypes.string_at(name.data, name.size) != expected
                or not logger.functions or not logger.functions.contents.logger):
            return None
        return cls(logger, instance_name)

    @property
    def debug_logging(self) -> bool:
        """Has the host turned pythonfmu's (debug) logging on? Then pythonfmu passes
        every message itself."""
        return bool(self.logger.debug_logging)

    def log(self, status: int, category: str, message: str) -> None:
        functions = self.logger.functions.contents
        # the message is a printf format for the host (FMI 2.0 §2.1.5): % escaped
        self.call(functions.component_environment, self.instance_name, int(status),
                  category.encode(), message.replace("%", "%%").encode())
