"""Files of a study run: report.md, PNG figures, summary.json (matplotlib lazily)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from circuits.fileio import write_set
from isd.study import report_nonlinear, report_two_way
from isd.study.pipeline import (
    PAPER_TABLE5,
    SPEC,
    VARIABLES,
    StudyResult,
    improvements,
    paper_recomputed,
    sweep_peaks,
)

PARTS = ("head", "upper_trunk", "viscera", "pelvis", "seat")
LABEL = {"head": "head", "upper_trunk": "upper trunk", "viscera": "viscera", "pelvis": "pelvis",
         "seat": "seat", "transmissibility": "transmissibility T"}




def conventions(result: StudyResult) -> dict[str, str]:
    road = result.road
    a, b = road.coefficients
    return {
        "analogy": "force-current (mobility): velocity = voltage [m/s], force = current [N]",
        "road": (f"ISO 8608 class {result.config.road_class.upper()} (Gd(n0) = {road.gd:g} m^3, "
                 f"n0 = 0.1 1/m) at {road.speed:g} m/s; first-order model ({road.form} form) "
                 f"dz/dt = -{a:.6g} z + {b:.6g} w"),
        "white_noise": (f"w has a one-sided PSD of {road.psd_w:g} 1/Hz ({road.white_noise}); "
                        "E[w(t) w(t+tau)] = (PSD/2) delta(tau)"),
        "psd": "one-sided, (m/s^2)^2/Hz",
        "rms": "exact stationary values (Lyapunov equation of the augmented state space)",
        "accelerations": ("unweighted (the study's metric); transmissibility = RMS(seat)/RMS(base); "
                          "wk_rms and seat_factor_percent use the ISO 2631-1 Wk weighting (SEAT, ISO 10326-1)"),
        "vehicle_coupling": ("one-way: the seat does not load the vehicle body (as in the study); "
                             "'two_way' repeats the comparison with the seat standing on the body"),
        "sws": "RMS of the seat-to-base relative displacement, integrated from v(base) - v(seat) [m]",
    }


def summary(result: StudyResult) -> dict:
    m = result.metrics

    def block(key):
        return report_two_way.block(m[key])

    opt = block("optimized")
    best = result.optimized
    opt["design"] = {"numerator": result.transfer["numerator"],
                     "denominator": result.transfer["denominator"],
                     "b0": best.design["b0"], "elements": best.design,
                     "network": "c11 || [k11 -- (c33 || (c22 -- b1))]",
                     "feasible": best.feasible, "constraints": best.constraints,
                     "polish": best.polish, "at_bounds": dict(best.at_bounds)}
    if result.relaxed is not None:
        rx = result.relaxed
        r = rx["result"]
        opt["design"]["bounds_relaxed"] = {
            "bounds": rx["bounds"], "kept": rx["reasons"],
            **({} if r is None else {"elements": r.design, "rms.seat": r.metrics["rms.seat"],
                                     "sws": r.metrics["sws"], "feasible": r.feasible,
                                     "at_bounds": dict(r.at_bounds)})}
    out = {"passive": block("passive"), "paper_isd": block("paper_isd"), "mechatronic": block("mechatronic"),
           "optimized": opt, "conventions": conventions(result), "checks": result.checks,
           "timings_s": result.timings}
    if result.optimized_wk is not None:
        wk = block("optimized_wk")
        wk["design"] = {"elements": result.optimized_wk.design, "b0": result.optimized_wk.design["b0"],
                        "objective": "Wk-weighted seat RMS", "feasible": result.optimized_wk.feasible}
        out["optimized_wk"] = wk
    out["tradeoff"] = [dict(t) for t in result.tradeoff]
    out["nonlinear"] = report_nonlinear.summary(result)
    two_way = report_two_way.summary(result)
    if two_way is not None:
        out["two_way"] = two_way
    return out


def _bound_lines(result: StudyResult, units: dict[str, str]) -> list[str]:
    """What the optimum's bounds did: which variables sit on which bound, and the optimum
    with those bounds relaxed (or why a bound stays)."""
    best, rx = result.optimized, result.relaxed
    if not best.at_bounds:
        return ["", "Every variable of the optimum lies inside its range (none within "
                "√ftol of a bound)."]
    spec = {v.name: v for v in VARIABLES}
    on = ", ".join(f"{n} = {best.design[n]:.6g} {units.get(n, '')} at its "
                   f"{'lower' if side == 'low' else 'upper'} bound "
                   f"({spec[n].low if side == 'low' else spec[n].high:g})"
                   for n, side in best.at_bounds.items())
    lines = ["", f"**The optimum sits on its box:** {on} (the ranges of netlists/{SPEC}). "
             "The seat RMS above is the best within these ranges, not an interior optimum."]
    seat_p = result.metrics["passive"]["rms"]["seat"]
    for n, why in rx["reasons"].items():
        lines.append(f"The bound of {n} stays: {why}.")
    r = rx["result"]
    if r is not None:
        moved = ", ".join(f"{n} ∈ [{lo:.3g}, {hi:.3g}]" for n, (lo, hi) in rx["bounds"].items()
                          if n not in rx["reasons"])
        still = ", ".join(f"{n} ({side})" for n, side in r.at_bounds.items()) or "none"
        lines.append(
            f"Relaxed ({moved}; one more swarm and polish): seat RMS {r.metrics['rms.seat']:.4f} m/s² "
            f"(reduction {100 * (1 - r.metrics['rms.seat'] / seat_p):.2f} % against "
            f"{100 * (1 - best.metrics['rms.seat'] / seat_p):.2f} % in the box), SWS "
            f"{1e3 * r.metrics['sws']:.3f} mm, feasible: {r.feasible}; "
            + ", ".join(f"{n} = {r.design[n]:.4g}" for n in rx["bounds"])
            + f"; still at a bound: {still}.")
        limit = [f"{n} → {'0' if side == 'low' else '∞'}" for n, side in r.at_bounds.items()
                 if best.at_bounds.get(n) == side and n not in rx["reasons"]]
        if limit:  # it follows the bound a factor RELAX_FACTOR out: a limit, not a value
            lines.append(f"So the optimum is the limit {', '.join(limit)}: the network degenerates "
                         "(those elements vanish), and the boxed optimum is within "
                         f"{100 * abs(r.metrics['rms.seat'] - best.metrics['rms.seat']) / seat_p:.2g} "
                         "points of seat RMS reduction of it.")
    return lines


def headline(result: StudyResult) -> str:
    m = result.metrics
    rows = ["RMS acceleration [m/s^2]   passive   paper ISD   optimized   (reduction vs passive)"]
    for p in PARTS:
        a, b, c = m["passive"]["rms"][p], m["paper_isd"]["rms"][p], m["optimized"]["rms"][p]
        rows.append(f"  {LABEL[p]:<24s} {a:8.4f}   {b:8.4f}    {c:8.4f}    "
                    f"({100 * (1 - b / a):5.1f} %, {100 * (1 - c / a):5.1f} %)")
    for key, unit in (("transmissibility", "-"), ("sws", "mm")):
        k = 1e3 if key == "sws" else 1.0
        a, b, c = (m[d][key] * k for d in ("passive", "paper_isd", "optimized"))
        rows.append(f"  {key + ' [' + unit + ']':<24s} {a:8.4f}   {b:8.4f}    {c:8.4f}")
    return "\n".join(rows)


def markdown(result: StudyResult, files: dict[str, str]) -> str:
    m, cfg = result.metrics, result.config
    conv = conventions(result)
    imp = improvements(m["passive"], m["paper_isd"])
    imp_opt = improvements(m["passive"], m["optimized"])
    recomputed = paper_recomputed()
    peaks = sweep_peaks(result.sweep)
    best = result.optimized
    lines = ["# Seat suspension with a mechatronic inerter: study report", "",
             "## Conventions", ""]
    lines += [f"- **{k}**: {v}" for k, v in conv.items()]
    lines += ["", "## Table 5 reproduced (exact stationary RMS)", "",
              "| | passive | paper ISD (Table 3) | mechatronic (Table 4) | optimized | paper: passive | paper: ISD |",
              "|---|---|---|---|---|---|---|"]
    for p in PARTS:
        lines.append(f"| {LABEL[p]} [m/s²] | {m['passive']['rms'][p]:.4f} | {m['paper_isd']['rms'][p]:.4f} | "
                     f"{m['mechatronic']['rms'][p]:.4f} | {m['optimized']['rms'][p]:.4f} | "
                     f"{PAPER_TABLE5[p][0]:.4f} | {PAPER_TABLE5[p][1]:.4f} |")
    lines.append(f"| transmissibility T [-] | {m['passive']['transmissibility']:.4f} | "
                 f"{m['paper_isd']['transmissibility']:.4f} | {m['mechatronic']['transmissibility']:.4f} | "
                 f"{m['optimized']['transmissibility']:.4f} | {PAPER_TABLE5['transmissibility'][0]:.4f} | "
                 f"{PAPER_TABLE5['transmissibility'][1]:.4f} |")
    lines.append(f"| SWS [mm] | {1e3 * m['passive']['sws']:.3f} | {1e3 * m['paper_isd']['sws']:.3f} | "
                 f"{1e3 * m['mechatronic']['sws']:.3f} | {1e3 * m['optimized']['sws']:.3f} | – | – |")
    lines.append(f"| base (vehicle body) [m/s²] | {m['passive']['rms']['base']:.4f} | | | | | |")
    lines.append(f"| Wk-weighted seat [m/s²] (ISO 2631-1) | {m['passive']['wk_rms']['seat']:.4f} | "
                 f"{m['paper_isd']['wk_rms']['seat']:.4f} | {m['mechatronic']['wk_rms']['seat']:.4f} | "
                 f"{m['optimized']['wk_rms']['seat']:.4f} | – | – |")
    lines.append(f"| SEAT [%] (ISO 10326-1, Wk) | {m['passive']['seat_factor_percent']:.2f} | "
                 f"{m['paper_isd']['seat_factor_percent']:.2f} | {m['mechatronic']['seat_factor_percent']:.2f} | "
                 f"{m['optimized']['seat_factor_percent']:.2f} | – | – |")
    lines += ["", "Absolute RMS values depend on the intensity of the road's white noise, which the study "
              "does not state; ratios (T, improvements) do not.", "",
              "### Improvements against the passive seat [%]", "",
              "| | paper ISD (ours) | optimized (ours) | paper as printed | paper recomputed from its own RMS |",
              "|---|---|---|---|---|"]
    for k in PARTS + ("transmissibility",):
        lines.append(f"| {LABEL[k]} | {imp[k]:.2f} | {imp_opt[k]:.2f} | {PAPER_TABLE5[k][2]:.2f} | {recomputed[k]:.2f} |")
    lines.append(f"| SWS (negative = larger) | {imp['sws']:.2f} | {imp_opt['sws']:.2f} | – | – |")
    bad = [k for k in PAPER_TABLE5 if abs(PAPER_TABLE5[k][2] - recomputed[k]) > 0.05]
    lines += ["", f"The printed percentages for {', '.join(LABEL[k] for k in bad)} do not follow from the "
              "paper's own RMS values (last column). "
              f"The paper's ISD design changes the suspension working space by {-imp['sws']:+.1f} % "
              "(it must not grow under the paper's constraint SWS < SWSp).", ""]
    lines += ["## Optimized design (particle swarm, PR by construction)", "",
              f"Objective: minimise the seat RMS acceleration subject to SWS ≤ SWSp; "
              f"{cfg.particles} particles × {cfg.iterations} iterations, seed {cfg.seed}, "
              f"{result.timings['pso']:.2f} s. Feasible: {best.feasible}.", "",
              "| element | value | unit |", "|---|---|---|"]
    units = {"c11": "N·s/m", "c22": "N·s/m", "c33": "N·s/m", "k11": "N/m", "b1": "kg", "b0": "kg"}
    for n, v in best.design.items():
        lines.append(f"| {n} | {v:.6g} | {units[n]} |")
    lines += _bound_lines(result, units)
    num = ", ".join(f"{x:.6g}" for x in result.transfer["numerator"])
    den = ", ".join(f"{x:.6g}" for x in result.transfer["denominator"])
    po = result.paper_objective
    pol = best.polish or {}
    lines += ["", f"T(s) of the optimum's network, computed from the netlist: numerator [{num}], "
              f"denominator [{den}] (highest power first, N·s/m).",
              f"Seat RMS reduction: **{100 * (1 - best.metrics['rms.seat'] / m['passive']['rms']['seat']):.2f} %** "
              f"(the paper reports 16.33 %). The gradient polish (L-BFGS-B, exact adjoint gradients) "
              f"changed the objective by {-pol.get('improvement', 0.0):.3g} in {pol.get('seconds', 0.0):.2f} s "
              f"({pol.get('iterations', 0)} iterations).", "",
              "Paper objective (Formula 9, weights " + ", ".join(f"{w:.3g}" for w in cfg.weights) + "): "
              f"seat RMS {po.metrics['rms.seat']:.4f} m/s², SWS {1e3 * po.metrics['sws']:.3f} mm, "
              f"J = {po.objective:.4f}, feasible: {po.feasible}.", "",
              "### Independent checks of the optimum", "",
              f"- batched evaluation vs the netlist `seat_isd_network.net` re-solved alone: relative difference "
              f"{result.checks['batched_vs_netlist_rel']:.1e}",
              f"- frequency integral ∫PSD df (0–200 Hz): {result.checks['frequency_integral_seat_rms']:.6f} m/s² "
              f"vs exact {result.checks['exact_seat_rms']:.6f} (relative {result.checks['integral_vs_exact_rel']:.1e}, "
              "the tail above 200 Hz and the grid)",
              f"- seeded time simulation ({cfg.sim_duration:g} s at {cfg.sim_dt:g} s, exact in distribution): "
              f"{result.checks['simulation_seat_rms']:.4f} ± {result.checks['simulation_std_error']:.4f} m/s² "
              f"({result.checks['simulation_sigma']:.2f} standard errors from exact); Wk-weighted seat RMS "
              f"{result.checks['wk_seat_rms_simulation']:.4f} (exact {result.checks['wk_seat_rms_exact']:.4f}); "
              f"VDV of the weighted seat acceleration over {result.checks['vdv_duration_s']:g} s: "
              f"{result.checks['vdv_wk_seat_simulation']:.3f} m/s^1.75 (Gaussian expectation "
              f"{result.checks['vdv_wk_seat_gaussian_expected']:.3f})", ""]
    wk = result.optimized_wk
    if wk is not None:
        mw, mp = m["optimized_wk"], m["passive"]
        lines += ["### Optimized for ISO 2631-1 comfort (Wk-weighted seat acceleration)", "",
                  "Beyond the study: the same search, minimising the Wk-weighted seat RMS subject to "
                  f"SWS ≤ SWSp. Feasible: {wk.feasible}.", "",
                  "| | passive | optimized (unweighted) | optimized (Wk) |", "|---|---|---|---|",
                  f"| Wk seat RMS [m/s²] | {mp['wk_rms']['seat']:.4f} | {m['optimized']['wk_rms']['seat']:.4f} | "
                  f"{mw['wk_rms']['seat']:.4f} |",
                  f"| SEAT [%] | {mp['seat_factor_percent']:.2f} | {m['optimized']['seat_factor_percent']:.2f} | "
                  f"{mw['seat_factor_percent']:.2f} |",
                  f"| unweighted seat RMS [m/s²] | {mp['rms']['seat']:.4f} | {m['optimized']['rms']['seat']:.4f} | "
                  f"{mw['rms']['seat']:.4f} |",
                  f"| head RMS [m/s²] | {mp['rms']['head']:.4f} | {m['optimized']['rms']['head']:.4f} | "
                  f"{mw['rms']['head']:.4f} |",
                  f"| SWS [mm] | {1e3 * mp['sws']:.3f} | {1e3 * m['optimized']['sws']:.3f} | {1e3 * mw['sws']:.3f} |",
                  "", "Elements: " + ", ".join(f"{n} = {v:.6g} {units[n]}" for n, v in wk.design.items())
                  + f"; batched evaluation vs netlist: {result.checks['wk_optimum_batched_vs_netlist_rel']:.1e}.", ""]
    lines += ["### Trade-off: seat RMS reduction against the SWS limit", "",
              "| SWS ≤ α·SWSp, α | seat RMS [m/s²] | reduction [%] | SWS [mm] | limit [mm] | feasible | netlist re-check (rel.) |",
              "|---|---|---|---|---|---|---|"]
    for t in result.tradeoff:
        if t["feasible"]:
            lines.append(f"| {t['alpha']:g} | {t['seat_rms']:.4f} | {100 * t['reduction']:.2f} | "
                         f"{1e3 * t['sws']:.3f} | {1e3 * t['sws_limit']:.3f} | yes | {t['netlist_check_rel']:.1e} |")
        else:  # never reported as an optimum
            lines.append(f"| {t['alpha']:g} | – | – | {1e3 * t['sws']:.3f} (best found) | "
                         f"{1e3 * t['sws_limit']:.3f} | **no design meets the limit** | – |")
    lines += report_two_way.markdown(result)
    lines += ["", "## Sinusoidal base excitation (Figs. 8–9)", "",
              "Input: harmonic seat-base motion; the curves are acceleration transmissibilities "
              "|a_part/a_base| (equal to the velocity ratio). Low-frequency (< 8 Hz) resonance peaks:", "",
              *_peak_table(peaks),
              "", "The same with the harmonic motion entering at the road (through the quarter car), "
              "|a_part/a_road|:", "", *_peak_table(sweep_peaks(result.sweep, prefix="road."))]
    lines += ["", "The study reports 46.8 % and 43.1 % lower low-frequency peaks of head and viscera "
              "acceleration without stating the input; the tables above give both readings with "
              "this model.", "",
              "## Sensitivity of head RMS to k1 and b0 (Figs. 10–11)", "",
              f"50 × 50 designs (k1 5–25 kN/m, b0 0–120 kg, T(s) of Table 3; the paper's design "
              f"k1 = {result.sensitivity['paper'][0]:g} N/m, b0 = {result.sensitivity['paper'][1]:g} kg is "
              f"marked in the figure) in {result.timings['sensitivity_map']:.2f} s.", ""]
    sens = result.sensitivity
    best_b0 = sens["b0"][np.argmin(sens["head_rms"], axis=1)]
    lines += ["| k1 [N/m] | best b0 [kg] | head RMS at best b0 | head RMS range over b0 |", "|---|---|---|---|"]
    for i in range(0, 50, 7):
        row = sens["head_rms"][i]
        lines.append(f"| {sens['k1'][i]:.0f} | {best_b0[i]:.1f} | {row.min():.4f} | {row.max() - row.min():.4f} |")
    lines += report_nonlinear.markdown(result)
    lines += ["", "## Files", ""] + [f"- `{name}`: {what}" for name, what in files.items()] + [""]
    return "\n".join(lines)


def _peak_table(peaks: dict[str, dict[str, float]]) -> list[str]:
    rows = ["| part | passive peak (Hz) | paper ISD peak (Hz) | change [%] |", "|---|---|---|---|"]
    for part, d in peaks.items():
        rows.append(f"| {part} | {d['passive_peak']:.3f} ({d['passive_f']:.2f}) | {d['isd_peak']:.3f} "
                    f"({d['isd_f']:.2f}) | {-d['reduction']:+.1f} |")
    return rows


#: Legends in words, not code names.
NAMES = {"passive": "passive seat", "paper_isd": "paper's ISD seat (Table 3)",
         "mechatronic": "mechatronic seat (Table 4)", "optimized": "optimized ISD seat"}
STYLES = {"passive": "-", "paper_isd": "--", "mechatronic": ":", "optimized": "-."}


def _save(fig, blobs: dict[str, bytes], stem: str) -> None:
    """200 dpi PNG and SVG into ``blobs`` (written with the rest of the set)."""
    import io
    for ext, kw in (("png", {"dpi": 200}), ("svg", {})):
        buf = io.BytesIO()
        fig.savefig(buf, format=ext, **kw)
        blobs[f"{stem}.{ext}"] = buf.getvalue()


def figures(result: StudyResult, blobs: dict[str, bytes]) -> dict[str, str]:
    """Draw the figures into ``blobs`` (file name → bytes); returns their descriptions."""
    plt = _pyplot()
    road = scenario(result)
    made = {"psd": (psd_figure, f"acceleration PSDs of seat and head (Fig. 7) on the {road}, "
                                "with the optimized seat (also .svg)"),
            "sweep": (sweep_figure, "sinusoidal sweep 0.5–20 Hz, head and viscera, base and road "
                                    f"input (Figs. 8–9), with the seat optimized for the {road} "
                                    "(also .svg)"),
            "sensitivity": (sensitivity_figure, "head RMS over k1 × b0 (Figs. 10–11), the paper's "
                                                "design marked, best b0 on the grid's edge marked "
                                                "(also .svg)"),
            "tradeoff": (tradeoff_figure, "seat RMS reduction against the SWS limit, the paper's "
                                          "design as its point (also .svg)")}
    files = {}
    for stem, (draw, text) in made.items():
        fig = draw(result)
        _save(fig, blobs, stem)
        plt.close(fig)
        files[f"{stem}.png"] = text
    fig = report_nonlinear.figure(result)
    if fig is not None:
        _save(fig, blobs, "nonlinear")
        plt.close(fig)
        files["nonlinear.png"] = ("seat acceleration and end-stop force around an impact, "
                                  "with end-stops and friction (also .svg)")
    return files


def scenario(result: StudyResult) -> str:
    """The road the study's designs are rated (and optimized) on, for titles:
    ``ISO 8608 class C road at 36 km/h``."""
    return (f"ISO 8608 class {result.config.road_class.upper()} road at "
            f"{result.config.speed_kmh:g} km/h")


def _pyplot():
    from analog.plotting import pyplot  # lazily: only the figures need matplotlib
    return pyplot()


def psd_figure(result: StudyResult):
    """Acceleration PSDs [(m/s²)²/Hz] of seat and head; the road in the title."""
    psd = result.psd
    fig, axes = _pyplot().subplots(1, 2, figsize=(10, 4.3))
    for k, (ax, part) in enumerate(zip(axes, ("seat", "head"))):
        for key in ("passive", "paper_isd", "optimized"):
            ax.loglog(psd["freq"], psd[key][:, k], STYLES[key], label=NAMES[key])
        ax.set(xlabel="frequency [Hz]", ylabel=f"{part} acceleration PSD [(m/s²)²/Hz]", title=part)
        ax.grid(alpha=0.3, which="both")
        ax.legend()
    fig.suptitle(f"acceleration PSDs, {scenario(result)}")
    fig.tight_layout()
    return fig


def sweep_figure(result: StudyResult):
    """Harmonic gains of head and viscera (base and road input); the title names the road
    the optimized seat was designed for (a gain itself does not depend on it)."""
    sw = result.sweep
    fig, axes = _pyplot().subplots(2, 2, figsize=(10, 7.8), sharex=True)
    for row, (prefix, src, den) in enumerate((("", "harmonic base motion", "a_base"),
                                              ("road.", "harmonic road motion", "a_road"))):
        for ax, part in zip(axes[row], ("head", "viscera")):
            for key in ("passive", "paper_isd", "mechatronic", "optimized"):
                ax.semilogx(sw["freq"], sw[f"{prefix}{key}.{part}"], STYLES[key], label=NAMES[key])
            ax.set(ylabel=f"|a_{part} / {den}|", title=f"{part}, {src}")
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel("frequency [Hz]")
    fig.suptitle(f"sinusoidal sweep; seat optimized for the {scenario(result)}")
    fig.tight_layout()
    return fig


def sensitivity_figure(result: StudyResult):
    """Head RMS over the k1 × b0 grid with the best b0 per k1.  A best b0 on the grid's
    first or last column is marked apart: the optimum may lie beyond the grid there."""
    s = result.sensitivity
    fig, ax = _pyplot().subplots(figsize=(6, 4.5))
    cs = ax.contourf(s["b0"], s["k1"] / 1e3, s["head_rms"], 30)
    fig.colorbar(cs, label="head RMS acceleration [m/s²]")
    best = np.argmin(s["head_rms"], axis=1)
    edge = (best == 0) | (best == len(s["b0"]) - 1)
    k1 = np.asarray(s["k1"]) / 1e3
    ax.plot(s["b0"][best[~edge]], k1[~edge], "w.", ms=3, label="best b0 per k1")
    if edge.any():
        ax.plot(s["b0"][best[edge]], k1[edge], "o", color="orange", ms=5, mfc="none",
                clip_on=False, zorder=3, label="best b0 on the grid's edge (may lie beyond)")
    ax.plot([s["paper"][1]], [s["paper"][0] / 1e3], "r*", ms=12, label="paper's design")
    ax.set(xlabel="inertance b0 [kg]", ylabel="seat spring k1 [kN/m]", title="head RMS over k1 × b0")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    return fig


def tradeoff_figure(result: StudyResult):
    """Seat RMS reduction [%] of the optimum per SWS limit α, and the paper's design as the
    one point it is: its own SWS (× passive) and its reduction."""
    fig, ax = _pyplot().subplots(figsize=(6, 4))
    ok = [t for t in result.tradeoff if t["feasible"]]
    ax.plot([t["alpha"] for t in ok], [100 * t["reduction"] for t in ok], "o-", label="optimum")
    bad = [t["alpha"] for t in result.tradeoff if not t["feasible"]]
    if bad:
        ax.plot(bad, [0.0] * len(bad), "rx", label="no feasible design")
    paper, passive = result.metrics["paper_isd"], result.metrics["passive"]
    alpha = paper["sws"] / passive["sws"]
    ax.plot([alpha], [100 * (1 - paper["rms"]["seat"] / passive["rms"]["seat"])], "k*", ms=11,
            ls="none", label=f"paper's design (SWS {alpha:.2f} × passive)")
    ax.set(xlabel="SWS limit α (× passive SWS)", ylabel="seat RMS reduction [%]",
           title=f"trade-off, {scenario(result)}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def write(result: StudyResult, out: Path, extra_files: dict[str, str] | None = None,
          extra_blobs: dict[str, str | bytes] | None = None) -> None:
    """Write the figures, ``summary.json``, ``report.md`` (and ``extra_blobs``, name →
    content, described in the report by ``extra_files``) into ``out``, all or nothing.

    Raises
    ------
    OSError
        A file cannot be written (the message names it); nothing of the set is left.
    """
    blobs: dict[str, bytes | str] = dict(extra_blobs or {})
    files = figures(result, blobs)
    files.update(extra_files or {})
    nl_decks = report_nonlinear.decks(result)
    if nl_decks:
        blobs.update(nl_decks)
        files["nonlinear/"] = ("the decks of the runs with end-stops and friction, "
                               "<seat>_<road>.net, each runnable in ngspice -b as it is")
    files["summary.json"] = "exact stationary metrics and the optimized design, for other programs"
    blobs["summary.json"] = json.dumps(summary(result), indent=2) + "\n"
    blobs["report.md"] = markdown(result, files)
    problem = write_set(out, blobs, force=True)
    if problem:
        raise OSError(problem)
