"""Swimmer files: every field is checked with a one-line error naming it; the shipped examples
load, round-trip, and match the package's own constructors."""

import copy
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjswim.errors import ParameterError
from mjswim.forcing import table_forcing
from mjswim.models.stroke import Stroke
from mjswim.params import table1, table2
from mjswim.swimmers import (example_names, from_params, load_swimmer, prescribed_three_sphere,
                             swimmer_from_dict)

from conftest import CHAIN_FILE

ROOT = Path(__file__).resolve().parents[1]

BASE = CHAIN_FILE


def _set(path, value):
    """A mutation of BASE: set the item at ``path`` (a tuple of keys) to ``value``."""
    def change(data):
        target = data
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value
    return change


def _drop(path):
    def change(data):
        target = data
        for key in path[:-1]:
            target = target[key]
        del target[path[-1]]
    return change


# (mutation, the start of the one-line message): one row per field and per way to get it wrong.
BAD = [
    (_set(("colour",), "red"), "colour: unknown key"),
    (_drop(("spheres",)), "spheres: missing"),
    (_drop(("arms",)), "arms: missing"),
    (_set(("spheres",), {"radius": 1}), "spheres: must be a list"),
    (_set(("arms",), "none"), "arms: must be a list"),
    (_set(("spheres",), [{"radius": 0.05, "position": [0, 0, 0]}]), "spheres: a swimmer needs at least 2"),
    (_set(("arms",), []), "arms: a swimmer needs at least one arm"),
    (_set(("mobility",), "lubrication"), "mobility: choose one of oseen, rpy, stokes"),
    (_set(("description",), 3), "description: must be a string"),
    (_set(("spheres", 1), [0.05, [0, 0, 0]]), "spheres[1]: must be a JSON object"),
    (_set(("spheres", 1, "colour"), "red"), "spheres[1].colour: unknown key"),
    (_drop(("spheres", 0, "radius")), "spheres[0].radius: missing"),
    (_drop(("spheres", 0, "position")), "spheres[0].position: missing"),
    (_set(("spheres", 0, "radius"), -0.05), "spheres[0].radius: must be a number > 0"),
    (_set(("spheres", 0, "radius"), "x"), 'spheres[0].radius: must be a finite number > 0, got "x"'),
    (_set(("spheres", 2, "position"), [1.05, 0.0]), "spheres[2].position: must be a list of 3 numbers"),
    (_set(("spheres", 2, "position"), [1.05, "0", 0.0]), "spheres[2].position[1]: must be a finite number"),
    (_set(("spheres", 2, "position"), [1.05, True, 0.0]), "spheres[2].position[1]: must be a finite number"),
    (_set(("spheres", 3, "position"), [1.1, 0.0, 0.0]), "spheres[3].position: overlaps spheres[2] at t* = 0"),
    (_set(("arms", 0), [0, 1]), "arms[0]: must be a JSON object"),
    (_drop(("arms", 0, "kind")), "arms[0].kind: missing"),
    (_set(("arms", 0, "kind"), "rod"), "arms[0].kind: choose one of prescribed, spring, muscle"),
    (_set(("arms", 1, "amplitude"), 0.1), "arms[1].amplitude: unknown key"),
    (_drop(("arms", 1, "spheres")), "arms[1].spheres: missing"),
    (_set(("arms", 1, "spheres"), [1, 7]), "arms[1].spheres: sphere index 7 out of range"),
    (_set(("arms", 1, "spheres"), [1, -1]), "arms[1].spheres: sphere index -1 out of range"),
    (_set(("arms", 1, "spheres"), [1, 1]), "arms[1].spheres: an arm joins two different spheres"),
    (_set(("arms", 1, "spheres"), [1, 2, 3]), "arms[1].spheres: must be a list of two sphere indices"),
    (_set(("arms", 1, "spheres"), [1, 2.0]), "arms[1].spheres: must be a list of two sphere indices"),
    (_set(("arms", 2, "spheres"), [2, 1]), "arms[2].spheres: spheres [2, 1] are already joined by arms[1]"),
    (_drop(("arms", 0, "rest")), "arms[0].rest: missing"),
    (_set(("arms", 1, "rest"), 0.0), "arms[1].rest: must be a number > 0"),
    (_set(("arms", 1, "rest"), 0.08), "arms[1].rest: the arm would be 0.08 long"),
    (_set(("arms", 0, "amplitude"), -0.01), "arms[0].amplitude: must be a number >= 0"),
    (_set(("arms", 0, "amplitude"), 0.6), "arms[0].amplitude: must be below rest"),
    (_set(("arms", 0, "amplitude"), 0.45), "arms[0].amplitude: the arm would be 0.05 long"),
    (_set(("arms", 0, "phase"), "pi"), "arms[0].phase: must be a finite number"),
    (_set(("arms", 0, "phase"), 1.0), "arms[0]: spheres 0 and 1 are 0.55 apart at t* = 0, but the arm's length"),
    (_drop(("arms", 1, "stiffness")), "arms[1].stiffness: missing"),
    (_set(("arms", 1, "stiffness"), "x"), 'arms[1].stiffness: must be a finite number >= 0, got "x"'),
    (_set(("arms", 1, "stiffness"), -1.0), "arms[1].stiffness: must be a number >= 0"),
    (_set(("arms", 1, "damping"), -0.5), "arms[1].damping: must be a number >= 0"),
    (_set(("arms", 1, "stiffness"), 0), "arms[1].stiffness: a spring with stiffness 0 and damping 0"),
    (_set(("arms", 2, "Js"), 0), "arms[2].Js: must be a number > 0"),
    (_drop(("arms", 2, "Jp")), "arms[2].Jp: missing"),
    (_set(("arms", 2, "K"), True), "arms[2].K: must be a finite number > 0, got true"),
    (_set(("arms", 2, "stiffness"), 1.0), "arms[2].stiffness: unknown key"),
    (_drop(("arms", 2, "forcing")), "arms[2].forcing: missing"),
    (_set(("arms", 2, "forcing"), []), "arms[2].forcing: a muscle needs a non-empty list"),
    (_set(("arms", 2, "forcing"), [[1, 0.0, 0.0]]), "arms[2].forcing: every coefficient is zero"),
    (_set(("arms", 2, "forcing"), [[0, 1.0, 0.0]]), "arms[2].forcing[0]: the harmonic index j must be an integer >= 1"),
    (_set(("arms", 2, "forcing"), [[1.5, 1.0, 0.0]]), "arms[2].forcing[0]: the harmonic index j"),
    (_set(("arms", 2, "forcing"), [[1, 1.0]]), "arms[2].forcing[0]: must be [j, a_j, b_j]"),
    (_set(("arms", 2, "forcing"), [[1, 1.0, 0.0], [1, 0.0, 1.0]]), "arms[2].forcing[1]: harmonic j = 1 is given twice"),
    (_set(("arms", 2, "forcing"), [[1, "1", 0.0]]), "arms[2].forcing[0][1]: must be a finite number"),
    (_set(("arms",), [BASE["arms"][0], BASE["arms"][1]]), "arms: spheres [3] are not joined to any other sphere"),
]


