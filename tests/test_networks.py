"""Network classes as subcircuits (isd.networks): the library, the generic seat, and
short optimisations of several classes whose optima are checked to be passive and
reproducible from their netlists."""
from __future__ import annotations

import re
import time
from collections import Counter

import numpy as np
import pytest

import netlists
from analog.immittance import admittance
from analog.ngspice import run
from circuits import parse_file, parse_string
from circuits.library import lib_params
from isd.design.networks import LIBRARY_FILE, classes, library_text, network_class, seat_text, tnet
from isd.design.optimize import Constraint, Objective, Problem, Settings, pso
from isd.design.space import DesignSpace, Variable
from isd.ride.road import Road
from isd.seat.models import NETLISTS, base_filter, load, netlist_metrics
from isd.synthesis.catalogue import FIVE_ELEMENT
from isd.synthesis.positive_real import certify

#: Classes optimised (one per family A–D, a Foster form and a small one).
OPTIMISED = ("five-A1", "five-B1", "five-C1", "five-D1", "foster-z-kb", "cb-series")
B0 = Variable("b0", 0.0, 200.0, "linear")  # the seat's parallel inerter [kg], as in the study


@pytest.fixture(scope="module")
def drive():
    return base_filter(Road.iso("C", 36.0))


@pytest.fixture(scope="module")
def reference(drive):
    return netlist_metrics(load("seat_passive.net"), drive)


def _seat_file(tmp_path, name: str):
    path = tmp_path / f"seat_{network_class(name).slug}.net"
    path.write_text(seat_text(name, absolute=True), encoding="utf-8")
    return path


# --------------------------------------------------------------------------- the classes
def test_library_file_is_the_generators_output():
    text = netlists.lib(LIBRARY_FILE).read_text(encoding="utf-8")
    assert text == library_text(), "stale: run  python -m isd.networks --write -o netlists/lib/networks.lib --force"


def test_every_catalogue_form_is_a_class_with_its_elements():
    have = classes()
    assert [f.name for f in FIVE_ELEMENT] == [c for c in have if c.startswith(("five", "foster"))]
    assert len(FIVE_ELEMENT) == 22
    for form in FIVE_ELEMENT:
        cls = have[form.name]
        kinds = Counter({"damper": "c", "spring": "k", "inerter": "b"}[p.kind]
                        for p in cls.parameters)
        # the catalogue's structure text names one letter per element (k, c, b)
        assert kinds == Counter(re.findall(r"[kcb](?=\d|\W|$)", form.structure)), form.name
    assert {"damper", "ck-parallel", "ck-series"} <= set(have)
    text, params = tnet("five-A1")
    # values in circuits' exact spelling (circuits.writer.number_text): 16.291k = 16291
    assert text.splitlines()[5].startswith(".subckt TNET p n params: c11=633.29 k11=16.291k")
    assert [(p.name, p.kind, p.unit) for p in params] == [
        ("c11", "damper", "N*s/m"), ("k11", "spring", "N/m"), ("c33", "damper", "N*s/m"),
        ("c22", "damper", "N*s/m"), ("b1", "inerter", "kg")]
    assert "Rc11 p n {1/c11}" in text and "Lk11 p i1 {1/k11}" in text and "Cb1 i2 n {b1}" in text
    assert network_class("TNET_FIVE_A1") is network_class("five_a1") is have["five-A1"]
    with pytest.raises(KeyError, match="five-A1"):
        network_class("six-A1")


def test_each_tree_is_its_own_closed_form():
    """Every five-element class at random values is realised back by its catalogue form
    with the same element values (the tree is the form's, not a retyped one)."""
    rng = np.random.default_rng(7)
    scale = {"damper": 1e3, "spring": 1e4, "inerter": 1e2}
    for form in FIVE_ELEMENT:
        cls = classes()[form.name]
        for _ in range(20):  # a Foster form holds for a sign pattern of its residues only
            values = {p.name: scale[p.kind] * 10 ** rng.uniform(-1, 1) for p in cls.parameters}
            num, den = cls.network(values).admittance_poly()
            tree = form.build(tuple(float(c) for c in num.all_coeffs()),
                              tuple(float(c) for c in den.all_coeffs()))
            if tree is not None:
                break
        assert tree is not None, form.name
        back = sorted((e.kind, e.value) for e in
                      type(cls)(form.name, tree, cls.origin).network().elements)
        want = sorted((p.kind, values[p.name]) for p in cls.parameters)
        for (k1, v1), (k2, v2) in zip(back, want):
            assert k1 == k2 and v1 == pytest.approx(v2, rel=1e-9), form.name


