"""Everything ``python -m isd.synth`` writes, built in memory (the CLI writes it
atomically).  The numeric round trip runs our MNA (``analog.ac``) on the
written test benches: ``i(Vseat)`` must equal T(jω) (mechanical.net) and
b0·jω + T(jω) (electrical.net)."""
from __future__ import annotations

import io
import json
import math

import numpy as np

from isd.synthesis.netlists import mechanical_netlist, network_lib
from isd.synthesis.network import UNITS
from isd.synthesis.selfcheck import SelfCheckFailed, bench_check
from isd.synthesis.synthesise import FORMS, Synthesis, residual_limit

__all__ = ["build_outputs", "mna_response", "BODE_FREQS"]

#: Frequencies of the numeric round trip and the Bode plot [Hz].
BODE_FREQS = np.logspace(-2, 3, 201)


def mna_response(netlist_text: str, freqs: np.ndarray, probe: str = "i(vseat)") -> np.ndarray:
    """``probe`` of a test-bench netlist by our MNA solver at ``freqs`` [Hz]."""
    from analog.ac import ac
    from circuits import parse_string

    return ac(parse_string(netlist_text), freqs, probes=[probe])[probe]


def _poly_text(c: tuple) -> str:
    n = len(c) - 1
    terms = []
    for i, a in enumerate(c):
        p = n - i
        terms.append(f"{float(a):.6g}" + ("" if p == 0 else " s" if p == 1 else f" s^{p}"))
    return " + ".join(terms)


