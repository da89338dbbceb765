"""The controls of a controlled source: ``v(a)``, ``v(a,b)`` and ``i(Vx)`` terms.

Shared by the linear forms (:mod:`circuits.controlled`) and the behavioural sources
(:mod:`circuits.behavioural`), and read by :func:`circuits.consistency.cross_check`
(every ``i()`` must name an element with a branch current).
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .errors import SourceLoc
from .lexer import Token


@dataclass(frozen=True)
class Control:
    """One term ``gain · control`` of a linear controlled source.

    ``quantity`` is ``"v"`` (``args`` one or two nodes, the second ground by default)
    or ``"i"`` (``args`` the element whose branch current is read) [V or A].
    """

    quantity: str
    args: tuple[str, ...]
    gain: float
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)

    @property
    def text(self) -> str:
        return f"{self.quantity}({','.join(self.args)})"


def node_token(near: Token, name: str) -> Token:
    """A node-name token located at ``near`` (for the node mapper of a subcircuit)."""
    return Token(name, "word", near.loc)