@pytest.mark.parametrize("change, message", BAD, ids=[m.split(":")[0] + "|" + m.split(":")[1][:24]
                                                     for _, m in BAD])
def test_a_bad_file_gives_one_line_naming_the_field(change, message):
    data = copy.deepcopy(BASE)
    change(data)
    with pytest.raises(ParameterError) as err:
        swimmer_from_dict(data)
    text = str(err.value)
    assert text.startswith(message), text
    assert "\n" not in text


def test_the_base_file_is_valid_and_round_trips():
    spec = swimmer_from_dict(copy.deepcopy(BASE))
    assert [a.kind for a in spec.arms] == ["prescribed", "spring", "muscle"]
    assert spec.muscles == (2,) and spec.prescribed == (0,)
    again = swimmer_from_dict(json.loads(json.dumps(spec.as_dict())))
    assert again == spec


@pytest.mark.parametrize("content, message", [
    ("{\"description\": \"caf\u00e9\"}".encode("latin-1"), "not UTF-8 text"),
    (json.dumps(BASE).encode("utf-16"), "not UTF-8 text"),
    (bytes(range(256)), "not UTF-8 text"),
    (("[" * 100_000 + "]" * 100_000).encode(), "nested too deeply"),
    (json.dumps(BASE).replace('"radius": 0.05', '"radius": 0.05, "radius": 0.06', 1).encode(),
     "key 'radius' is given twice"),
])
def test_a_file_that_is_not_one_json_swimmer_is_one_line(tmp_path, content, message):
    """Latin-1, UTF-16, binary, a nesting 100 000 deep, a key given twice: one clear
    ParameterError each (never UnicodeDecodeError, RecursionError, or the last value winning)."""
    bad = tmp_path / "bad.json"
    bad.write_bytes(content)
    with pytest.raises(ParameterError, match=message) as err:
        load_swimmer(bad)
    assert "\n" not in str(err.value)


