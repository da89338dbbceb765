"""``python -m analog FILE [--out DIR]``: run every analysis card of a netlist.

Exit codes: 0 ok; 2 the file cannot be read or is not a valid netlist (every
diagnostic printed as ``path:line:col``); 3 the circuit is singular for an
analysis (the reason printed); 4 an output cannot be written.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Sequence

import numpy as np

from circuits.cliutil import (
    BAD_INPUT,
    OK,
    BadInput,
    CannotWrite,
    Failed,
    add_out,
    add_version,
    check_out_dir,
    run_command,
)

EPILOG = """\
outputs (with --out DIR), for the outputs listed on the file's .print cards
(every node voltage when an analysis has no .print card):
  DIR/<stem>.op.csv     name,value             (DC operating point) [V, A]
  DIR/<stem>.ac.csv     freq,<out>.re,<out>.im,...   [Hz, V or A]
  DIR/<stem>.tran.csv   time,<out>,...               [s, V or A]
  DIR/<stem>.noise.csv  freq,onoise,inoise           [Hz, V/sqrt(Hz), V/sqrt(Hz) or A/sqrt(Hz)]
  DIR/<stem>.pz.csv     kind,re,im,multiplicity      (poles and zeros) [rad/s]
  DIR/<stem>.sens.csv   name,value (DC) or freq,<name>.re,<name>.im,... (AC)
  DIR/<stem>.sp.csv     freq,S_1_1.re,S_1_1.im,...,Y_k_j [S],Z_k_j [Ohm]
  DIR/<stem>.dc.csv     v-sweep|i-sweep|res-sweep|temp-sweep|param-sweep,<out>,...
  DIR/<stem>.tf.csv     name,value   (transfer function, input and output impedance [Ohm])
  DIR/<stem>.meas.csv   analysis,name,value,reason   (.meas; a failed one: no value)
  DIR/<stem>.four.csv   output,harmonic,freq,magnitude,phase_deg,norm_magnitude,
                        norm_phase_deg,thd_percent   (.four) [Hz, V or A, degrees, %]
