"""Result objects: plotting stays apart from the numerics and draws what was computed."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from analog.ac import ac
from analog.noise import noise
from analog.transient import tran
from circuits import parse_string

NET = """rc
V1 in 0 dc 0 ac 1 pulse(0 1 0 1u 1u 1 2)
R1 in out 1k
C1 out 0 1u
.ac dec 10 1 10k
.tran 10u 5m
.noise v(out) V1 dec 10 1 10k
.print ac v(out)
.print tran v(out)
"""


@pytest.mark.slow
def test_analog_numerics_do_not_import_matplotlib():
    code = ("import sys, analog.ac, analog.transient, analog.noise, analog.stochastic, analog.op; "
            "print('matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_plots_draw_the_computed_curves():
    import matplotlib
    matplotlib.use("Agg")
    net = parse_string(NET)
    a = ac(net)
    mag_ax, _ = a.plot(["v(out)"])
    np.testing.assert_allclose(mag_ax.lines[0].get_ydata(), 20 * np.log10(np.abs(a["v(out)"])))
    t = tran(net)
    ax = t.plot(["v(out)"])
    np.testing.assert_allclose(ax.lines[0].get_ydata(), t["v(out)"])
    n = noise(net)
    ax = n.plot()
    np.testing.assert_allclose(ax.lines[0].get_ydata(), n.onoise)
