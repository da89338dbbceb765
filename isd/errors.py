"""The exception root of the seat-suspension application (``isd``)."""
from __future__ import annotations


class IsdError(Exception):
    """The root of every exception the ``isd`` package raises on purpose."""


class InputError(IsdError, ValueError):
    """A bad input to the application: a configuration, a specification or a role.

    Messages say where (``path:line:col`` for netlists, the key for
    configuration files) and why.  Commands exit 2 on it.
    """


class RoleError(InputError):
    """A netlist's declared roles are missing or do not match the netlist."""


class SpecError(InputError):
    """An optimisation specification is invalid (the message names the key)."""


class CheckError(IsdError, ArithmeticError):
    """A numerical self-check failed (the message names the check and the numbers).
    Commands exit 3 on it."""


def error_text(exc: BaseException) -> str:
    """The message a command prints for ``exc``: one ``error:`` prefix, and located lines
    (``path:line:col: error: msg``) without their repeated severity."""
    import re
    text = re.sub(r"^(\S.*?:\d+:\d+): error: ", r"\1: ", str(exc), flags=re.M)
    return f"error: {text}"
