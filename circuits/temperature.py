"""The circuit temperature and the temperature coefficients of R, L and C, as ngspice 39.

ngspice analyses at ``TEMP`` (``.temp T`` or ``.options temp=T``; ``.temp`` wins when both
are given, checked live) with the elements' values given at ``TNOM`` (``.options tnom=``);
both default to 27 °C.  An instance's ``tc1=``/``tc2=`` scale its value by
``1 + tc1·ΔT + tc2·ΔT²`` with ``ΔT = TEMP + dtemp − TNOM`` [K] (ngspice's restemp, and its
capacitor and inductor, checked live on all three).
"""
from __future__ import annotations

#: ngspice's default circuit and nominal temperature [°C].
DEFAULT_CELSIUS = 27.0
#: 0 °C in kelvin.
KELVIN = 273.15


def tc_factor(tc1: float, tc2: float, delta: float) -> float:
    """``1 + tc1·ΔT + tc2·ΔT²``: the value at ``ΔT`` [K] above ``TNOM`` over the nominal one."""
    return 1.0 + tc1 * delta + tc2 * delta * delta


def tc_product(values, tcs, delta: float):
    """``∏ value·(1 + tc1·(ΔT + dtemp) + tc2·(ΔT + dtemp)²)`` over ``values`` and their
    ``(tc1, tc2, dtemp)`` in ``tcs``: e.g. L1·L2 of a coupling at ``ΔT`` [K] above TNOM
    (ngspice 39 couples the inductances at TEMP, checked live).  Arrays broadcast."""
    out = 1.0
    for v, (tc1, tc2, dtemp) in zip(values, tcs):
        out = out * v * tc_factor(tc1, tc2, delta + dtemp)
    return out


def circuit_temperature(netlist) -> tuple[float, float]:
    """``(TEMP, TNOM)`` [°C] of a netlist: its ``.temp`` card, else ``.options temp=``; its
    ``.options tnom=``; 27 °C each by default (the parser orders ``.temp`` after every
    ``.options temp=``, so the last ``temp`` entry is the one that counts)."""
    temp = netlist.option("temp", DEFAULT_CELSIUS)
    tnom = netlist.option("tnom", DEFAULT_CELSIUS)
    return float(temp), float(tnom)


def stamper_temperatures(stamper) -> tuple[float, float]:
    """``(TEMP [°C], TEMP − TNOM [K])`` of a :class:`~circuits.elements.Stamper` (27 °C each
    for one that does not say)."""
    temp = getattr(stamper, "temp", DEFAULT_CELSIUS)
    return temp, temp - getattr(stamper, "tnom", DEFAULT_CELSIUS)
