"""An FMI 2 logger that collects an FMU's messages in Python (tests/test_fmus.py,
test_native_controller.py): what the FMU logged, whatever happens to the process's stdout."""

from ctypes import byref

from fmpy import calloc, free
from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.logging import addLoggerProxy


class Log:
    """Collects the FMU's log messages (fmi2CallbackLogger)."""

    def __init__(self):
        self.messages = []

    def callbacks(self):
        def logger(env, instance, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))
        self._logger = fmi2CallbackLoggerTYPE(logger)
        cb = fmi2CallbackFunctions()
        cb.logger = self._logger
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(cb))     # formats the C varargs before Python sees them
        self._cb = cb
        return cb

    def text(self):
        return "\n".join(m for _, _, m in self.messages)
