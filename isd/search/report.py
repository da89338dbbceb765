"""``DIR/report.md`` and ``DIR/pareto.png`` (+ ``.svg``) of a network search, from results.sqlite.

Per scenario: the best network of each element count (seat RMS reduction under the
working-space limit, Formula 9's J), where the study's Fig. 3 network ranks among the
networks of its size, how the best networks move across scenarios, and the front of
seat-RMS reduction against element count.  Matplotlib is imported lazily.
"""
from __future__ import annotations

import io
from pathlib import Path

from circuits.fileio import write_atomic
from isd.defaults import NETLIST_CHECK_RTOL
from isd.search.store import Store

#: The study's network c11 ∥ [k11 — (c33 ∥ (c22 — b1))] in the search's notation.
FIG3 = "c ∥ (k + (c ∥ (c + b)))"


def summarise(rows: list[dict]) -> dict[str, list[tuple]]:
    """Per scenario, per element count: ``(n, networks, feasible rows, modes at s = 0,
    best feasible row or None)``, the rows ordered by objective."""
    by: dict[str, list[dict]] = {}
    for r in rows:
        by.setdefault(r["scenario"], []).append(r)
    out = {}
    for name, group in by.items():
        group = sorted(group, key=lambda r: (r["objective"] is None, r["objective"] or 0.0))
        table = []
        for n in sorted({r["elements"] for r in group}):
            sub = [r for r in group if r["elements"] == n]
            feas = [r for r in sub if r["feasible"]]
            loops = sum(_conserved(r) is not None for r in sub)
            table.append((n, len(sub), feas, loops, feas[0] if feas else None))
        out[name] = table
    return out


def _conserved(row: dict) -> str | None:
    """The row's conserved mode (rows stored before the column existed: from the network)."""
    if row.get("conserved") is not None or row.get("status") in ("spring-loop", "inerter-cutset"):
        return row.get("conserved") or row["status"]
    from isd.search.enumerate import parse_expression
    from isd.search.task import conserved_mode
    return conserved_mode(parse_expression(row["network"]))


