"""T lines in transient: corners carried through chains of lines, the quadratic read of
the delayed waves and its bound, the history buffer, against closed forms and ngspice."""
import heapq

import numpy as np
import pytest

from analog.ngspice import run
from analog.tline_history import QUAD_ERR, WaveHistory
from analog.transient import tran
from circuits import parse_string

# two lines of incommensurate delays in cascade, mismatched at all three junctions: the
# corners arrive at TD1 + TD2, 2·TD1 + TD2, … which no multiple of one TD hits
CASCADE = """two lines in cascade
V1 in 0 DC 0 PULSE(0 1 1n 0.5n 0.5n 3n 40n)
Rs in a 25
T1 a 0 b 0 Z0=50 TD=1.33n
T2 b 0 c 0 Z0=100 TD=0.71n
RL c 0 300
.tran 0.05n 20n
.print tran v(a) v(b) v(c)
.end
"""


def _cascade_lattice(rs, z1, td1, z2, td2, rl, tstop):
    """The bounce diagram of source – line 1 – line 2 – load: for each node the
    ``(delay, weight)`` of ``v(node)(t) = Σ weight·a(t − delay)``, ``a`` the wave the
    source launches (``vin·z1/(rs + z1)``).  Arrivals at a junction scatter by its
    reflection (Γ) and transmission (1 + Γ) coefficients; equal arrival times merge."""
    gs, gl, g12 = (rs - z1) / (rs + z1), (rl - z2) / (rl + z2), (z2 - z1) / (z1 + z2)
    weights = {"a": {0: 1.0}, "b": {}, "c": {}}
    pending, heap = {}, []

    def push(t, kind, amp):
        key = (round(t * 1e15), kind)  # fs: merges equal sums of delays
        if t < tstop:
            if key not in pending:
                heapq.heappush(heap, key)
                pending[key] = 0.0
            pending[key] += amp

    def add(node, key, w):
        weights[node][key] = weights[node].get(key, 0.0) + w

    push(td1, "line 1 at b", 1.0)
    while heap:
        key = heapq.heappop(heap)
        t, kind, amp = key[0] * 1e-15, key[1], pending.pop(key)
        if kind == "line 1 at b":
            add("b", key[0], (1 + g12) * amp)
            push(t + td1, "line 1 at a", g12 * amp)
            push(t + td2, "line 2 at c", (1 + g12) * amp)
        elif kind == "line 1 at a":
            add("a", key[0], (1 + gs) * amp)
            push(t + td1, "line 1 at b", gs * amp)
        elif kind == "line 2 at c":
            add("c", key[0], (1 + gl) * amp)
            push(t + td2, "line 2 at b", gl * amp)
        else:
            add("b", key[0], (1 - g12) * amp)
            push(t + td2, "line 2 at c", -g12 * amp)
            push(t + td1, "line 1 at a", (1 - g12) * amp)
    return {n: [(k * 1e-15, w) for k, w in sorted(d.items())] for n, d in weights.items()}


def _pulse(t):
    return np.interp(t, [0, 1e-9, 1.5e-9, 4.5e-9, 5e-9, 1.0], [0, 0, 1, 1, 0, 0])


@pytest.mark.ngspice
def test_corners_through_a_cascade_of_two_lines(ngspice):
    r = tran(parse_string(CASCADE))
    terms = _cascade_lattice(25, 50, 1.33e-9, 100, 0.71e-9, 300, 20e-9)
    ref = run(CASCADE, executable=ngspice).plot("tran")
    tt = ref.vectors["time"].real
    h = np.max(np.diff(tt))
    for n in "abc":
        def exact(t):
            return sum(w * _pulse(t - d) * 50 / 75 for d, w in terms[n])
        # every corner on every path is a time point: exact to rounding (with the
        # corners of one TD's multiples only, 7e-4 off)
        assert np.max(np.abs(r[f"v({n})"] - exact(r.time))) < 1e-13, n
        # ngspice reads the delayed waves by a quadratic through three of its points,
        # which across a corner of slope change Δs errs by up to 0.1925·Δs·h; each
        # delayed copy of a (its corners' Δs = 4/3 V/ns) carries its own such error
        bound = 0.1925 * (4 / 3) * 1e9 * h * sum(abs(w) for _, w in terms[n])
        err = np.max(np.abs(ref.vectors[f"v({n})"].real - exact(tt)))
        assert err < bound, (n, err, bound)


