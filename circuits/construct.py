"""Frozen dataclass instances made without their generated ``__init__``.

A frozen dataclass's ``__init__`` sets every field through ``object.__setattr__`` (its
own ``__setattr__`` refuses), defaults included: 3–5 µs for an element of a dozen
fields, a third of a card's budget in a 100 000-card netlist.  :func:`construct` sets
only the fields given; a default is read from the class, where ``dataclasses`` keeps
it, so the object is indistinguishable (fields, equality, hash, ``repr``, ``replace``,
pickling) from ``cls(**fields)`` and it is smaller (the defaults are not stored per
instance).
"""
from __future__ import annotations

import dataclasses
import keyword

_new = object.__new__
_set = object.__setattr__
_NO_PLAN = object()
_LOCALS = frozenset({"_new_", "_cls_", "_o_", "_d_"})  # the names a generated maker uses
#: per class: (the names ``__init__`` takes, the required ones), or None for a class its
#: own ``__init__`` must build (``__post_init__``, default factories, defaults that are
#: not class attributes)
_PLAN: dict[type, tuple[frozenset, frozenset] | None] = {}


def _plan(cls: type) -> tuple[frozenset, frozenset] | None:
    fs = dataclasses.fields(cls)
    if hasattr(cls, "__post_init__") or any(
            not f.init or f.default_factory is not dataclasses.MISSING
            or (f.default is not dataclasses.MISSING
                and getattr(cls, f.name, _NO_PLAN) is not f.default) for f in fs):
        return None
    return (frozenset(f.name for f in fs),
            frozenset(f.name for f in fs if f.default is dataclasses.MISSING))


def construct(cls: type, /, **fields):
    """``cls(**fields)`` for a frozen dataclass ``cls``, without its ``__init__``.

    Parameters
    ----------
    cls : type
        A frozen dataclass; one with ``__post_init__`` or a default factory is built by
        its own ``__init__``.
    **fields
        Field values by name (an unknown name or a missing required one raises
        :class:`TypeError`, as ``cls(**fields)`` does: it is called to say so).
    """
    plan = _PLAN.get(cls, _NO_PLAN)
    if plan is _NO_PLAN:
        plan = _PLAN[cls] = _plan(cls)
    if plan is None or not (fields.keys() <= plan[0] and plan[1] <= fields.keys()):
        return cls(**fields)
    obj = _new(cls)
    for name, value in fields.items():
        _set(obj, name, value)
    return obj


def maker(cls: type, *names: str):
    """``make(*values)`` → ``cls(**dict(zip(names, values)))``, the names checked once here.

    For the card shape built 100 000 times a netlist (``R1 a b 10``): a function with
    those parameters that stores them in the instance's ``__dict__`` (what
    ``object.__setattr__`` does for a class without slots): 0.5 µs, against 1.8 µs setting the
    fields one by one and :func:`construct`'s 3 µs.
    """
    plan = _PLAN.get(cls, _NO_PLAN)
    if plan is _NO_PLAN:
        plan = _PLAN[cls] = _plan(cls)
    if plan is None or not (set(names) <= plan[0] and plan[1] <= set(names)):
        return lambda *values: cls(**dict(zip(names, values)))
    if hasattr(cls, "__slots__") or not all(
            n.isidentifier() and not keyword.iskeyword(n) and n not in _LOCALS for n in names):
        def make(*values):
            obj = _new(cls)
            for name, value in zip(names, values):
                _set(obj, name, value)
            return obj
        return make
    stores = "".join(f"    _d_[{n!r}] = {n}\n" for n in names)
    namespace = {"_new_": _new, "_cls_": cls}
    exec(f"def make({', '.join(names)}):\n    _o_ = _new_(_cls_)\n    _d_ = _o_.__dict__\n"
         f"{stores}    return _o_\n", namespace)  # field names only: identifiers, checked above
    return namespace["make"]