def write_report(directory: str | Path, max_elements: int) -> list[str]:
    """Write the report and figure; returns the names of the files written."""
    directory = Path(directory)
    with Store(directory) as store:
        rows = [r for r in store.rows() if r["elements"] <= max_elements]
        meta = store.meta()
    by: dict[str, list[dict]] = {}
    for r in rows:
        by.setdefault(r["scenario"], []).append(r)
    lines = ["# Which network? Exhaustive search over spring–damper–inerter networks", "",
             f"{len(rows)} results ({len({r['network'] for r in rows})} networks of 1…{max_elements} "
             f"elements × {len(by)} scenario(s)) from `results.sqlite`. Objective: seat RMS "
             "acceleration [m/s²] with the working space ≤ the passive seat's; the seat is "
             "k1 ∥ b0 ∥ T(s) with the five-DOF human, T(s) the network (mobility analogy). "
             "Reductions are against the passive seat; J is the study's Formula 9 at the optimum. "
             "'Conserved mode' counts the networks that close a loop of springs with k1 or "
             "between their own branches (the preload is not determined by the network) or "
             "hold a cutset of inerters (a trapped momentum); they are evaluated in the relaxed "
             "state (no preload, no trapped momentum), which leaves every RMS unchanged, and a "
             "built seat must set the preload.",
             ""]
    best_by: dict[str, dict[int, dict]] = {}
    tables = summarise(rows)
    for name, group in by.items():
        group = sorted(group, key=lambda r: (r["objective"] is None, r["objective"] or 0.0))
        r0 = group[0]
        lines += [f"## Scenario {name}: ISO class {r0['road_class']}, {r0['speed_kmh']:g} km/h", "",
                  f"Passive seat: RMS {r0['passive_seat_rms']:.4f} m/s², SWS "
                  f"{1e3 * r0['passive_sws']:.3f} mm.", "",
                  "| elements | networks | feasible | conserved mode | best network | seat RMS [m/s²] | "
                  "reduction [%] | SWS / passive | J (Formula 9) |", "|---|---|---|---|---|---|---|---|---|"]
        best_by[name] = {}
        for n, count, feas, loops, b in tables[name]:
            if b is None:
                lines.append(f"| {n} | {count} | 0 | {loops} | – | – | – | – | – |")
                continue
            best_by[name][n] = b
            lines.append(f"| {n} | {count} | {len(feas)} | {loops} | `{b['network']}` | "
                         f"{b['seat_rms']:.4f} | {100 * b['reduction']:.2f} | "
                         f"{b['sws'] / b['passive_sws']:.4f} | {b['formula9']:.4f} |")
        fig3 = [r for r in group if r["network"] == FIG3]
        if fig3 and fig3[0]["feasible"]:
            same = [r for r in group if r["elements"] == fig3[0]["elements"] and r["feasible"]]
            rank = 1 + sum(r["objective"] < fig3[0]["objective"] for r in same)
            lines += ["", f"The study's Fig. 3 network `{FIG3}` ranks {rank} of {len(same)} feasible "
                      f"{fig3[0]['elements']}-element networks: seat RMS {fig3[0]['seat_rms']:.4f} "
                      f"m/s² ({100 * fig3[0]['reduction']:.2f} % below passive)."]
        lines.append("")
    if len(best_by) > 1:
        counts = sorted({n for d in best_by.values() for n in d})
        lines += ["## How the best networks move across scenarios", "",
                  "| scenario | " + " | ".join(f"best of {n}" for n in counts) + " |",
                  "|---|" + "---|" * len(counts)]
        for name, d in best_by.items():
            cells = [f"`{d[n]['network']}` ({100 * d[n]['reduction']:.1f} %)" if n in d else "–"
                     for n in counts]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
        lines.append("")
    lines += _regularity(rows, best_by)
    lines += _rechecks(rows)
    files = ["report.md"]
    best = [r for r in rows if r["feasible"]]
    if best:
        b = min(best, key=lambda r: r["objective"])
        text, rel = _mechatronic(b)
        write_atomic(directory / "best_mechatronic.lib", text)
        files.append("best_mechatronic.lib")
        files += _schematic(directory, b)
        lines += ["## The best network", "", "![the best network](best_network.png)", ""]
        synth_lines, synth_files = _synthesised(directory, b)
        lines += synth_lines
        files += synth_files
        lines += ["## The best network as a mechatronic inerter", "",
                  f"`{b['network']}` ({b['scenario']}, {100 * b['reduction']:.2f} % below passive) with "
                  f"b0 = {b['b0']:.6g} kg, mapped by Formula 14 (R = Km/c, L = Km/k, C = b/Km) onto the "
                  "motor's external network of the same topology: `best_mechatronic.lib` "
                  "(`.subckt TMECH p n`, motor from `netlists/lib/twoports.lib` inlined). Its "
                  f"admittance equals b0·s + T(s) of the stored network to {rel:.1e} (0.01–1000 Hz, "
                  "both solved by MNA).", ""]
    lines += ["The optimum values of every network are stored as a `.subckt TNET p n` (column "
              "`subckt`); plug one into `netlists/seat_tnet.net`, or synthesise its T(s) with "
              "`python -m isd.synth`.", ""]
    if rows:
        files += _pareto(directory, by)
        lines += ["![seat RMS reduction against element count](pareto.png)", ""]
        lines += _sws_front(by)
        files += _figure(directory, "pareto_sws", sws_figure(by))
        lines += ["![seat RMS against working space](pareto_sws.png)", ""]
        from isd.search.front import tradeoff, tradeoff_figure, tradeoff_lines
        points = tradeoff(rows, meta)
        if points:
            lines += tradeoff_lines(points)
            files += _figure(directory, "tradeoff", tradeoff_figure(points))
    write_atomic(directory / "report.md", "\n".join(lines))
    return files


#: Sub-directory of the best network's isd.synth outputs.
SYNTH_DIR = "best_synth"