def _lattice(t, vin, rs, z0, rl, td, passes=60):
    """Near and far port voltages of one line between a source resistance and a load."""
    gs, gl = (rs - z0) / (rs + z0), (rl - z0) / (rl + z0)
    a = lambda s: vin(s) * z0 / (rs + z0)  # noqa: E731 - the incident wave
    near = a(t) + (1 + gs) * sum(gl ** k * gs ** (k - 1) * a(t - 2 * k * td)
                                 for k in range(1, passes))
    far = (1 + gl) * sum((gl * gs) ** k * a(t - (2 * k + 1) * td) for k in range(passes))
    return near, far


def test_quadratic_read_of_a_sine_within_its_bound():
    """A resistive circuit has no truncation error: what is left is the delayed read.
    TD is no multiple of the step, so every read falls between time points."""
    w, h, td = 2 * np.pi * 100e6, 0.1e-9, 1.537e-9
    deck = ("sine through a mismatched line\nV1 in 0 DC 0 SIN(0 1 100meg)\nRs in c 25\n"
            f"T1 c 0 d 0 Z0=50 TD={td!r}\nRL d 0 200\n.tran 0.1n 20n\n.end\n")
    r = tran(parse_string(deck))
    near, far = _lattice(r.time, lambda t: np.where(t > 0, np.sin(w * t), 0.0),
                         25, 50, 200, td)
    # a read errs by QUAD_ERR·h³·|w'''|; w = v + Z0 i is twice a travelling wave, at most
    # (2/3)/(1 − |Γs·ΓL|) of the source's 1 V, and each error returns after a round trip
    # scaled by |Γs·ΓL| = 0.2.  (A linear read errs by h²ω²/8 of the wave: 3.9e-4 here.)
    loop = 1 / 3 * 0.6
    bound = QUAD_ERR * (h * w) ** 3 * 2 * (2 / 3) / (1 - loop) / (1 - loop)
    for name, exact in (("v(c)", near), ("v(d)", far)):
        err = np.max(np.abs(r[name] - exact))
        assert err < bound, (name, err, bound)


def test_history_reads_a_quadratic_exactly_across_compactions():
    """Waves that are quadratic between corners are read exactly (three points), also
    after the buffer dropped what the delay can no longer reach, and their third
    differences (the read error estimate of each step) vanish."""
    td = np.array([0.3, 0.7])
    marks = np.array([5.0])  # a corner: the quadratic changes at t = 5
    wave = lambda t: np.where(t < 5, 1 + t - 0.2 * t ** 2, 1 + 3 * (t - 5) + 0.1 * (t - 5) ** 2)  # noqa: E731
    hist = WaveHistory(np.full(4, 1.0), td, marks, 1e-3, 1e-12, capacity=16)
    worst = 0.0
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.005, 0.02, 2000))
    t = np.sort(np.append(t[t < 5 - 0.005], np.append([5.0], t[t > 5 + 0.005])))
    for tk in t:
        tau = tk + 0.005
        got = hist.at(tau)
        q = np.repeat(tau - td, 2)
        want = np.where(q > 0, wave(q), 1.0)
        # every read sits on one side of the corner; rounding of the divided differences
        assert np.max(np.abs(got - want)) < 1e-11, tk
        worst = max(worst, hist.read_ratio(tk, np.repeat(wave(tk), 4)))
        hist.accept(tk, np.repeat(wave(tk), 4))
    # the buffer holds one longest delay (≤ 0.7/0.005 + 3 points), doubled at most once
    # beyond: compacted many times over the 2 000 steps, not grown with them
    assert len(hist.T) <= 2 * 2 ** np.ceil(np.log2(0.7 / 0.005 + 3)) and hist.T[0] > 20
    assert worst < 1e-6  # no third derivative: no read error (the corner is skipped)