def test_a_swimmer_file_can_be_read_from_a_pipe(tmp_path):
    """A named pipe (or /dev/stdin) is read like a file, as forcing files are."""
    import os
    import threading

    fifo = tmp_path / "swimmer.fifo"
    os.mkfifo(fifo)
    writer = threading.Thread(target=lambda: fifo.write_text(json.dumps(BASE)))
    writer.start()
    spec = load_swimmer(fifo)
    writer.join()
    assert spec == swimmer_from_dict(BASE)


def test_load_swimmer_reports_files_that_are_not_json_or_not_there(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ParameterError, match="line 1 column 2: not valid JSON"):
        load_swimmer(bad)
    top = tmp_path / "list.json"
    top.write_text("[1, 2]")
    with pytest.raises(ParameterError, match="the swimmer file: must be a JSON object"):
        load_swimmer(top)
    with pytest.raises(ParameterError, match="no such file and no such example .examples: chain4"):
        load_swimmer("no-such-swimmer")
    field = tmp_path / "field.json"
    data = copy.deepcopy(BASE)
    data["arms"][1]["stiffness"] = "x"
    field.write_text(json.dumps(data))
    with pytest.raises(ParameterError, match=r"field.json: arms\[1\].stiffness: must be"):
        load_swimmer(field)


def test_a_file_path_loads_like_an_example(tmp_path):
    path = tmp_path / "mine.json"
    path.write_text(json.dumps(BASE))
    spec = load_swimmer(path)
    assert spec.name == "mine" and spec == swimmer_from_dict(BASE)


EXAMPLES = ("table1", "table2", "passive-arm", "najafi-golestanian", "chain4", "triangle", "tetrahedron",
            "najafi-golestanian-wall", "two-swimmers", "flagellum")


def test_the_shipped_examples_are_the_ones_documented():
    assert set(example_names()) == set(EXAMPLES)


@pytest.mark.parametrize("name", EXAMPLES)
def test_every_example_loads_describes_itself_and_round_trips(name):
    spec = load_swimmer(name)
    assert spec.name == name and len(spec.description) > 20
    assert swimmer_from_dict(json.loads(json.dumps(spec.as_dict()))) == spec


def test_the_table_and_stroke_files_are_the_package_swimmers():
    assert load_swimmer("table1") == from_params(table1(), table_forcing("two-muscle"))
    assert load_swimmer("table2") == from_params(table2(), table_forcing("muscle-spring"))
    s = Stroke()
    assert load_swimmer("najafi-golestanian") == prescribed_three_sphere(s.alpha, s.lambda1, s.d, s.phi)


