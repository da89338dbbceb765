"""Exceptions of the numerical layer."""
from __future__ import annotations


class AnalogError(Exception):
    """The root of every exception the ``analog`` package raises on purpose."""


class SingularCircuitError(AnalogError, ArithmeticError):
    """The circuit's equations have no unique solution for this analysis.

    ``reason`` says why in circuit terms (e.g. "node 'n3' has no DC path to
    ground (C3, line 12)"); ``elements`` names the elements involved.
    """

    def __init__(self, reason: str, elements: tuple[str, ...] = ()):
        super().__init__(reason)
        self.reason = reason
        self.elements = elements


class ConvergenceError(AnalogError, ArithmeticError):
    """Newton–Raphson found no solution of a nonlinear circuit (after every fallback).

    The message is located (``path:line:col`` of the device most off) and names the
    unknown most off, the iteration count and what was tried; ``unknown`` and
    ``device`` hold those names.
    """

    def __init__(self, message: str, unknown: str = "", device: str = ""):
        super().__init__(message)
        self.reason = message
        self.unknown = unknown
        self.device = device


class AnalysisError(AnalogError, ValueError):
    """An analysis was asked for something the circuit does not have."""


class NgspiceError(AnalogError, RuntimeError):
    """ngspice failed, reported an error, or wrote an unreadable rawfile."""


class NgspiceNotFound(NgspiceError):
    """No ngspice executable on ``PATH``."""


class RawfileError(NgspiceError):
    """A rawfile (ngspice's or ours) whose header is malformed or whose data is short."""


#: Exit codes of the commands for this package's exceptions (``circuits.cliutil.run_command``):
#: an analysis the circuit cannot answer is bad input, a singular circuit a numerical failure.
EXIT_CODES = {AnalogError: 3, AnalysisError: 2, SingularCircuitError: 3, ConvergenceError: 3}
