"""The exception root of the seat-suspension application (``isd``)."""
from __future__ import annotations


class IsdError(ValueError):
    """A bad input to the application: a configuration, a specification or a role.

    Messages say where (``path:line:col`` for netlists, the key for
    configuration files) and why.
    """


class RoleError(IsdError):
    """A netlist's declared roles are missing or do not match the netlist."""


class SpecError(IsdError):
    """An optimisation specification is invalid (the message names the key)."""


class CheckError(ArithmeticError):
    """A numerical self-check failed (the message names the check and the numbers)."""
