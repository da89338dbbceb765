"""One validation of configuration values (isd.validate): every reader names the key the
same way, and the road class and speed are checked once, with one speed range."""
from __future__ import annotations

import json

import pytest

from isd.defaults import SPEED_RANGE_KMH
from isd.design.spec import load_spec
from isd.errors import InputError, SpecError
from isd.ride.road import ISO_CLASSES
from isd.search.scenarios import ScenarioError, load_scenarios
from isd.study.config import ConfigError, load_config
from isd.synthesis.tjson import TJsonError, load_tjson
from isd.validate import Keys

SPEC = """netlist = "seat_isd_network.net"
[input]
road_class = {road_class}
speed_kmh = {speed}
[variables]
c11 = {{ low = 10, high = 2e4 }}
[objective]
terms = {{ "rms.seat" = 1.0 }}
normalise = false
"""


def _readers(tmp_path, road_class, speed):
    """(error class, key, callable) of each reader given a road class and a speed."""
    study = tmp_path / "study.json"
    study.write_text(json.dumps({"road_class": road_class, "speed_kmh": speed}))
    scen = tmp_path / "scenarios.json"
    scen.write_text(json.dumps([{"road_class": road_class, "speed_kmh": speed}]))
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC.format(road_class=json.dumps(road_class), speed=json.dumps(speed)))
    return [(ConfigError, study, "", lambda: load_config(study)),
            (ScenarioError, scen, "scenarios[0].", lambda: load_scenarios(scen)),
            (SpecError, spec, "input.", lambda: load_spec(spec))]


@pytest.mark.parametrize("speed", [0.05, 0, -36, 900, 1e300, "fast", True])
def test_one_speed_range_and_one_message(tmp_path, speed):
    for error, path, prefix, read in _readers(tmp_path, "C", speed):
        with pytest.raises(error) as exc:
            read()
        assert str(exc.value) == (f"{path}: key '{prefix}speed_kmh': must be a finite number in "
                                  f"[0.1, 500] km/h, got {speed!r}")


@pytest.mark.parametrize("road_class", ["Q", "", "AB", 3])
def test_one_road_class_check(tmp_path, road_class):
    for error, path, prefix, read in _readers(tmp_path, road_class, 36):
        with pytest.raises(error) as exc:
            read()
        assert str(exc.value) == (f"{path}: key '{prefix}road_class': must be an ISO 8608 road "
                                  f"class, one of {', '.join(ISO_CLASSES)}, got {road_class!r}")


def test_the_bounds_are_accepted_everywhere(tmp_path):
    for speed in SPEED_RANGE_KMH:
        for _, _, _, read in _readers(tmp_path, " d ", speed):
            read()  # no error: the bounds are in the range, the class is read as "D"
    assert load_scenarios(_readers(tmp_path, "d", 0.1)[1][1])[0].road_class == "D"


def test_every_reader_raises_an_input_error(tmp_path):
    """The commands map InputError to exit 2: each reader's error is one."""
    assert all(issubclass(e, InputError) for e in (ConfigError, ScenarioError, SpecError,
                                                    TJsonError))
    p = tmp_path / "T.json"
    p.write_text('{"numerator": [1, 2], "denominator": [1, true]}')
    with pytest.raises(TJsonError, match=r"key 'denominator\[1\]': must be a finite number "
                                         r"within the float range .*, got True"):
        load_tjson(str(p))


def test_keys_helpers():
    keys = Keys(SpecError, "f.toml")
    with pytest.raises(SpecError, match=r"^f.toml: key 'a': must be an integer in \[1, 3\], got 4$"):
        keys.integer("a", 4, 1, 3)
    with pytest.raises(SpecError, match=r"^f.toml: key 'b': must be a finite number > 0 s, got 0$"):
        keys.number("b", 0, unit="s", above=0.0)
    with pytest.raises(SpecError, match=r"got an integer of 400 digits$"):
        keys.number("c", 10 ** 399)
    with pytest.raises(SpecError, match=r"^f.toml: key 't.z': unknown key \(known: x, y\)$"):
        keys.known({"x": 1, "z": 2}, {"x", "y"}, "t.")
    assert keys.choice("d", "pso", ("pso", "de")) == "pso"
    assert Keys().number("e", 2) == 2.0