def build_outputs(spec, syn: Synthesis, outdir: str) -> tuple[dict[str, str | bytes], str]:
    """File name → content, and the summary printed by the CLI."""
    from circuits import parse_string
    from circuits.writer import to_lcapy, to_ngspice
    from isd.synthesis.drawing import bode_png, schematic_png, schematic_svg
    from isd.synthesis.mechatronic import (
        E_KIND,
        E_UNIT,
        electrical_netlist,
        mechatronic_lib,
        to_electrical,
    )

    net, cert = syn.network, syn.certificate
    title = f"{spec.name}: synthesised T(s), {net.describe()}"
    mech = mechanical_netlist(net, title)
    enet = to_electrical(net, spec.km)
    elec = electrical_netlist(enet, spec.b0, f"{spec.name}: mechatronic inerter, b0 || motor "
                              f"(km={spec.km:g}) || external network")
    files: dict[str, str | bytes] = {"mechanical.net": mech, "electrical.net": elec}
    for stem, text in (("mechanical", mech), ("electrical", elec)):
        parsed = parse_string(text, f"{stem}.net")
        files[f"{stem}.cir"] = to_ngspice(parsed)
        files[f"{stem}.lcapy"] = to_lcapy(parsed)
    files["network.lib"] = network_lib(net)
    files["mechatronic.lib"] = mechatronic_lib(enet, spec.b0)
    f = BODE_FREQS
    s = 2j * np.pi * f
    num_f = np.array([float(c) for c in spec.numerator])
    den_f = np.array([float(c) for c in spec.denominator])
    T = np.polyval(num_f, s) / np.polyval(den_f, s)
    # the strict self-check (tolerances derived in .selfcheck) against the function
    # realised: T itself, or in tolerance mode the nearest PR function found
    tn, td = cert.numerator, cert.denominator
    chk_m, Tm = bench_check("mechanical", mech, f, net, tn, td, syn.residual)
    # electrical values pass through more roundings: the double, Km/c-type mapping, the
    # card expression and the motor's two-port (Km twice), with one to spare
    chk_e, Te = bench_check("mechatronic", elec, f, net, tn, td, syn.residual, spec.b0, rounds=6)
    for chk in (chk_m, chk_e):
        if not chk.ok:
            raise SelfCheckFailed(chk)
    res_m, res_e = chk_m.max_rel_error, chk_e.max_rel_error
    buf = io.BytesIO()
    curves = {"T(jω) given": T, "network (MNA)": Tm}
    if spec.b0 > 0:
        curves["b0·jω + T(jω): mechatronic (MNA)"] = Te
    bode_png(buf, f, curves, f"{spec.name}: T(jω)")
    files["bode.png"] = buf.getvalue()
    buf = io.BytesIO()
    schematic_png(buf, net, f"{spec.name}: {net.describe()}")
    files["schematic.png"] = buf.getvalue()
    files["schematic.svg"] = schematic_svg(net, f"{spec.name}: {net.describe()}")
    elements = [{"name": e.name, "kind": e.kind, "nodes": list(e.nodes), "value": e.value,
                 "unit": UNITS[e.kind]} for e in net.elements]
    electrical = [{"name": e.card_name, "kind": E_KIND[e.kind], "nodes": list(e.nodes),
                   "value": e.value, "unit": E_UNIT[e.kind]} for e in enet.elements]
    data = {"name": spec.name,
            "input": {"numerator": [float(c) for c in spec.numerator],
                      "denominator": [float(c) for c in spec.denominator],
                      "numerator_exact": [str(c) for c in spec.numerator],
                      "denominator_exact": [str(c) for c in spec.denominator],
                      "b0": spec.b0, "km": spec.km, "units": "N*s/m"},
            "certificate": cert.to_dict(), "form": syn.form, "realisation": syn.realisation,
            "structure": net.describe(), "ports": [net.p, net.n], "elements": elements,
            "electrical": electrical,
            "residual": {"symbolic": syn.residual, "symbolic_limit": residual_limit(net),
                         "mna_mechanical": res_m, "mna_mechatronic": res_e,
                         "mna_mechanical_over_tolerance": chk_m.max_ratio,
                         "mna_mechatronic_over_tolerance": chk_e.max_ratio,
                         "frequencies_hz": [f[0], f[-1], len(f)]},
            "tolerance_mode": _repair_dict(syn.repair),
            "bott_duffin_cycles": syn.bott_duffin_cycles,
            "alternatives": [{"form": n, "structure": a.describe(), "elements": a.values()}
                             for n, a in syn.alternatives]}
    files["synthesis.json"] = json.dumps(data, indent=2, ensure_ascii=False,
                                         default=lambda o: str(o)) + "\n"
    files["report.md"] = _report(spec, syn, enet, res_m, res_e)
    reg = ("" if cert.regular is None else ", regular" if cert.regular else ", not regular")
    summary = "\n".join([
        f"{spec.name}: positive-real{reg}; form {syn.form}: {syn.realisation}",
        *([f"  {syn.repair.to_text()}"] if syn.repair is not None else []),
        f"  structure  {net.describe()}",
        *[f"  {e.name:6s} {e.kind:8s} {e.value:14.6g} {UNITS[e.kind]}" for e in net.elements],
        *[f"  {e.card_name:6s} {E_KIND[e.kind]:9s} {e.value:13.6g} {E_UNIT[e.kind]}   "
          f"(km = {spec.km:g})" for e in enet.elements],
        f"  round trip: symbolic {syn.residual:.2e}, MNA {res_m:.2e} (mechanical), "
        f"{res_e:.2e} (mechatronic)",
        f"  wrote {len(files)} files to {outdir}/"])
    return files, summary


def _repair_lines(rep) -> list[str]:
    if rep is None:
        return []
    if not rep.changed:
        return ["## Tolerance mode", "", "* T(s) is used as given: it is positive real and no "
                "near-common factor lies within the tolerance.", ""]
    lo, hi = rep.omega_range
    return ["## Tolerance mode", "",
            "T(s) as given is not used: the nearest positive-real function found "
            "(`isd.synthesis.pr_distance`) is realised instead.", "",
            *[f"* {x}" for x in rep.steps],
            f"* relative coefficient change: {rep.coefficient_change:.3g}",
            f"* max |ΔT(jω)|/|T(jω)| for ω = {lo:.3g}…{hi:.3g} rad/s: {rep.response_change:.3g}",
            f"* realised numerator: {_poly_text(rep.numerator)}",
            f"* realised denominator: {_poly_text(rep.denominator)}", ""]


def _repair_dict(rep) -> dict | None:
    """Tolerance mode in synthesis.json: what moved and by how much (None: exact mode)."""
    if rep is None:
        return None
    return {"changed": rep.changed, "steps": list(rep.steps),
            "relative_coefficient_change": rep.coefficient_change,
            "max_relative_response_change": rep.response_change,
            "omega_range_rad_s": list(rep.omega_range),
            "numerator": [float(c) for c in rep.numerator],
            "denominator": [float(c) for c in rep.denominator],
            "numerator_exact": [str(c) for c in rep.numerator],
            "denominator_exact": [str(c) for c in rep.denominator]}


