"""``python -m isd.synth T.json [-o OUTDIR] [--form NAME] [--tolerance REL] [--km KM] [--force]``

Certify a mechanical admittance T(s) as positive real, synthesise it as a
network of springs, dampers and inerters, map it onto the mechatronic inerter's
external R/L/C network, and write netlists, a report and drawings.

Input ``T.json``: one JSON object; numbers are read exactly as typed (decimal
text → rational, so 0.1 is 1/10, not the nearest double)::

    key           type                     unit     default / meaning
    name          string [A-Za-z0-9_.-]+   -        the file's stem; names OUTDIR
    numerator     list of numbers          N*s/m    required; T(s) numerator, highest
                  (1 to 9 entries)                  power of s first (order <= 8)
    denominator   list of numbers          -        required; highest power first
    b0            number >= 0              kg       0; physical inerter in parallel
    km            number > 0               H*N/m    the study's Km (.param km of
                                                    netlists/lib/paper_params.lib)
    units         string                   -        "N*s/m" (the only one accepted)

  e.g. {"name": "study", "numerator": [1.28e7, 4.86e9, 4.66e8],
        "denominator": [2.03e4, 7.15e6, 7.35e5], "b0": 87.93, "km": 4055}

Forms (``--form``; default auto): auto, five-A1 … five-D4 and foster-y-*/foster-z-*
(closed-form five-element networks of biquadratics), first-order, extraction
(regular functions, any order), bott-duffin (any PR function that is not lossless),
foster1, foster2, cauer1, cauer2 (lossless, damper–spring, damper–inerter); an
unknown name lists them with their structures.

Without ``--tolerance`` the certificate is exact: T must be PR as given.  With
``--tolerance REL`` a T that is not PR (or has near-common pole–zero factors) is
replaced by the nearest PR function found within relative coefficient change
REL (``isd.synthesis.pr_distance``: root projection onto the jω axis and cancellation,
or a damper ε added), and the terminal, ``report.md`` and ``synthesis.json`` say
how far it moved (relative coefficient change, max |ΔT(jω)|/|T(jω)|).

Output (``OUTDIR``, default ``synth_<name>/``): ``mechanical.net`` and
``electrical.net`` (runnable test benches: unit velocity source across the
network, resp. across b0 ∥ motor closed by the R/L/C network; ``i(Vseat)`` is
the force), ``mechanical.cir``/``electrical.cir`` (ngspice 39 decks),
``mechanical.lcapy``/``electrical.lcapy``, ``network.lib`` (``.subckt TNET p
n``: T(s)), ``mechatronic.lib`` (``.subckt TMECH p n``: b0·s + T(s), the motor
subcircuit inlined), ``synthesis.json``, ``report.md``, ``bode.png`` and
``schematic.png`` (and the same drawing as ``schematic.svg``).  Existing files are never replaced without ``--force``;
every file is written atomically.

Exit codes: 0 ok; 2 malformed input (the JSON key and why; bad JSON as
``path:line:col``) or existing outputs without ``--force``; 3 not positive real
(the violated condition and witness), not realisable by the requested form, or a
failed round-trip self-check (the check and its numbers); 4 outputs cannot be
written (the file is named; the set is written all or nothing).
"""
from __future__ import annotations

import argparse
import os
import sys
from typing import Sequence

from circuits.cliutil import (
    FAILED,
    OK,
    BadInput,
    CannotWrite,
    Failed,
    add_out,
    add_version,
    check_out_dir,
    run_command,
)
from circuits.fileio import write_set
from isd.synthesis.tjson import load_tjson

__all__ = ["main"]


OUTPUTS = ("mechanical.net", "electrical.net", "mechanical.cir", "electrical.cir",
           "mechanical.lcapy", "electrical.lcapy", "network.lib", "mechatronic.lib",
           "synthesis.json", "report.md", "bode.png", "schematic.png", "schematic.svg")