def test_read_error_estimate_of_a_cubic_is_its_bound():
    """w = t³ has w''' = 6 everywhere: the estimate of a candidate step is exactly
    QUAD_ERR·h³·6 over rtol·range + atol (uniform spacing h)."""
    h, rtol, atol = 0.01, 1e-3, 1e-9
    hist = WaveHistory(np.zeros(2), np.array([1.0]), np.zeros(1), rtol, atol)
    for k in range(1, 50):
        hist.accept(k * h, np.full(2, (k * h) ** 3))
    t = 50 * h
    want = QUAD_ERR * h ** 3 * 6 / (rtol * t ** 3 + atol)
    assert hist.read_ratio(t, np.full(2, t ** 3)) == pytest.approx(want, rel=1e-6)


SENS = """a line's Z0 in .sens
V1 in 0 DC 1 AC 1
Rs in a 25
T1 a 0 b 0 Z0=50 TD=2n
RL b 0 200
CL b 0 1p
.sens v(b)
.end
"""


@pytest.mark.ngspice
def test_sensitivity_to_z0_as_ngspice_lists_it(ngspice):
    """ngspice 39 lists ``t1_z0`` (and no TD) in DC and AC ``.sens``.  AC: the exact
    derivative of the chain matrix, against central differences of the AC solution and
    ngspice's forward difference.  DC: 0, a lossless wire; ngspice prints −10⁶ times the
    derivative of its own DC solution, which moves with Z0 only through gmin."""
    from analog.ac import ac
    from analog.sens import sens

    ac_deck = SENS.replace(".sens v(b)", ".sens v(b) ac lin 3 1meg 100meg")
    s = sens(parse_string(ac_deck))
    h = 50 * 1e-4
    ys = [ac(parse_string(ac_deck.replace("Z0=50", f"Z0={50 + d!r}")), s.freqs,
             probes=["v(b)"])["v(b)"] for d in (h, -h)]
    fd = (ys[0] - ys[1]) / (2 * h)  # error O(h²): ~1e-8 of the derivative
    assert np.max(np.abs(s["t1_z0"] - fd)) <= 1e-6 * np.max(np.abs(fd))
    ref = run(ac_deck, executable=ngspice).plots[-1].vectors["v(t1_z0)"]
    # ngspice's first frequency (its later ones drift: analog.sens); a forward difference
    # with a 1e-6 relative step: its error is ~1e-4 of the value here
    assert abs(s["t1_z0"][0] - ref[0]) <= 1e-4 * abs(ref[0])
    dc = sens(parse_string(SENS))
    assert dc.names == ("v1", "rs", "t1_z0", "rl") and dc["t1_z0"] == 0.0
    printed = run(SENS, executable=ngspice).plots[-1].vectors["v(t1_z0)"].real[0]
    vb = [run(SENS.replace("Z0=50", f"Z0={z}").replace(".sens v(b)", ".op"),
              executable=ngspice).op["v(b)"][0] for z in (50, 1050)]
    # (its v(b) moves by 4e-12 over 1 kΩ: two roundings of 1.1e-16 are 6e-5 of that)
    assert printed == pytest.approx(-1e6 * (vb[1] - vb[0]) / 1000, rel=1e-3)


def test_corners_along_many_paths_are_bounded():
    """Ten lines of incommensurate delays: the sums of delays along paths grow without
    end; the corners set stop at MAX_DELAYED_BREAKS, the earliest kept."""
    from analog.mna import assemble
    from analog.tline import MAX_DELAYED_BREAKS, delayed_breaks

    cards = ["ten lines", "V1 j0 0 DC 0 PULSE(0 1 1n 0.5n 0.5n 3n 40n)"]
    cards += [f"T{i} j{i} 0 j{i + 1} 0 Z0=50 TD={1 + 0.1 * i + 0.0137 * i * i:.4f}n"
              for i in range(10)]
    net = parse_string("\n".join(cards + ["RL j10 0 75", ".tran 0.1n 1u", ".end"]))
    # bounded work is the bounded count (speed belongs to bench/, not to a timed test)
    marks = delayed_breaks(assemble(net), net.analyses[0], np.zeros(0))
    assert MAX_DELAYED_BREAKS / 2 < len(marks) <= MAX_DELAYED_BREAKS + 1
    # the earliest corners are all there: TD1 + TD2 (two lines' first path) is one
    assert np.min(np.abs(marks - (1e-9 + 1.1137e-9))) < 1e-20