.meas and .four results are also printed as ngspice prints them.
numbers are written with 17 significant digits. An existing output file is replaced only
with --force; the outputs appear together, once every analysis has succeeded.
with --format raw: DIR/<stem>.raw, ngspice's binary rawfile holding every analysis in
card order with all node voltages v(node) [V] and branch currents i(name) [A] (noise:
onoise_spectrum, inoise_spectrum); ngspice's `load` command and analog.ngspice.read_raw
read it.
exit codes: 0 ok, 2 bad netlist, 3 singular circuit, 4 cannot write outputs.
"""


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m analog", description="Run the analysis cards (.op .dc .tf .ac .tran .noise .pz .sens .sp) "
        "of a SPICE netlist with the exact linear solver.", epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("file", help="netlist (.net or .cir)")
    add_out(parser, metavar="DIR", help="write CSV results (or, with --format raw, a rawfile) "
            "into DIR")
    add_version(parser)
    parser.add_argument("--method", choices=("auto", "exact", "adaptive", "trap", "gear2", "trbdf2",
                                             "ngspice"), default="auto",
                        help="transient integration: exact discretisation, TR-BDF2 under "
                        "local-error control (adaptive), a second-order fixed-step "
                        "integrator on the sparse circuit, or ngspice 39's own variable "
                        "step with its truncation error, at its time points (ngspice) "
                        "(default auto: exact up to 400 unknowns per independent block, "
                        "adaptive beyond)")
    parser.add_argument("--force", action="store_true", help="replace existing output files")
    parser.add_argument("--format", choices=("csv", "raw"), default="csv",
                        help="with --out: one CSV per analysis (default) or one ngspice "
                        "binary rawfile")
    args = parser.parse_args(argv)
    from .errors import EXIT_CODES
    return run_command(lambda: _main(args), EXIT_CODES)


def _main(args) -> int:
    from circuits import NetlistError, parse_file
    final_dir = args.out
    if final_dir:
        check_out_dir(final_dir)  # before parsing and computing, not after
    import gc
    # the netlist lives to the end: frozen, later collections need not walk it again; the
    # collector stays off until then (re-enabled first, it walked every object parse_file
    # made once: 0.28 s of a 100 000-card deck)
    gc.disable()
    try:
        netlist = parse_file(args.file)
    except NetlistError as exc:
        print(exc, file=sys.stderr)
        return BAD_INPUT
    finally:
        gc.freeze()
        gc.enable()
    for w in netlist.warnings:
        print(w.format(), file=sys.stderr)
    from circuits.graph import check, relaxed_directions
    diags = check(netlist)  # every analysis card at once, as `python -m circuits check`
    errors = [d for d in diags if d.severity == "error"]
    if errors:  # what check calls an error is refused, before any analysis runs
        for d in errors:
            print(d.format(), file=sys.stderr)
        raise Failed(f"{args.file}: singular circuit: {errors[0].message}")
    for w in relaxed_directions(diags):  # where the DC state is taken relaxed
        print(w.format(), file=sys.stderr)
    if not os.path.isfile(args.file):
        raise BadInput(f"{args.file}: no such file")
    if not netlist.analyses:
        raise BadInput(f"{args.file}: no analysis card (.op, .dc, .tf, .ac, .tran, .noise, .pz, "
                       ".sens or .sp) to run")
    stem = os.path.splitext(os.path.basename(args.file))[0]
    if final_dir:
        names = ([f"{stem}.raw"] if args.format == "raw" else
                 list(dict.fromkeys(f"{stem}.{spec.kind}.csv" for spec in netlist.analyses)))
        names += [f"{stem}.{k}.csv" for k, c in (("meas", netlist.measures),
                                                  ("four", netlist.fours)) if c]
        existing = [n for n in names if os.path.exists(os.path.join(final_dir, n))]
        if existing and not args.force:
            raise BadInput(f"{os.path.join(final_dir, existing[0])} exists (use --force to "
                           "replace it)")
    from .errors import SingularCircuitError
    from .mna import assemble
    system = assemble(netlist)
    args.meas_rows, args.four_rows = [], []  # filled by each analysis: .meas, .four
    try:
        if final_dir:
            import tempfile
            # every result is staged outside DIR and the set written by the one all-or-nothing
            # writer once every analysis has succeeded: a failure or Ctrl-C leaves DIR as it was
            with tempfile.TemporaryDirectory(prefix="analog-") as stage:
                args.out = stage
                plots = [_run(spec, system, args, stem) for spec in netlist.analyses]
                if args.format == "raw":  # one file for every analysis
                    from .rawfile import to_raw
                    files = {f"{stem}.raw": to_raw(netlist.title, plots)}
                else:
                    files = {n: Path(stage, n).read_bytes()
                             for n in sorted(os.listdir(stage))}
                files.update(_measure_files(netlist, args, stem))
            from circuits.fileio import write_set
            problem = write_set(final_dir, files, force=True)
            if problem:
                raise CannotWrite(problem)
        else:
            for spec in netlist.analyses:
                _run(spec, system, args, stem)
    except SingularCircuitError as exc:
        raise Failed(f"{args.file}: {exc.reason}") from None
    return OK


#: How the .ac summary shows each output modifier: (label format, unit suffix).
_MODIFIER_UNITS = {"": ("|{}|", ""), "m": ("{}", ""), "p": ("{}", " rad"), "r": ("{}", ""),
                   "i": ("{}", ""), "db": ("{}", " dB")}


def _summary_values(probe, values: np.ndarray) -> tuple[str, np.ndarray, str]:
    """The probe's values in its own unit: a plain probe by magnitude, vp in radians (as
    ngspice prints it), vdb in dB, vr/vi signed."""
    fmt, unit = _MODIFIER_UNITS[probe.modifier]
    shown = np.abs(values) if probe.modifier == "" else np.real(values)
    return fmt.format(probe.text), shown, unit


def _probes(system, analysis: str):
    from .transient import default_probes
    return default_probes(system, analysis)


def _measure_files(netlist, args, stem: str) -> dict[str, bytes]:
    """``<stem>.meas.csv`` and ``<stem>.four.csv`` when the netlist has those cards."""
    files = {}
    if netlist.measures:
        from .measure import meas_csv
        files[f"{stem}.meas.csv"] = meas_csv(args.meas_rows)
    if netlist.fours:
        from .fourier import four_csv
        files[f"{stem}.four.csv"] = four_csv(args.four_rows)
    return files


def _measure_probes(netlist, kind: str) -> list:
    """:func:`analog.measure.measure_probes`, imported only for a deck with .meas/.four."""
    if not (netlist.measures or netlist.fours):
        return []
    from .measure import measure_probes
    return measure_probes(netlist, kind)


def _measure(kind: str, system, scale, vector, args) -> None:
    """The .meas cards of one analysis (and .four after a transient), printed as ngspice."""
    netlist = system.netlist
    if netlist.measures:
        from .measure import run_measures
        run_measures(netlist, kind, scale, vector, args.meas_rows)
    if kind == "tran" and netlist.fours:
        from .fourier import run_fours
        run_fours(netlist, scale, vector, args.four_rows)


def _tran_vector(res):
    """Probe → transient samples (the probes asked of tran, by their base vector)."""
    from circuits import Probe

    from .results import apply_modifier
    return lambda p: apply_modifier(res[Probe(p.quantity, p.args)], p.modifier)


def _noise_vector(res):
    return lambda p: res.onoise if p.args[0] == "onoise" else res.inoise


def _run(spec, system, args, stem: str):
    """Run one analysis card; print its summary or write its CSV, or return its
    :class:`~analog.rawfile.Plot` for ``--format raw``."""
    out = args.out
    if out and args.format == "raw":
        return _raw_plot(spec, system, args)
    if spec.kind in ("dc", "tf"):
        from .dc_cli import run_dc_tf
        return run_dc_tf(spec, system, out, stem, _probes(system, "dc"),
                         lambda res: _measure("dc", system, res.sweep, res.__getitem__, args))
    if spec.kind == "op":
        from .op import op
        res = op(system)
        for note in res.notes:  # gmin/source stepping of a nonlinear circuit, as ngspice says
            print(note, file=sys.stderr)
        names = [f"v({n})" for n in system.nodes] + [f"i({b.lower()})" for b in system.branches]
        values = list(res.x)
        if out:
            from .results import write_csv_atomic
            write_csv_atomic(os.path.join(out, f"{stem}.op.csv"), ["name", "value"], [names, values])
        else:
            print(".op  DC operating point")
            for n, v in zip(names, values):
                print(f"  {n:<24s} {v: .9g}")
    elif spec.kind == "ac":
        from .ac import ac
        from .outputs import add_expressions, expand
        probes = _probes(system, "ac")
        base = expand(probes)  # only what is printed or measured is kept per frequency
        res = ac(system, spec, probes=base + [p for p in _measure_probes(system.netlist, "ac")
                                              if p not in base])
        _measure("ac", system, res.freqs, res.__getitem__, args)
        add_expressions(res.values, probes, res.__getitem__, system.netlist)
        if out:
            res.to_csv(os.path.join(out, f"{stem}.ac.csv"), probes)
        else:
            print(f".ac  {len(res.freqs)} points, {res.freqs[0]:g} Hz .. {res.freqs[-1]:g} Hz")
            for p in probes:
                label, values, unit = _summary_values(p, res[p])
                k = int(np.argmax(values))
                print(f"  {label}  max {values[k]:.6g}{unit} at {res.freqs[k]:.6g} Hz, "
                      f"first {values[0]:.6g}{unit}, last {values[-1]:.6g}{unit}")
    elif spec.kind == "tran":
        from .outputs import add_expressions, expand
        from .transient import tran
        probes = _probes(system, "tran")
        base = expand(probes)
        extra = [p for p in _measure_probes(system.netlist, "tran") if p not in base]
        res = tran(system, spec, probes=base + extra, method=args.method)
        _note_method(args, res)
        _measure("tran", system, res.time, _tran_vector(res), args)
        add_expressions(res.values, probes, _tran_vector(res), system.netlist)
        if extra or base != probes:  # only the .print outputs are shown and written
            res = type(res)(res.time, {p.text: res[p] for p in probes}, res.inputs, res.system,
                            res.method)
        if out:
            res.to_csv(os.path.join(out, f"{stem}.tran.csv"))
        else:
            print(f".tran  {len(res.time)} points, {res.time[0]:g} s .. {res.time[-1]:g} s "
                  f"({res.method})")
            for name, v in res.values.items():
                print(f"  {name:<20s} min {v.min(): .6g}  max {v.max(): .6g}  final {v[-1]: .6g}")
    elif spec.kind == "pz":
        from .pz import pz
        res = pz(system.netlist, spec)
        if out:
            res.to_csv(os.path.join(out, f"{stem}.pz.csv"))
        else:
            print(f".pz  v({spec.out_p},{spec.out_n}) / {spec.input} at ({spec.in_p},{spec.in_n})"
                  f" [rad/s]")
            for kind, values, mult in (("pole", res.poles, res.pole_multiplicity),
                                       ("zero", res.zeros, res.zero_multiplicity)):
                for k, (z, m) in enumerate(zip(values, mult), 1):
                    tail = f"  (multiplicity {m})" if m > 1 else ""
                    print(f"  {kind}({k}) = {z.real: .9g}, {z.imag: .9g}{tail}")
    elif spec.kind == "sp":
        from .sp import sp
        res = sp(system.netlist, spec)
        if out:
            res.to_csv(os.path.join(out, f"{stem}.sp.csv"))
        else:
            print(f".sp  {len(res.ports)} ports ({', '.join(res.ports)}), {len(res.freqs)} points "
                  f"{res.freqs[0]:g} .. {res.freqs[-1]:g} Hz")
            for name, v in res.vectors().items():
                if name.startswith("S_"):
                    db = 20 * np.log10(np.maximum(np.abs(v), 1e-300))
                    print(f"  {name:<8s} |S| dB  min {db.min():.6g}  max {db.max():.6g}")
                elif name in ("NF", "NFmin"):  # the noise flag (analog.spnoise)
                    print(f"  {name:<8s} dB     min {v.min():.6g}  max {v.max():.6g}")
    elif spec.kind == "sens":
        from .sens import sens
        res = sens(system.netlist, spec)
        if out:
            res.to_csv(os.path.join(out, f"{stem}.sens.csv"))
        elif res.freqs is None:
            print(f".sens  d {spec.output.text} / d parameter (DC)")
            for n, v in zip(res.names, res.values):
                print(f"  {n:<24s} {v: .9g}")
        else:
            print(f".sens  d {spec.output.text} / d parameter, {len(res.freqs)} frequencies "
                  f"{res.freqs[0]:g} .. {res.freqs[-1]:g} Hz: largest magnitude")
            for k, n in enumerate(res.names):
                print(f"  {n:<24s} {np.abs(res.values[:, k]).max(): .6g}")
    elif spec.kind == "noise":
        from .noise import noise
        res = noise(system, spec)
        _measure("noise", system, res.freqs, _noise_vector(res), args)
        if out:
            res.to_csv(os.path.join(out, f"{stem}.noise.csv"))
        else:
            print(f".noise  v({spec.output},{spec.ref}) from {spec.source}: {len(res.freqs)} points")
            print(f"  output noise {res.total_output_rms():.6g} V rms over "
                  f"{res.freqs[0]:g}..{res.freqs[-1]:g} Hz")


def _raw_plot(spec, system, args):
    """Every MNA unknown of one analysis, as a rawfile plot."""
    from . import rawfile
    if spec.kind in ("dc", "tf"):
        from .dc_cli import raw_dc_tf
        return raw_dc_tf(spec, system,
                         lambda res: _measure("dc", system, res.sweep, res.__getitem__, args))
    if spec.kind == "op":
        from .op import op
        return rawfile.op_plot(system, op(system).x)
    if spec.kind == "ac":
        from .ac import ac
        from .outputs import add_expressions, with_vectors
        res = ac(system, spec)
        _measure("ac", system, res.freqs, res.__getitem__, args)
        exprs = add_expressions({}, _probes(system, "ac"), res.__getitem__, system.netlist)
        return with_vectors(rawfile.ac_plot(system, res.freqs, res.x), exprs)
    if spec.kind == "tran":
        from circuits import Probe

        from .transient import tran
        unknowns = ([Probe("v", (n,)) for n in system.nodes]
                    + [Probe("i", (b,)) for b in system.branches])
        from .outputs import add_expressions, expand, with_vectors
        prints = _probes(system, "tran")
        extra = [p for p in _measure_probes(system.netlist, "tran") + expand(prints)
                 if p not in unknowns]
        res = tran(system, spec, probes=unknowns + list(dict.fromkeys(extra)),
                   method=args.method)
        _note_method(args, res)
        _measure("tran", system, res.time, _tran_vector(res), args)
        exprs = add_expressions({}, prints, _tran_vector(res), system.netlist)
        x = np.column_stack([res[p] for p in unknowns]) if unknowns else np.zeros((len(res.time), 0))
        return with_vectors(rawfile.tran_plot(system, res.time, x), exprs)
    if spec.kind == "pz":
        from .pz import pz
        res = pz(system.netlist, spec)
        return rawfile.pz_plot(res.poles, res.zeros)
    if spec.kind == "sp":
        from .sp import sp
        res = sp(system.netlist, spec)
        return rawfile.Plot.of("SP Analysis", (("frequency", "frequency", res.freqs.astype(complex)),
                               *((f"v({n})", "voltage", v) for n, v in res.vectors().items())))
    if spec.kind == "sens":
        from .sens import sens
        res = sens(system.netlist, spec)
        return rawfile.sens_plot(res.names, res.values, res.freqs)
    from .noise import noise
    res = noise(system, spec)
    _measure("noise", system, res.freqs, _noise_vector(res), args)
    return rawfile.noise_plot(res.freqs, res.onoise, res.inoise)


def _note_method(args, res) -> None:
    """Say so when ``auto`` integrated instead of solving exactly, and print the notes of a
    nonlinear circuit's operating point (gmin or source stepping, as ngspice says)."""
    for note in res.stats.get("notes", ()):
        print(note, file=sys.stderr)
    if args.method == "auto" and res.method not in ("exact", "trap", "gear"):
        from .defaults import TRAN_EXACT_LIMIT, TRAN_LTE_FRACTION
        from .tline import lines
        why = ("a T line's delay has no exact matrix-exponential form" if lines(res.system)
               else f"a block of more than {TRAN_EXACT_LIMIT} unknowns is beyond the "
               "exact solver's dense reduction")
        print(f"note: .tran: {why}: integrated by {res.method} TR-BDF2 (local "
              f"error per step ≤ {TRAN_LTE_FRACTION:g}·reltol of each waveform's range)", file=sys.stderr)