def test_the_examples_are_what_their_generator_writes():
    r = subprocess.run([sys.executable, str(ROOT / "compare" / "make_swimmer_files.py"), "--check"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


def test_the_examples_have_the_dimension_they_claim():
    def rank(name):
        x = load_swimmer(name).positions
        return int(np.linalg.matrix_rank(x - x.mean(axis=0), tol=1e-9))
    assert rank("chain4") == 1 and rank("triangle") == 2 and rank("tetrahedron") == 3
    assert len(load_swimmer("chain4").spheres) == 4 and len(load_swimmer("tetrahedron").spheres) == 4


def test_moved_keeps_the_prescribed_lengths_and_rejects_a_reflection():
    spec = load_swimmer("tetrahedron")
    angle = 0.7
    R = np.array([[math.cos(angle), -math.sin(angle), 0], [math.sin(angle), math.cos(angle), 0], [0, 0, 1]])
    moved = spec.moved(R, (1.0, -2.0, 0.5))          # validation re-checks the prescribed lengths
    assert np.allclose(moved.positions, spec.positions @ R.T + [1.0, -2.0, 0.5])
    with pytest.raises(ParameterError, match="proper 3x3 rotation"):
        spec.moved(np.diag([1.0, 1.0, -1.0]))


def test_a_bend_force_is_minus_the_gradient_of_its_energy_and_vanishes_when_straight():
    from mjswim.swimmers import BendSpec

    rng = np.random.default_rng(3)
    bend = BendSpec((0, 1, 2), 2.5)
    for _ in range(5):
        x = rng.normal(size=(4, 3))
        f = bend.forces(x)
        h = 1e-6
        for s in range(4):
            for c in range(3):
                xp, xm = x.copy(), x.copy()
                xp[s, c] += h
                xm[s, c] -= h
                # central differences: error ~ h^2 |E'''| ~ 1e-12 relative here
                grad = (bend.energy(xp) - bend.energy(xm)) / (2 * h)
                assert f[s, c] == pytest.approx(-grad, rel=1e-6, abs=1e-8)
        assert np.allclose(f.sum(axis=0), 0, atol=1e-12)                 # no net force
        assert np.allclose(np.cross(x, f).sum(axis=0), 0, atol=1e-12)    # no net torque
    straight = np.array([[0.0, 0, 0], [0.4, 0, 0], [1.1, 0, 0], [5, 5, 5]])
    assert bend.energy(straight) == pytest.approx(0, abs=1e-15)
    assert np.abs(bend.forces(straight)).max() < 1e-14
    # a small bend phi costs (stiffness / 2) phi^2
    phi = 1e-3
    bent = straight.copy()
    bent[2] = bent[1] + 0.7 * np.array([math.cos(phi), math.sin(phi), 0])
    assert bend.energy(bent) == pytest.approx(0.5 * 2.5 * phi**2, rel=1e-5)


def test_bends_round_trip_and_bad_bends_are_one_line():
    data = copy.deepcopy(BASE)
    data["bends"] = [{"spheres": [0, 1, 2], "stiffness": 3.0}]
    spec = swimmer_from_dict(data)
    assert len(spec.bends) == 1 and swimmer_from_dict(spec.as_dict()) == spec
    assert spec != swimmer_from_dict(BASE)
    for bends, message in (([{"spheres": [0, 1], "stiffness": 1.0}], r"bends\[0\].spheres: must be a list of three"),
                           ([{"spheres": [0, 1, 1], "stiffness": 1.0}], r"bends\[0\].spheres: a bend joins three different"),
                           ([{"spheres": [0, 1, 9], "stiffness": 1.0}], r"bends\[0\].spheres: a sphere index out of range"),
                           ([{"spheres": [0, 1, 2], "stiffness": 0}], r"bends\[0\].stiffness: must be a number > 0"),
                           ([{"spheres": [0, 1, 2]}], r"bends\[0\].stiffness: missing"),
                           ({"spheres": [0, 1, 2]}, "bends: must be a list")):
        data["bends"] = bends
        with pytest.raises(ParameterError, match=message):
            swimmer_from_dict(data)