def test_defaults_realise_the_study_network():
    paper = lib_params(netlists.lib("paper_params.lib"))
    a1 = {p.name: p.default for p in network_class("five-A1").parameters}
    assert a1 == {k: paper[k] for k in ("c11", "k11", "c33", "c22", "b1")}
    net = parse_file(NETLISTS / "seat_tnet.net")
    assert not net.warnings and net.param("five_a1_c11") == paper["c11"]


@pytest.mark.ngspice
def test_every_class_runs_in_ngspice(ngspice):
    """One bench, each class behind a 0 V sense source from a unit AC node: ngspice's
    i(vs) is T(jω), which the numeric admittance must reproduce (ck-parallel is left
    out: its lone spring closes a loop with the sources, singular at ngspice's DC
    operating point)."""
    names = [n for n in classes() if n != "ck-parallel"]
    lines = ["every network class", f".include {netlists.lib(LIBRARY_FILE)}", "V1 a 0 dc 0 ac 1"]
    for i, name in enumerate(names):
        lines += [f"Vs{i} a m{i} dc 0", f"X{i} m{i} 0 {network_class(name).subckt_name}"]
    lines += [".ac dec 10 0.01 1000", ".end"]
    text = "\n".join(lines) + "\n"
    ac = run(text, executable=ngspice).ac
    s = 2j * np.pi * ac["frequency"]
    for i, name in enumerate(names):
        num, den = admittance(parse_string("b\n" + tnet(name)[0] + "Xt p 0 TNET\n.end\n"), "p")
        t = np.polyval(num, s) / np.polyval(den, s)
        assert np.max(np.abs(ac[f"i(vs{i})"] - t) / np.abs(t)) <= 1e-6, name


# --------------------------------------------------------------------------- the seat
def test_generic_seat_is_the_study_seat(drive):
    tnet_seat = netlist_metrics(load("seat_tnet.net"), drive)
    study = netlist_metrics(load("seat_isd_network.net"), drive)
    assert tnet_seat.keys() == study.keys()
    for k, v in study.items():
        assert abs(tnet_seat[k] - v) <= 1e-12 * abs(v), k


def test_switching_the_class_keeps_the_seat(tmp_path, drive):
    path = _seat_file(tmp_path, "five-B1")
    net = parse_file(path)
    assert any(i.subckt == "tnet_five_b1" for i in net.instances)
    # the human keeps its c2, c3 although the class's subcircuit has elements c2, c3
    assert net.element("r.xh.rc2").value == 1 / lib_params(netlists.lib("paper_params.lib"))["c2"]
    with pytest.raises(ValueError, match="tnet_"):
        seat_text("five-B1", NETLISTS / "seat_passive.net")


@pytest.mark.slow
@pytest.mark.parametrize("name", OPTIMISED)
def test_short_optimisation_is_passive_and_reproducible(tmp_path, drive, reference, name):
    t0 = time.perf_counter()
    cls = network_class(name)
    path = _seat_file(tmp_path, name)
    variables = cls.variables() + [B0]
    space = DesignSpace(parse_file(path), drive, [v.name for v in variables])
    objective = Objective((("rms.seat", 1.0),), (Constraint("sws", 1.0),))
    problem = Problem(space, variables, objective, reference)
    start = {**{cls.global_name(p.name): p.default for p in cls.parameters}, "b0": 87.93}
    result = pso(problem, np.random.default_rng(1), Settings(particles=16, iterations=25),
                 progress=False, init=[start])
    assert result.feasible
    # (a) the optimum's T(s), from its subcircuit, is positive-real (passive by construction)
    values = cls.values_of(result.design)
    num, den = admittance(parse_string("T\n" + cls.subckt("TNET", values)
                                       + "Xt p 0 TNET\n.end\n"), "p")
    assert certify(num, den).positive_real, (name, num, den)
    # (b) the batched metrics are those of the re-parsed netlist at the optimum
    again = netlist_metrics(parse_file(path, params=result.design), drive)
    for k, v in again.items():
        assert abs(result.metrics[k] - v) <= 1e-9 * abs(v), (name, k)
    reduction = 1 - result.metrics["rms.seat"] / reference["rms.seat"]
    print(f"{name}: seat RMS {result.metrics['rms.seat']:.4f} m/s² "
          f"({100 * reduction:.1f} % below passive), sws/ref "
          f"{result.metrics['sws'] / reference['sws']:.3f}, {time.perf_counter() - t0:.2f} s")
    assert reduction > 0.05


def test_the_command_names_the_library_file_the_generator_writes():
    """``isd.networks`` spells the file name itself (so --help loads no numerics)."""
    from isd import networks as command

    assert command.LIBRARY_FILE == LIBRARY_FILE