def _synthesised(directory: Path, row: dict) -> tuple[list[str], list[str]]:
    """The best network's T(s) through the synthesis of ``isd.synth``: its exact
    coefficients (from the stored values as rationals), certified and realised again,
    mapped onto the mechatronic inerter, all of isd.synth's outputs in ``best_synth/``."""
    import json
    from fractions import Fraction

    from circuits.fileio import write_set
    from isd.search.enumerate import parse_expression
    from isd.search.regularity import coefficients_at
    from isd.synthesis import SynthesisError, synthesise
    from isd.synthesis.mechatronic import km_study
    from isd.synthesis.outputs import build_outputs
    from isd.synthesis.tjson import TSpec

    values = json.loads(row["values"])
    net = parse_expression(row["network"])
    num, den = coefficients_at(net, {k: Fraction(v) for k, v in values.items() if k != "b0"})
    head = ["## The best network through isd.synth", ""]
    try:
        syn = synthesise(num, den)
    except SynthesisError as exc:
        return head + [f"`isd.synth` refuses the best network's T(s): {exc}", ""], []
    spec = TSpec("best_network", tuple(float(c) for c in num), tuple(float(c) for c in den),
                float(row["b0"]), km_study())
    files, _ = build_outputs(spec, syn, SYNTH_DIR)
    error = write_set(directory / SYNTH_DIR, files, force=True)
    if error:
        raise OSError(error)
    data = json.loads(files["synthesis.json"])
    res = data["residual"]
    lines = head + [
        f"T(s) of `{row['network']}` at its optimum, with exact coefficients, certified "
        f"positive-real ({'regular' if syn.certificate.regular else 'not regular'}) "
        f"and synthesised again by form `{syn.form}` ({syn.realisation}): "
        f"`{syn.network.describe()}`, round trip {res['symbolic']:.1e} (symbolic), "
        f"{res['mna_mechanical']:.1e} (MNA). On the mechatronic inerter (b0 = {row['b0']:.6g} kg "
        f"∥ motor, Km = {spec.km:g} H·N/m ∥ R/L/C network) its admittance matches b0·s + T(s) to "
        f"{res['mna_mechatronic']:.1e}: `{SYNTH_DIR}/` holds isd.synth's netlists (`.net`, ngspice "
        "`.cir`, lcapy), libraries, report and drawings.", ""]
    return lines, [f"{SYNTH_DIR}/{f}" for f in files]


def _rechecks(rows: list[dict]) -> list[str]:
    """How the optima's one-design re-checks went, naming the ill-conditioned ones."""
    from isd.search.task import ill_conditioned, recheck_passed

    checked = [r for r in rows if r.get("netlist_check_rel") is not None]
    if not checked:
        return []
    worst = max(float(r["netlist_check_rel"]) for r in checked)
    bad = [r for r in checked if not recheck_passed(r)]
    ill = [r for r in bad if ill_conditioned(r)]
    lines = ["## Re-checks", "",
             f"Each optimum was evaluated again by the one-design netlist path: {len(checked)} "
             f"re-checks, {len(checked) - len(bad)} within their tolerance ({NETLIST_CHECK_RTOL:g}, or the "
             f"conditioning of the variance when worse), largest difference {worst:.2g}."]
    if ill:
        lines += ["", "Ill-conditioned optima (an almost undamped mode: the variances are "
                  "uncertain at the level shown, beyond the search's precision):"]
        lines += [f"- `{r['network']}` ({r['scenario']}): differs by {r['netlist_check_rel']:.2g}, "
                  f"uncertain at {r['netlist_check_tol']:.2g}" for r in ill]
    if len(bad) > len(ill):
        lines += ["", f"{len(bad) - len(ill)} re-check(s) FAILED (see the command's errors)."]
    return lines + [""]