def _report(spec, syn: Synthesis, enet, res_m: float, res_e: float) -> str:
    from isd.synthesis.mechatronic import E_KIND, E_UNIT

    net, cert = syn.network, syn.certificate
    lines = [f"# Synthesis report: {spec.name}", "",
             "T(s) = F/v, mechanical admittance [N·s/m], force–current (mobility) analogy.", "",
             f"* numerator: {_poly_text(spec.numerator)}",
             f"* denominator: {_poly_text(spec.denominator)}",
             f"* physical inerter b0 = {spec.b0:g} kg, motor constant Km = {spec.km:g} H·N/m", "",
             *(_repair_lines(syn.repair)),
             "## Positive-real certificate", "", "| condition | holds | detail |", "|---|---|---|"]
    lines += [f"| {c.name} | {'yes' if c.holds else 'NO'} | {c.detail} |" for c in cert.conditions]
    reg = {None: "n/a", True: "yes", False: "no"}
    lines += ["", f"* minimum of Re T(jω): {cert.min_real_part:.6g} N·s/m at ω = "
              f"{cert.omega_at_min:.6g} rad/s",
              f"* regular (min Re T at ω = 0 or ∞): {reg[cert.regular_admittance]}; "
              f"for 1/T: {reg[cert.regular_impedance]}; Jiang–Smith regular: {reg[cert.regular]}",
              "", "## Realisation", "",
              f"* form `{syn.form}` — {FORMS.get(syn.form, '')}",
              f"* class: {syn.realisation}",
              f"* structure: {net.describe()} (ports p = base, n = seat)", "",
              "| element | kind | nodes | value | unit |", "|---|---|---|---|---|"]
    lines += [f"| {e.name} | {e.kind} | {e.a}–{e.b} | {e.value:.6g} | {UNITS[e.kind]} |"
              for e in net.elements]
    lines += ["", f"External electrical network of the motor (Formula 14, Km = {spec.km:g}; "
              "R = Km/c, L = Km/k, C = b/Km):", "",
              "| element | kind | value | unit |", "|---|---|---|---|"]
    lines += [f"| {e.card_name} | {E_KIND[e.kind]} | {e.value:.6g} | {E_UNIT[e.kind]} |"
              for e in enet.elements]
    lines += ["", "## Round trip", "",
              f"* exact (sympy) coefficient residual of N_net·D_T − N_T·D_net: {syn.residual:.3g}",
              f"  (strict limit {residual_limit(net):.3g}: N·eps for N double-valued elements)",
              f"* MNA of `mechanical.net` vs T(jω), {BODE_FREQS[0]:g}–{BODE_FREQS[-1]:g} Hz: "
              f"max relative error {res_m:.3g}",
              f"* MNA of `electrical.net` vs b0·jω + T(jω): max relative error {res_e:.3g}",
              "* both within their derived rounding tolerances (LU solve, element-value "
              "rounding, coefficient residual; `isd.synthesis.selfcheck`)", "",
              "![Bode plot](bode.png)", "", "![Schematic](schematic.png)", ""]
    if syn.alternatives:
        lines += ["## Alternatives", ""]
        lines += [f"* `{n}`: {a.describe()} — " + ", ".join(f"{k} = {v:.4g}" for k, v in
                                                            a.values().items())
                  for n, a in syn.alternatives]
        lines.append("")
    lines += ["## Files", "",
              "* `mechanical.net`, `electrical.net`: test benches (unit velocity source; "
              "`i(Vseat)` is the force [N])",
              "* `mechanical.cir`, `electrical.cir`: the same for `ngspice -b`",
              "* `mechanical.lcapy`, `electrical.lcapy`: lcapy netlists",
              "* `network.lib` (`.subckt TNET p n`), `mechatronic.lib` (`.subckt TMECH p n`)",
              "* `synthesis.json`: all of the above as data", ""]
    if not math.isfinite(cert.min_real_part):
        lines.append("")
    return "\n".join(lines)