def _tolerance(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0 < v < 1:
        raise argparse.ArgumentTypeError(f"must be in (0, 1), got {text}")
    return v


def _witness(cert) -> str | None:
    from isd.synthesis.pr_text import fmt_complex, fmt_num

    if cert.witness_omega is not None:
        return (f"witness: ω = {fmt_num(cert.witness_omega)} rad/s, "
                f"Re T(jω) = {fmt_num(cert.witness_value)} N*s/m")
    if cert.witness_root is not None:
        return f"witness: root s = {fmt_complex(cert.witness_root)}"
    return None


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m isd.synth", description="\n\n".join(__doc__.split("\n\n")[1:-1]),
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Exit codes: 0 ok, 2 malformed input, 3 not positive-real / not realisable "
               "by the form / failed self-check, 4 outputs cannot be written.")
    p.add_argument("spec", metavar="T.json", help="the admittance T(s) (see the schema above)")
    add_out(p, "--outdir", dest="outdir", help="output directory (default: synth_<name>/)")
    add_version(p)
    p.add_argument("--form", default="auto",
                   help="realisation form (default auto; e.g. five-A1, bott-duffin, foster1, "
                        "cauer1; an unknown name lists them all)")
    p.add_argument("--tolerance", type=_tolerance, default=None, metavar="REL",
                   help="accept the nearest PR function within relative coefficient change REL "
                        "(0 < REL < 1; e.g. 1e-6) when T is not PR as given; default: exact")
    p.add_argument("--km", type=float, default=None, help="motor constant Km [H*N/m] (overrides the T.json's km; "
                        "default: the study's Km from netlists/lib/paper_params.lib)")
    p.add_argument("--force", action="store_true", help="replace existing output files")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; returns the exit code."""
    args = _parser().parse_args(argv)
    from isd.errors import EXIT_CODES
    return run_command(lambda: _main(args), EXIT_CODES)


def _main(args) -> int:
    if args.outdir:
        check_out_dir(args.outdir)  # before any synthesis, not after it
    spec = load_tjson(args.spec, args.km)
    from isd.synthesis import FORMS, FormNotApplicable, NotPositiveReal, synthesise

    if args.form not in FORMS:
        raise BadInput(f"--form: unknown form '{args.form}'; known forms:\n"
                       + "\n".join(f"  {k:14s} {v}" for k, v in FORMS.items()))
    outdir = args.outdir or f"synth_{spec.name}"
    check_out_dir(outdir)
    existing = [f for f in OUTPUTS if os.path.exists(os.path.join(outdir, f))]
    if existing and not args.force:
        raise BadInput(f"{outdir}: would replace {', '.join(existing)} (use --force)")
    try:
        syn = synthesise(spec.numerator, spec.denominator, args.form, args.tolerance)
    except NotPositiveReal as exc:
        print(f"error: {args.spec}: T(s) is not positive real\n{exc.certificate.to_text()}",
              file=sys.stderr)
        if args.tolerance is not None:
            print(f"error: {exc}", file=sys.stderr)
        w = _witness(exc.certificate)
        if w:
            print(w, file=sys.stderr)
        return FAILED
    except FormNotApplicable as exc:
        raise Failed(f"{args.spec}: {exc}") from None
    except (ValueError, ArithmeticError) as exc:  # the input was validated: numerical failure
        raise Failed(f"{args.spec}: synthesis failed numerically: {exc}") from None

    from isd.synthesis.outputs import build_outputs
    from isd.synthesis.selfcheck import SelfCheckFailed
    try:
        files, summary = build_outputs(spec, syn, outdir)
    except SelfCheckFailed as exc:
        raise Failed(f"{args.spec}: {exc}") from None
    except (ValueError, ArithmeticError) as exc:  # e.g. an element value beyond the float range
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise Failed(f"{args.spec}: the synthesised network cannot be written as circuits: "
                     f"{first}") from None
    except OSError as exc:
        raise CannotWrite(f"cannot build the outputs for {outdir}: {exc.strerror or exc}") from None
    # all or nothing (a failure or Ctrl-C leaves the directory as it was, or absent)
    problem = write_set(outdir, files, force=True)
    if problem:
        raise CannotWrite(problem)
    print(summary)
    return OK


if __name__ == "__main__":
    sys.exit(main())
