"""What ``python -m analog`` does with ``.dc`` and ``.tf`` cards: the summary, the CSV or
the rawfile plot (kept apart from :mod:`analog.cli`, which dispatches here)."""
from __future__ import annotations

import os
import sys


def run_dc_tf(spec, system, out: str | None, stem: str, probes, after=None) -> None:
    """Print the summary of a ``.dc`` or ``.tf`` card, or write ``<stem>.dc.csv`` /
    ``<stem>.tf.csv`` into ``out``; ``after(result)`` then sees a ``.dc`` result (the
    ``.meas dc`` cards)."""
    if spec.kind == "tf":
        from .tf import tf
        res = tf(system, spec)
        if out:
            res.to_csv(os.path.join(out, f"{stem}.tf.csv"))
        else:
            print(f".tf  {spec.output.text} from {spec.source}")
            for line in res.lines():
                print(f"  {line}")
        return
    from .dc import dc
    res = dc(system, spec)
    for note in res.notes:  # a nonlinear sweep's points that needed gmin/source stepping
        print(note, file=sys.stderr)
    if after is not None:
        after(res)
    if out:
        res.to_csv(os.path.join(out, f"{stem}.dc.csv"), probes)
        return
    inner = spec.sweeps[0]
    tail = (f" x {spec.sweeps[1].name} {res.outer[0]:g} .. {res.outer[-1]:g}"
            if res.outer is not None else "")
    print(f".dc  {inner.name} {res.sweep[0]:g} .. {res.sweep[-1]:g}{tail} "
          f"({len(res.sweep)} points, {res.scale})")
    if res.fresh:
        print(f"  note: {len(res.fresh)} sweep value(s) ill-conditioned for the low-rank update "
              "(|1 + Δg·uᵀG⁻¹u| small against its terms) were solved by a fresh factorisation")
    for p in probes:
        v = res[p]
        print(f"  {p.text:<20s} min {v.min(): .6g}  max {v.max(): .6g}  first {v[0]: .6g}  "
              f"last {v[-1]: .6g}")


def raw_dc_tf(spec, system, after=None):
    """The rawfile plot of a ``.dc`` or ``.tf`` card (as ngspice 39 writes it);
    ``after(result)`` sees a ``.dc`` result."""
    if spec.kind == "tf":
        from .tf import tf, tf_plot
        return tf_plot(tf(system, spec))
    from .dc import dc, dc_plot
    res = dc(system, spec)
    if after is not None:
        after(res)
    return dc_plot(res)
