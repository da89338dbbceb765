"""The study's systems from netlists, and the one-design reference path.

The netlists are the source of truth: every model here is a `.net` file parsed
by ``circuits``, its roles read from its ``*@`` declarations
(:mod:`isd.seat.roles`), and reduced exactly by ``analog``.  One-way coupling (the
study's): a vehicle netlist turns the road into the seat's base velocity
(:func:`vehicle_filter`), which drives the seat netlist.  Two-way coupling: one
netlist holds vehicle and seat, driven by the road directly.

:func:`netlist_metrics` evaluates one design through the generalized-Schur
state-space reduction and dense Lyapunov solves — a path independent of the
batched design loop (:mod:`isd.design.space`), against which it is checked.

Conventions: mobility analogy (node voltage = velocity [m/s], branch current =
force [N]); road input from :class:`isd.ride.road.Road` with its stated white-noise
convention; RMS values are exact stationary values.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

import netlists
from analog.lyapunov import dc_gain_vanishes
from analog.mna import assemble
from analog.statespace import StateSpace, state_space
from analog.stochastic import ShapingFilter, augment, cascade, relax, solve_lyapunov, stationary
from circuits import Netlist, Probe, parse_file
from isd.ride.comfort import ComfortMetrics, append_filter, stationary_variance
from isd.ride.comfort_metrics import derived
from isd.ride.road import Road
from isd.seat.roles import Roles, roles_of

#: The bundled netlists (package data of :mod:`netlists`).
NETLISTS = netlists.directory()
#: The study's seats (bundled netlists): passive, ISD network (Table 3), mechatronic (Table 4).
SEATS = {"passive": "seat_passive.net", "paper_isd": "seat_isd_network.net",
         "mechatronic": "seat_mechatronic.net"}
#: Two-way coupled vehicle + seat netlists of the study's seats.
COUPLED = {"passive": "vehicle_seat_coupled_passive.net", "paper_isd": "vehicle_seat_coupled_isd.net"}
VEHICLE = "quarter_car.net"


def bundled(name: str) -> Path:
    """Path of a bundled netlist (``.net`` added if missing)."""
    path = NETLISTS / (name if name.endswith((".net", ".cir")) else name + ".net")
    if not path.is_file():
        raise FileNotFoundError(f"no bundled netlist '{path.name}' (the bundled ones are in {NETLISTS})")
    return path


def load(name: str | os.PathLike, params: Mapping[str, float] | None = None) -> Netlist:
    """Parse a netlist with parameter overrides: a bare name (``seat_passive`` or
    ``seat_passive.net``) is a bundled netlist, anything with a directory a path."""
    p = Path(name)
    path = bundled(str(name)) if p.parent == Path(".") and not p.is_absolute() else p
    return parse_file(path, params=params)


def vehicle_filter(road: Road, vehicle: Netlist, roles: Roles | None = None) -> ShapingFilter:
    """White noise → the vehicle's declared output velocity [m/s] (one-way coupling).

    The road velocity drives the vehicle's declared ``input`` source; its
    declared ``output`` (e.g. the body velocity) becomes the seat's input.
    """
    roles = roles_of(vehicle) if roles is None else roles
    roles.require("input", "output")
    system = assemble(vehicle)
    L = system.output_matrix([Probe.from_text(roles.output)])
    return cascade(road.velocity_filter(), state_space(system), roles.source, L)


def base_filter(road: Road, params: Mapping[str, float] | None = None) -> ShapingFilter:
    """The study's seat base: the road through the bundled quarter car."""
    return vehicle_filter(road, load(VEHICLE, params))


def netlist_metrics(netlist: Netlist | StateSpace, drive: ShapingFilter,
                    roles: Roles | None = None, weighted: Sequence[str] = ()) -> dict[str, float]:
    """Metrics of one design (names as in :mod:`isd.design.space`), by the one-design path.

    Accelerations from the derivative outputs of the exact state space, the
    working space from ``∫ (v(a) − v(b)) dt = C A⁻¹ ξ`` of the augmented system
    (valid when its DC gain vanishes, which is checked), Wk weighting by
    appending the ISO 2631-1 filter.

    Raises
    ------
    ValueError
        If the design has no stationary response (unstable, or a working space
        that drifts).
    """
    ss = netlist if isinstance(netlist, StateSpace) else state_space(assemble(netlist))
    system = ss.system
    roles = roles_of(system.netlist) if roles is None else roles
    roles.require("input", "probes")
    names = list(roles.probes)
    L = system.output_matrix([Probe.from_text(t) for t in roles.probes.values()])
    acc = stationary(ss, roles.source, drive, L, derivative=True)
    out = {f"rms.{n}": float(r) for n, r in zip(names, acc.rms)}
    if roles.sws:
        A, B, CAi = sws_system(ss, drive, roles)
        P = solve_lyapunov(A, 0.5 * drive.psd * (B @ B.T))[0]
        out["sws"] = float(np.sqrt((CAi @ P @ CAi.T)[0, 0]))
    if weighted:
        rows = [names.index(p) for p in weighted]
        A3, B3, C3 = append_filter(acc.A, acc.B, acc.C, rows, "wk")
        wk = np.sqrt(stationary_variance(A3, B3, C3, drive.psd)[len(names):])
        out.update({f"wk.{p}": float(v) for p, v in zip(weighted, wk)})
    out.update(derived(out, roles.transmissibility))
    return out


def sws_system(ss: StateSpace, drive: ShapingFilter, roles: Roles):
    """``(A, B, C)`` whose output ``C ξ`` is the working space ``∫ v(a) − v(b) dt`` [m]
    (``C = c A⁻¹`` of the relaxed augmented system; its DC gain must vanish).

    Raises
    ------
    ValueError
        The integral drifts (no restoring spring between the nodes).
    """
    A, B, C, _ = relax(*augment(ss, roles.source, drive,
                                ss.system.output_matrix([Probe("v", tuple(roles.sws))])))
    if not dc_gain_vanishes(A, B, C):
        raise ValueError(f"the working space ∫ v({roles.sws[0]}) − v({roles.sws[1]}) dt has no "
                         "stationary value (no restoring spring between the nodes)")
    return A, B, np.linalg.solve(A.T, C.T).T


def seat_response(seat: Netlist | StateSpace, base: ShapingFilter,
                  roles: Roles | None = None) -> ComfortMetrics:
    """The study's view of :func:`netlist_metrics` as :class:`isd.ride.comfort.ComfortMetrics`:
    RMS per declared probe [m/s²], SWS [m], T [-], Wk RMS of the seat and base [m/s²] and
    SEAT [%] (the declared transmissibility pair)."""
    ss = seat if isinstance(seat, StateSpace) else state_space(assemble(seat))
    roles = roles_of(ss.system.netlist) if roles is None else roles
    roles.require("input", "probes", "sws", "transmissibility")
    pair = list(roles.transmissibility)
    m = netlist_metrics(ss, base, roles, pair)
    rms = {k[4:]: v for k, v in m.items() if k.startswith("rms.")}
    wk = {p: m[f"wk.{p}"] for p in pair}
    return ComfortMetrics(rms, wk, m["sws"], m["transmissibility"], m["seat_factor"], "wk",
                          "stationary", pair[0])