def _regularity(rows: list[dict], best_by: dict[str, dict[int, dict]]) -> list[str]:
    """The regularity section: per element count, the families shown non-regular (with a
    witness) and whether the best networks realise non-regular functions."""
    import json

    nets: dict[str, dict] = {}
    for r in rows:
        if r.get("family_regular") is not None:
            nets.setdefault(r["network"], r)
    if not nets:
        return []
    from isd.search.regularity import SAMPLES
    lines = ["## Regularity (Jiang–Smith)", "",
             "A positive-real T(s) is regular when the smallest value of Re T(jω), or of "
             "Re 1/T(jω), is reached at ω = 0 or ω = ∞. Each network's family (all positive "
             f"element values) was sampled at {SAMPLES} exact integer points; a non-regular "
             "sample proves the family reaches beyond the regular functions, all-regular "
             "samples only support that it does not.", "",
             "| elements | networks | with a non-regular sample | examples (witness values) |",
             "|---|---|---|---|"]
    for n in sorted({r["elements"] for r in nets.values()}):
        sub = [r for r in nets.values() if r["elements"] == n]
        bad = sorted((r for r in sub if not r["family_regular"]), key=lambda r: r["network"])
        shown = "; ".join(f"`{r['network']}` ({', '.join(f'{k}={v:g}' for k, v in json.loads(r['regular_witness']).items())})"
                          for r in bad[:3]) or "–"
        lines.append(f"| {n} | {len(sub)} | {len(bad)} | {shown}{' …' if len(bad) > 3 else ''} |")
    best_rows = [b for d in best_by.values() for b in d.values() if b.get("regular") is not None]
    if best_rows:
        irregular = sorted({b["network"] for b in best_rows if not b["regular"]})
        lines += ["", f"Best networks per scenario and element count whose optimum T(s) is "
                  f"not regular: {', '.join(f'`{x}`' for x in irregular) if irregular else 'none'} "
                  f"(of {len({b['network'] for b in best_rows})} distinct best networks)."]
    return lines + [""]


def _pareto(directory: Path, by: dict[str, list[dict]]) -> list[str]:
    return _figure(directory, "pareto", pareto_figure(by))


def _figure(directory: Path, stem: str, fig) -> list[str]:
    """Write ``fig`` as ``stem.png`` (200 dpi) and ``stem.svg``; returns their names."""
    from analog.plotting import pyplot
    plt = pyplot()

    for ext, kw in (("png", {"dpi": 200}), ("svg", {})):
        buf = io.BytesIO()
        fig.savefig(buf, format=ext, **kw)
        write_atomic(directory / f"{stem}.{ext}", buf.getvalue())
    plt.close(fig)
    return [f"{stem}.png", f"{stem}.svg"]


def sws_front(rows: list[dict]) -> list[dict]:
    """The feasible rows no other feasible row beats in both seat RMS and SWS (lower is
    better in each), by increasing SWS; of equal points the fewest elements."""
    feas = sorted((r for r in rows if r["feasible"] and r["sws"] is not None
                   and r["seat_rms"] is not None),
                  key=lambda r: (r["sws"], r["seat_rms"], r["elements"]))
    front, best = [], float("inf")
    for r in feas:
        if r["seat_rms"] < best:
            front.append(r)
            best = r["seat_rms"]
    return front


#: Points of the SWS front listed per scenario (the figure shows all of them).
FRONT_ROWS = 8


def _sws_front(by: dict[str, list[dict]]) -> list[str]:
    lines = ["## Seat RMS against working space", "",
             "Every network's optimum minimises the seat RMS with its SWS at most the passive "
             "seat's; many stop below the limit. Per scenario, the optima that no other optimum "
             "beats in both seat RMS and SWS (the front), from the smallest SWS up "
             f"(at most {FRONT_ROWS} listed, evenly spread):", "",
             "| scenario | front points | SWS / passive | seat RMS [m/s²] | reduction [%] | "
             "elements | network |", "|---|---|---|---|---|---|---|"]
    worse = damper_free = 0
    for name, group in by.items():
        front = sws_front(group)
        if not front:
            continue
        bad = [r for r in front if r["reduction"] < 0]
        worse += len(bad)
        damper_free += sum("c" not in r["network"] for r in bad)
        pick = sorted({round(i * (len(front) - 1) / max(FRONT_ROWS - 1, 1))
                       for i in range(min(FRONT_ROWS, len(front)))})
        for j, i in enumerate(pick):
            r = front[i]
            lines.append(f"| {name if j == 0 else ''} | {len(front) if j == 0 else ''} | "
                         f"{r['sws'] / r['passive_sws']:.4f} | {r['seat_rms']:.4f} | "
                         f"{100 * r['reduction']:.2f} | {r['elements']} | `{r['network']}` |")
    if worse:
        lines += ["", f"{worse} front points (all scenarios) have a seat RMS above the passive "
                  f"seat's; {damper_free} of them are networks without a damper, whose best is a "
                  "stiff seat that passes the base's motion on with a small working space: the "
                  "front's small-SWS end is a rigid seat, not a better suspension."]
    return lines + [""]


