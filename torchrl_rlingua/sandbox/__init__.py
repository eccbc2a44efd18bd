"""The controller sandbox: static checks, run-time guards and isolation for LLM-written controller code.

A low layer: it imports only the standard library and numpy, never other ``torchrl_rlingua`` subpackages.
"""
from .checker import check_source
from .errors import ControllerTimeoutError, SandboxResourceError, UnsafeCodeError, Violation
from .api import ImportPath, compile_controller
from .errors import SandboxIsolationError
from .inprocess import SandboxedController
from .isolation.client import isolation_report
from .policy import SANDBOX_DEFAULTS

__all__ = [
    "UnsafeCodeError",
    "ControllerTimeoutError",
    "SandboxResourceError",
    "Violation",
    "check_source",
    "compile_controller",
    "SANDBOX_DEFAULTS",
    "SandboxedController",
    "SandboxIsolationError",
    "ImportPath",
    "isolation_report",
]
