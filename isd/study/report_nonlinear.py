"""The report's section on the seats with end-stops and friction (:mod:`isd.study.nonlinear`):
its ``summary.json`` block, Markdown, figure and decks."""
from __future__ import annotations

from isd.study.nonlinear import DESIGNS, SCENARIOS

NAMES = {"passive": "passive", "paper_isd": "paper's ISD", "optimized": "optimized ISD"}
#: What the section says when it was not run (``nonlinear_duration`` = 0 was asked for).
NOT_RUN = ("not run: nonlinear_duration = 0 in the configuration. Run it with --config holding "
           "{\"nonlinear_duration\": 100} (the default).")


def summary(result) -> dict:
    """``summary.json["nonlinear"]``: per design and scenario the metrics and the deck."""
    nl = result.nonlinear
    if nl is None:
        return {"run": False, "why": NOT_RUN}
    return {"run": True, **nl["summary"]}


def decks(result) -> dict[str, str]:
    """File name (under ``--out``) → deck text."""
    return {} if result.nonlinear is None else dict(result.nonlinear["decks"])


def markdown(result) -> list[str]:
    """The section's lines."""
    lines = ["", "## The seats with end-stops and friction", ""]
    nl = result.nonlinear
    if nl is None:
        return lines + [f"Transient runs with end-stops and linkage friction: {NOT_RUN}"]
    s = nl["summary"]
    st, set_ = s["settings"]["stops"], s["settings"]
    src = set_["sources"]
    lines += [
        f"Each seat (passive, the paper's ISD, the optimized ISD) runs in the nonlinear "
        f"transient (ngspice's DCtran: trapezoidal, LTE control at the decks' reltol "
        f"{set_['reltol']:g} and abstol {set_['abstol']:g} A: forces resolved to "
        f"{set_['abstol']:g} N) on the "
        "quarter car, driven by "
        f"a seeded ISO 8608 road of class C and D at 72 and 108 km/h, for "
        f"{set_['duration_s']:g} s after {set_['settle_s']:g} s of settling, the road's PWL and "
        f"the outputs every {1e3 * set_['dt_s']:g} ms; the three seats of a scenario ride the "
        "same road. Between seat and base:", "",
        f"- **end-stops** at ±{1e3 * st['gap_m']:g} mm, k = {st['k_n_per_m']:g} N/m, c = "
        f"{st['c_ns_per_m']:g} N·s/m; sources: {src['gap']}; {src['k']}; {src['c']};",
        f"- **linkage friction** F0·tanh(v/v0), F0 = {st['f0_n']:g} N, v0 = "
        f"{1e3 * st['v0_m_per_s']:g} mm/s; sources: {src['f0']}; {src['v0']}.", "",
        "Seat RMS is unweighted (the study's metric) with its batch-means standard error "
        f"({set_['batches']} batches); VDV (ISO 2631-1 §6.3) is of the Wk-weighted seat "
        f"acceleration over the {set_['duration_s']:g} s window; 'linear' is the study's exact "
        "stationary value (its VDV the Gaussian expectation (3T)^¼·σ_wk). An impact is an "
        "entry into a stop. Each run's deck is in `nonlinear/` and runs in `ngspice -b` as it "
        "is.", "",
        "| seat | road | impacts/min | peak seat [m/s²] | seat RMS [m/s²] (± SE) | linear RMS | "
        "VDV [m/s^1.75] | linear VDV | max travel [mm] |",
        "|---|---|---|---|---|---|---|---|---|"]
    for design in DESIGNS:
        for key in SCENARIOS:
            m = s[design][key]
            lines.append(
                f"| {NAMES[design]} | {key} | {m['impacts_per_min']:.2f} | {m['peak_seat']:.3f} | "
                f"{m['seat_rms']:.4f} ± {m['seat_rms_se']:.4f} | {m['linear']['seat_rms']:.4f} | "
                f"{m['seat_vdv']:.3f} | {m['linear']['seat_vdv_expected']:.3f} | "
                f"{1e3 * m['max_travel']:.1f} |")
    lines += ["", "How far the linear conclusions move (seat RMS reduction against the passive "
              "seat on the same road, ± the standard error of the paired batches; 'resolved' "
              "when linear and nonlinear differ by more than 4 standard errors):", "",
              "| road | paper's ISD linear | with stops | optimized linear | with stops |",
              "|---|---|---|---|---|"]
    for key, r in s["reductions"].items():
        cells = []
        for d in ("paper_isd", "optimized"):
            lin, nonl, se = r[f"{d}_linear"], r[f"{d}_nonlinear"], r[f"{d}_nonlinear_se"]
            moved = "resolved" if abs(nonl - lin) > 4 * se else "within 4 SE"
            cells += [f"{100 * lin:.1f} %", f"{100 * nonl:.1f} ± {100 * se:.1f} % ({moved})"]
        lines.append(f"| {key} | " + " | ".join(cells) + " |")
    w = nl["window"]
    secs = sum(s[d][k]["runtime_s"] for d in DESIGNS for k in SCENARIOS)
    steps = sum(s[d][k]["steps"] for d in DESIGNS for k in SCENARIOS)
    lines += ["", f"The figure `nonlinear.png` shows seat acceleration and stop force "
              f"{'around the first impact' if w['impact'] else 'around the peak acceleration (no impact)'} "
              f"of the {NAMES[w['design']]} seat on {w['scenario']}.", "",
              f"The {len(DESIGNS) * len(SCENARIOS)} runs took {secs:.0f} s of run time "
              f"({steps} accepted "
              f"time points, {1e3 * secs / max(steps, 1):.2f} ms each)."]
    return lines


def figure(result):
    """Seat acceleration and stop force over a window around an impact (None if not run)."""
    nl = result.nonlinear
    if nl is None:
        return None
    from analog.plotting import pyplot

    w = nl["window"]
    fig, axes = pyplot().subplots(2, 1, figsize=(8, 5.5), sharex=True)
    axes[0].plot(w["time"], w["acc"], "-")
    axes[0].set(ylabel="seat acceleration [m/s²]",
                title=f"{NAMES[w['design']]} seat, {w['scenario']}, with end-stops and friction")
    axes[1].plot(w["time"], w["stop_force"], "-", color="C3")
    axes[1].set(xlabel="time [s]", ylabel="end-stop force [N]")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig
