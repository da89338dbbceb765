"""The exception root of the seat-suspension application (``isd``)."""
from __future__ import annotations

from circuits.cliutil import error_text  # noqa: F401  (the one message format)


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


def _exit_codes() -> dict[type, int]:
    from analog.errors import EXIT_CODES as ANALOG
    return {**ANALOG, IsdError: 3, InputError: 2, CheckError: 3}


#: Exit codes of the commands for the application's exceptions (and those of ``analog``
#: below it), for ``circuits.cliutil.run_command``: bad input 2, a failed check 3.
EXIT_CODES = _exit_codes()