def sws_figure(by: dict[str, list[dict]]):
    """Seat RMS against SWS of every feasible optimum, each relative to its scenario's passive
    seat (a linear seat's road class only scales both), the front drawn as steps."""
    from analog.plotting import pyplot
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for name, group in by.items():
        feas = [r for r in group if r["feasible"] and r["sws"] is not None]
        if not feas:
            continue
        pts = ax.plot([r["sws"] / r["passive_sws"] for r in feas],
                      [r["seat_rms"] / r["passive_seat_rms"] for r in feas], ".", alpha=0.3, ms=3)
        front = sws_front(group)
        ax.plot([r["sws"] / r["passive_sws"] for r in front],
                [r["seat_rms"] / r["passive_seat_rms"] for r in front], "-",
                drawstyle="steps-post", color=pts[0].get_color(), label=f"front, {name}")
    ax.axhline(1.0, color="0.5", lw=0.8, ls="--")
    ax.set(xlabel="SWS (RMS) / passive seat's", ylabel="seat RMS acceleration / passive seat's",
           title="optima of every network: seat RMS against working space")
    ax.grid(alpha=0.3)
    if ax.lines:
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def pareto_figure(by: dict[str, list[dict]]):
    """Seat RMS reduction [%] of every feasible network against its element count, the best
    per count joined, per scenario; the counts are ticked as the integers they are."""
    from analog.plotting import pyplot
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    counts: set[int] = set()
    for name, group in by.items():
        feas = [r for r in group if r["feasible"]]
        if not feas:
            continue
        xs = [r["elements"] for r in feas]
        ys = [100 * r["reduction"] for r in feas]
        counts.update(int(x) for x in xs)
        pts = ax.plot(xs, ys, ".", alpha=0.35, ms=4)
        front = {}
        for r in feas:
            front[r["elements"]] = max(front.get(r["elements"], -1e9), 100 * r["reduction"])
        ks = sorted(front)
        ax.plot(ks, [front[k] for k in ks], "-o", color=pts[0].get_color(), label=f"best, {name}")
    if counts:
        ax.set_xticks(range(min(counts), max(counts) + 1))
    ax.set(xlabel="number of elements of the network", ylabel="seat RMS reduction vs passive [%]",
           title="networks meeting the working-space limit")
    ax.grid(alpha=0.3)
    if counts:
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def _mechatronic(row: dict) -> tuple[str, float]:
    """The row's network as b0 ∥ motor + R/L/C (``.subckt TMECH``), and the largest relative
    difference of its admittance from b0·s + T(s) over 0.01–1000 Hz."""
    import numpy as np

    from analog.immittance import admittance
    from circuits import parse_string
    from isd.search.mechatronic import row_subckt

    text = row_subckt(row)
    s = 2j * np.pi * np.logspace(-2, 3, 60)

    def y(body: str, sub: str) -> np.ndarray:
        num, den = admittance(parse_string(f"bench\n{body}\nXd a 0 {sub}\nRleak a 0 1e12\n.end\n"), "a")
        return np.polyval(num, s) / np.polyval(den, s)

    want = y(row["subckt"], "TNET") + float(row["b0"]) * s
    return text, float(np.max(np.abs(y(text, "TMECH") / want - 1)))


def _schematic(directory: Path, row: dict) -> list[str]:
    """``best_network.png``: the row's network with its optimum values (synthesis drawing)."""
    import tempfile

    from isd.search.store import row_network
    from isd.synthesis.drawing import schematic_png

    net = row_network(row)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "best_network.png"
        schematic_png(str(path), net, f"{row['network']}  ({100 * row['reduction']:.2f} % below passive, "
                                      f"b0 = {row['b0']:.4g} kg in parallel)")
        write_atomic(directory / "best_network.png", path.read_bytes())
    return ["best_network.png"]
