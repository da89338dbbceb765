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


def error_text(exc: BaseException) -> str:
    """The message a command prints for ``exc``: one ``error:`` prefix, and located lines
    (``path:line:col: error: msg``) without their repeated severity."""
    import re
    text = re.sub(r"^(\S.*?:\d+:\d+): error: ", r"\1: ", str(exc), flags=re.M)
    return f"error: {text}"
