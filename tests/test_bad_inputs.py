"""Bad input to every command, through the installed script: exit status 2, exactly one line on
stderr that names what to change, no traceback, and nothing written to the output folder.

Each case runs in a fresh folder (its working directory, where every --out points) holding only
the files the case needs; the folder must hold exactly those, unchanged, afterwards.  The cases
fail before any computation, so each takes a fraction of a second; they run a few at a time.
"""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from mjswim.swimmers import example_names

_LOCAL = Path(sys.executable).with_name("mjswim")
SCRIPT = str(_LOCAL) if _LOCAL.exists() else shutil.which("mjswim")

GOOD_FORCING = '{"arm1": [[1, 1.0, 0.0]], "arm2": [[1, 0.25, 0.0]]}'


def _swimmer_file(edit=None, arms=None) -> str:
    """The shipped triangle's file as JSON text, changed by ``edit(data)`` (or ``arms``)."""
    data = {"spheres": [{"radius": 0.05, "position": [0.0, 0.0, 0.0]},
                        {"radius": 0.05, "position": [0.6, 0.0, 0.0]},
                        {"radius": 0.05, "position": [0.0, 0.4, 0.0]}],
            "arms": arms or [
                {"spheres": [0, 1], "kind": "prescribed", "rest": 0.55, "amplitude": 0.05, "phase": 0.0},
                {"spheres": [0, 2], "kind": "prescribed", "rest": 0.4, "amplitude": 0.06,
                 "phase": 1.5707963267948966},
                {"spheres": [1, 2], "kind": "spring", "rest": 0.72, "stiffness": 0.5}]}
    if edit is not None:
        edit(data)
    return json.dumps(data)


def _set(path, value):
    """An edit of the file's dict: set data[path[0]][path[1]]... to value."""
    def edit(data):
        node = data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    return edit


def _drop(path):
    def edit(data):
        node = data
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]
    return edit


#: A two-sphere swimmer with one prescribed arm (valid, but it has no shape loop to draw).
ONE_ARM = json.dumps({"spheres": [{"radius": 0.05, "position": [0.0, 0.0, 0.0]},
                                  {"radius": 0.05, "position": [0.55, 0.0, 0.0]}],
                      "arms": [{"spheres": [0, 1], "kind": "prescribed", "rest": 0.5,
                                "amplitude": 0.05, "phase": 0.0}]})
SW = "--swimmer"
STIFF = "arms[2].stiffness=0.5:2:2"

# (name, argv, files to put in the folder first {name: text or None for a folder}, the text the
# one line must contain, extra environment)
CASES = [
    # PARAMS
    ("alpha-overlap", ["theory", "--alpha", "0.4"], {}, "need alpha < 0.25", {}),
    ("lambda1-range", ["theory", "--lambda1", "1.5"], {}, "lambda1=1.5 must lie in (0, 1)", {}),
    ("Js-negative", ["ode", "--eps", "0.3", "--Js", "-1"], {}, "Js (arm 1)=-1.0 must be a positive", {}),
    ("H-two-muscle", ["theory", "--H", "2"], {}, "drop --H or use --variant muscle-spring", {}),
    ("alpha-nan", ["theory", "--alpha", "nan"], {}, "alpha=nan must be a positive finite", {}),
    ("variant-typo", ["theory", "--variant", "two-muscles"], {}, "invalid choice: 'two-muscles'", {}),
    ("mobility-typo", ["ode", "--eps", "0.3", "--mobility", "osen"], {}, "invalid choice: 'osen'", {}),
    ("not-a-number", ["theory", "--K", "two"], {}, "argument --K: invalid float value: 'two'", {}),
    ("unknown-option", ["theory", "--kappa", "1"], {}, "unrecognized arguments: --kappa", {}),
    ("unknown-command", ["theroy"], {}, "invalid choice: 'theroy'", {}),
    # FORCING
    ("passive-arm-forced", ["theory", "--variant", "muscle-spring", "--a1", "1"], {},
     "arm 1 is the passive spring", {}),
    ("zero-forcing", ["theory", "--a1", "0", "--a2", "0"], {}, "the forcing is zero on both arms", {}),
    ("forcing-and-a1", ["theory", "--forcing", "f.json", "--a1", "1"], {"f.json": GOOD_FORCING},
     "give either --forcing FILE or --a1", {}),
    ("forcing-missing", ["theory", "--forcing", "none.json"], {}, "cannot read forcing file none.json", {}),
    ("forcing-folder", ["theory", "--forcing", "d"], {"d": None}, "cannot read forcing file d: Is a directory", {}),
    ("forcing-bad-json", ["theory", "--forcing", "f.json"], {"f.json": '{"arm1": [[1, 1, 0]]\n "arm2": []}'},
     "f.json, line 2 column 2: not valid JSON", {}),
    ("forcing-list", ["theory", "--forcing", "f.json"], {"f.json": "[[1, 1, 0]]"},
     "the top level must be an object", {}),
    ("forcing-unknown-key", ["theory", "--forcing", "f.json"], {"f.json": '{"arm3": []}'},
     "unknown key 'arm3'", {}),
    ("forcing-number", ["theory", "--forcing", "f.json"], {"f.json": '{"arm1": 5}'},
     "arm1 must be a list of harmonics [j, a_j, b_j], got 5", {}),
    ("forcing-null", ["theory", "--forcing", "f.json"], {"f.json": '{"arm1": null}'},
     "arm1 must be a list of harmonics [j, a_j, b_j], got None", {}),
    ("forcing-flat", ["theory", "--forcing", "f.json"], {"f.json": '{"arm1": [1, 1.0, 0.0]}'},
     "arm1[0]: each harmonic is [j, a_j, b_j] (three numbers), got 1 (a list of harmonics: wrap it", {}),
    ("forcing-pair", ["theory", "--forcing", "f.json"], {"f.json": '{"arm1": [[1, 1.0]]}'},
     "arm1[0]: each harmonic is [j, a_j, b_j] (three numbers), got [1, 1.0]", {}),
    ("forcing-string", ["theory", "--forcing", "f.json"], {"f.json": '{"arm1": [[1, "1.0", 0]]}'},
     "arm1[0]: a_1 (the sin(1 t*) coefficient) must be a number, got '1.0'", {}),
    ("forcing-j0", ["theory", "--forcing", "f.json"], {"f.json": '{"arm1": [[0, 1.0, 0]]}'},
     "arm1[0]: harmonic index j=0 must be an integer >= 1", {}),
    ("forcing-j-fraction", ["theory", "--forcing", "f.json"], {"f.json": '{"arm1": [[1.5, 1.0, 0]]}'},
     "harmonic index j=1.5 must be an integer >= 1", {}),
    ("forcing-duplicate", ["theory", "--forcing", "f.json"],
     {"f.json": '{"arm1": [[1, 1.0, 0], [1, 0, 1.0]]}'}, "arm1[1]: harmonic j=1 is given twice", {}),
    ("forcing-infinite", ["theory", "--forcing", "f.json"], {"f.json": '{"arm2": [[2, Infinity, 0]]}'},
     "arm2[0]: a_2 (the sin(2 t*) coefficient) must be finite", {}),
    # eps
    ("ode-no-eps", ["ode"], {}, "--eps is required for the muscle swimmers", {}),
    ("ode-eps-zero", ["ode", "--eps", "0"], {}, "eps=0 is no active tension", {}),
    ("ode-eps-negative", ["ode", "--eps", "-1"], {}, "eps=-1 must be a finite amplitude > 0", {}),
    ("ode-eps-inf", ["ode", "--eps", "inf"], {}, "eps=inf must be a finite amplitude > 0", {}),
    # optimize
    ("optimize-numerical-no-eps", ["optimize", "--numerical"], {}, "--numerical needs --eps", {}),
    ("optimize-omega", ["optimize", "--omega", "2"], {}, "drop --omega", {}),
    ("optimize-velocity", ["optimize", "--velocity", "papr"], {}, "invalid choice: 'papr'", {}),
    ("optimize-range", ["optimize", "--omega-min", "10", "--omega-max", "1"], {},
     "must satisfy 0 < low < high", {}),
    ("optimize-eps-zero", ["optimize", "--numerical", "--eps", "0"], {}, "eps=0 is no active tension", {}),
    ("optimize-grid", ["optimize", "--grid", "1"], {}, "argument --grid: 1 must be at least 3", {}),
    # simulate
    ("simulate-no-eps", ["simulate", "--periods", "2"], {}, "--eps is required", {}),
    ("simulate-eps-zero", ["simulate", "--eps", "0", "--periods", "2"], {}, "eps=0 is no active tension", {}),
    ("simulate-out-below-a-file", ["simulate", "--eps", "0.7", "--out", "f/traj.npz"], {"f": "x"},
     "f is a file, not a folder", {}),
    ("simulate-out-suffix", ["simulate", "--eps", "0.7", "--out", "traj.txt"], {},
     "give a name ending in .npz", {}),
    ("simulate-out-folder", ["simulate", "--eps", "0.7", "--out", "d"], {"d": None},
     "d is a folder: give a file name inside it", {}),
    ("simulate-stokes-zero", ["simulate", "--eps", "0.7", "--stokes-number", "0"], {},
     "stokes_number=0.0 must be a positive finite number", {}),
    ("simulate-dt", ["simulate", "--eps", "0.7", "--dt", "1"], {}, "timestep=1.0 must be at most 0.5", {}),
    ("simulate-periods", ["simulate", "--eps", "0.7", "--periods", "0"], {},
     "argument --periods: 0 must be at least 1", {}),
    ("simulate-ce-fraction", ["simulate", "--eps", "0.7", "--ce-fraction", "1.5"], {},
     "ce_fraction=1.5 must lie in (0, 1)", {}),
    ("simulate-levels", ["simulate", "--eps", "0.7", "--levels", "4"], {}, "invalid choice: 4", {}),
    ("simulate-prescribed-K", ["simulate", "--variant", "prescribed", "--K", "3"], {},
     "--K does not apply to the prescribed swimmer", {}),
    # render
    ("render-suffix", ["render", "--eps", "0.7", "--out", "clip.avi"], {},
     "give a name ending in .mp4 or .gif or .png", {}),
    ("render-eps-zero", ["render", "--eps", "0", "--out", "x.png"], {}, "eps=0 is no active tension", {}),
    ("render-no-eps", ["render", "--periods", "1", "--out", "x.mp4"], {}, "--eps is required", {}),
    ("render-width", ["render", "--eps", "0.7", "--width", "95", "--out", "x.mp4"], {},
     "width=95 must be an even number of pixels", {}),
    ("render-periods", ["render", "--eps", "0.7", "--periods", "0", "--out", "x.png"], {},
     "--periods 0.0: need a positive number of periods", {}),
    ("render-duration", ["render", "--eps", "0.7", "--duration", "0", "--out", "x.gif"], {},
     "duration=0.0 must be a positive number of seconds", {}),
    ("render-out-below-a-file", ["render", "--eps", "0.7", "--out", "f/a.mp4"], {"f": "x"},
     "f is a file, not a folder", {}),
    ("render-gl", ["render", "--eps", "0.7", "--periods", "1", "--out", "x.png"], {},
     "MUJOCO_GL=nosuch cannot make an OpenGL context here", {"MUJOCO_GL": "nosuch"}),
    # sweep
    ("sweep-nothing", ["sweep", "--route", "theory", "--out", "s.csv"], {}, "nothing to sweep", {}),
    ("sweep-param-fields", ["sweep", "--param", "eps=0.1:0.7", "--out", "s.csv"], {}, "three fields", {}),
    ("sweep-param-name", ["sweep", "--param", "mu=1:2:3", "--out", "s.csv"], {}, "cannot sweep 'mu'", {}),
    ("sweep-eps-zero", ["sweep", "--param", "eps=0:0.7:3", "--out", "s.csv"], {},
     "--param eps: every value must be > 0", {}),
    ("sweep-log-stray", ["sweep", "--param", "eps=0.1:0.7:3", "--log", "alpha", "--out", "s.csv"], {},
     "--log alpha: not a swept input", {}),
    ("sweep-both-fixed", ["sweep", "--param", "alpha=0.05:0.1:2", "--alpha", "0.1", "--out", "s.csv"], {},
     "alpha is both fixed (--alpha) and swept", {}),
    ("sweep-route", ["sweep", "--route", "mujuco", "--param", "eps=0.1:0.7:3", "--out", "s.csv"], {},
     "invalid choice: 'mujuco'", {}),
    ("sweep-mujoco-option", ["sweep", "--route", "theory", "--param", "eps=0.1:0.7:3", "--periods", "3",
                             "--out", "s.csv"], {}, "applies to --route mujoco only", {}),
    ("sweep-workers", ["sweep", "--param", "eps=0.1:0.7:3", "--workers", "0", "--out", "s.csv"], {},
     "argument --workers: 0 must be at least 1", {}),
    ("sweep-out-folder", ["sweep", "--param", "eps=0.1:0.7:3", "--out", "d"], {"d": None},
     "d is a folder: give a file name inside it", {}),
    ("sweep-out-plain-csv", ["sweep", "--route", "theory", "--param", "eps=0.1:0.7:3", "--out", "p.csv"],
     {"p.csv": "eps,delta_x\n0.1,2\n"}, "p.csv is not an mjswim sweep file (no '# meta:' line); give another --out", {}),
    ("sweep-resume-other-eps", ["sweep", "--route", "theory", "--param", "phase=0:1:2", "--eps", "0.5",
                                "--out", "s.csv"], {"s.csv": "SWEEP"}, "differs in: eps (file: 0.7, now: 0.5)", {}),
    ("sweep-resume-log", ["sweep", "--route", "theory", "--param", "phase=0.1:1:2", "--log", "phase",
                          "--out", "s.csv"], {"s.csv": "SWEEP"}, "differs in: log axes", {}),
    ("sweep-corrupt-meta", ["sweep", "--route", "theory", "--param", "phase=0:1:2", "--out", "s.csv"],
     {"s.csv": "CORRUPT"}, "s.csv line 2: the '# meta:' line is not valid JSON", {}),
    # sweep-plot
    ("plot-missing", ["sweep-plot", "none.csv", "--x", "phase", "--out", "f.png"], {},
     "cannot read none.csv: No such file", {}),
    ("plot-empty", ["sweep-plot", "e.csv", "--x", "phase", "--out", "f.png"], {"e.csv": ""},
     "e.csv is empty, not an mjswim sweep file", {}),
    ("plot-corrupt-meta", ["sweep-plot", "s.csv", "--x", "phase", "--out", "f.png"], {"s.csv": "CORRUPT"},
     "s.csv line 2: the '# meta:' line is not valid JSON", {}),
    ("plot-x", ["sweep-plot", "s.csv", "--x", "K", "--out", "f.png"], {"s.csv": "SWEEP"},
     "--x K: not a swept input of s.csv (swept: phase)", {}),
    ("plot-z", ["sweep-plot", "s.csv", "--x", "phase", "--z", "speed", "--out", "f.png"], {"s.csv": "SWEEP"},
     "--z speed: choose an output of s.csv", {}),
    ("plot-suffix", ["sweep-plot", "s.csv", "--x", "phase", "--out", "f.xyz"], {"s.csv": "SWEEP"},
     "give a name ending in .png or .pdf", {}),
    ("plot-where", ["sweep-plot", "s.csv", "--x", "phase", "--where", "eps=x", "--out", "f.png"],
     {"s.csv": "SWEEP"}, "--where 'eps=x': expected NAME=VALUE with NAME one of the swept inputs", {}),
    # --variant passive-arm
    ("passive-Js", ["theory", "--variant", "passive-arm", "--Js", "3"], {},
     "--Js does not apply to --variant passive-arm (arm 1 is a passive spring", {}),
    ("passive-eps", ["ode", "--variant", "passive-arm", "--eps", "0.5"], {},
     "--eps does not apply to --variant passive-arm: its stroke amplitude is --d2", {}),
    ("passive-omega", ["theory", "--variant", "passive-arm", "--omega", "2"], {},
     "--omega does not apply to --variant passive-arm: give --H at the frequency", {}),
    ("passive-d1", ["simulate", "--variant", "passive-arm", "--d1", "0.1"], {},
     "--d1 does not apply to --variant passive-arm: arm 1 is the passive spring", {}),
    ("passive-forcing", ["ode", "--variant", "passive-arm", "--forcing", "f.json"], {"f.json": GOOD_FORCING},
     "--forcing does not apply to --variant passive-arm", {}),
    ("passive-d2-big", ["theory", "--variant", "passive-arm", "--d2", "0.4"], {},
     "d2=0.4: arm 2 would shrink to 0.1 <= 2 alpha = 0.2", {}),
    ("passive-H-zero", ["ode", "--variant", "passive-arm", "--H", "0"], {}, "H=0.0 must be > 0", {}),
    ("passive-damping", ["ode", "--variant", "passive-arm", "--damping", "-1"], {},
     "damping=-1.0 must be >= 0", {}),
    ("passive-solver", ["ode", "--variant", "passive-arm", "--solver", "colocation"], {},
     "argument --solver: invalid choice: 'colocation' (choose from 'collocation', 'shooting')", {}),
    ("passive-layout-line-wall", ["simulate", "--variant", "passive-arm", "--layout", "line",
                                  "--mobility", "rpy-wall"], {},
     "--mobility rpy-wall: the passive-arm swimmer is a free-space model", {}),
    ("passive-render-K", ["render", "--variant", "passive-arm", "--K", "1", "--out", "x.png"], {},
     "--K does not apply to --variant passive-arm", {}),
    ("passive-optimize", ["optimize", "--variant", "passive-arm"], {}, "invalid choice: 'passive-arm'", {}),
    ("damping-muscle", ["ode", "--eps", "0.3", "--damping", "1"], {},
     "--damping applies to --variant passive-arm only", {}),
    ("d2-muscle", ["theory", "--d2", "0.1"], {}, "--d2 applies to --variant prescribed or passive-arm only", {}),
    ("prescribed-damping", ["simulate", "--variant", "prescribed", "--damping", "1"], {},
     "--damping does not apply to the prescribed swimmer", {}),
    # --swimmer: the file
    ("swimmer-unknown", ["ode", SW, "nosuch"], {}, "swimmer 'nosuch': no such file and no such example "
     f"(examples: {', '.join(sorted(example_names()))})", {}),
    ("swimmer-folder", ["ode", SW, "d"], {"d": None}, "swimmer 'd': no such file", {}),
    ("swimmer-not-json", ["ode", SW, "s.json"], {"s.json": '{"spheres": ['},
     "swimmer file s.json, line 1 column 14: not valid JSON", {}),
    ("swimmer-unknown-key", ["ode", SW, "s.json"], {"s.json": _swimmer_file(_set(["colour"], "red"))},
     "swimmer file s.json: colour: unknown key (allowed here: description, mobility, spheres, arms, bends)", {}),
    ("swimmer-missing-key", ["simulate", SW, "s.json"], {"s.json": _swimmer_file(_drop(["arms", 2, "rest"]))},
     "swimmer file s.json: arms[2].rest: missing", {}),
    ("swimmer-bad-number", ["ode", SW, "s.json"],
     {"s.json": _swimmer_file(_set(["arms", 2, "stiffness"], "x"))},
     'swimmer file s.json: arms[2].stiffness: must be a finite number >= 0, got "x"', {}),
    ("swimmer-bad-kind", ["render", SW, "s.json", "--out", "x.png"],
     {"s.json": _swimmer_file(_set(["arms", 2, "kind"], "sprung"))},
     'arms[2].kind: choose one of prescribed, spring, muscle, got "sprung"', {}),
    ("swimmer-bad-index", ["ode", SW, "s.json"], {"s.json": _swimmer_file(_set(["arms", 2, "spheres"], [1, 3]))},
     "arms[2].spheres: sphere index 3 out of range (the swimmer has 3 spheres", {}),
    ("swimmer-overlap", ["sweep", SW, "s.json", "--param", STIFF, "--out", "s.csv"],
     {"s.json": _swimmer_file(_set(["spheres", 2, "position"], [0.05, 0.0, 0.0]))},
     "spheres[2].position: overlaps spheres[0] at t* = 0", {}),
    ("swimmer-stroke-off-positions", ["ode", SW, "s.json"],
     {"s.json": _swimmer_file(_set(["arms", 0, "rest"], 0.5))},
     "arms[0]: spheres 0 and 1 are 0.6 apart at t* = 0, but the arm's length there is", {}),
    ("swimmer-mobility", ["ode", SW, "s.json"], {"s.json": _swimmer_file(_set(["mobility"], "osen"))},
     'mobility: choose one of oseen, rpy, stokes, rpy-wall, oseen-wall, got "osen"', {}),
    ("swimmer-no-eps", ["ode", SW, "table1"], {},
     "swimmer 'table1' has muscle arms (arms[0], arms[1]): give --eps", {}),
    ("swimmer-simulate-no-eps", ["simulate", SW, "table2"], {},
     "swimmer 'table2' has muscle arms (arms[1]): give --eps", {}),
    ("swimmer-eps-without-muscle", ["ode", SW, "triangle", "--eps", "0.5"], {},
     "--eps does not apply to swimmer 'triangle': it has no muscle arm", {}),
    ("swimmer-and-variant", ["simulate", SW, "triangle", "--variant", "two-muscle"], {},
     "give either --swimmer or --variant, not both", {}),
    ("swimmer-Js", ["ode", SW, "triangle", "--Js", "3"], {}, "--Js does not apply to --swimmer", {}),
    ("swimmer-omega", ["ode", SW, "triangle", "--omega", "2"], {}, "--omega does not apply to --swimmer", {}),
    ("swimmer-a1", ["render", SW, "triangle", "--a1", "1", "--out", "x.png"], {},
     "--a1 does not apply to --swimmer: each muscle's forcing is in the file", {}),
    ("swimmer-d2", ["simulate", SW, "triangle", "--d2", "0.1"], {},
     "--d2 does not apply to --swimmer: each prescribed arm's amplitude and phase", {}),
    ("swimmer-bend-index", ["ode", SW, "s.json"], {"s.json": _swimmer_file(_set(["bends"], [{"spheres": [0, 1, 7], "stiffness": 1.0}]))},
     "swimmer file s.json: bends[0].spheres: a sphere index out of range", {}),
    ("swimmer-layout-line", ["simulate", SW, "triangle", "--layout", "line"], {},
     "layout='line' does not hold for this swimmer", {}),
    ("swimmer-ce-fraction", ["simulate", SW, "triangle", "--ce-fraction", "0.5"], {},
     "--ce-fraction does not apply: this swimmer has no muscle arm", {}),
    ("swimmer-solver", ["sweep", "--route", "mujoco", SW, "triangle", "--solver", "shooting",
                        "--param", "spheres[0].radius=0.04:0.05:2", "--out", "s.csv"], {},
     "--solver applies to --route ode only", {}),
    ("swimmer-out-suffix", ["simulate", SW, "triangle", "--out", "t.txt"], {}, "give a name ending in .npz", {}),
    ("swimmer-panel-one-arm", ["render", SW, "one.json", "--panel", "--out", "x.png"], {"one.json": ONE_ARM},
     "--panel draws the loop of the lengths of arms[0] and arms[1]: this swimmer has one arm", {}),
    ("swimmer-view-python", ["view", SW, "triangle", "--python", "--save-xml", "m.xml"], {},
     "--python does not apply to view", {}),
    # sweep --variant passive-arm, sweep --swimmer
    ("sweep-passive-eps-param", ["sweep", "--variant", "passive-arm", "--param", "eps=0.1:0.2:2", "--out", "s.csv"],
     {}, "cannot sweep 'eps' for the passive-arm swimmer (its stroke amplitude is d2)", {}),
    ("sweep-passive-eps", ["sweep", "--variant", "passive-arm", "--eps", "0.5", "--param", "H=1:2:2",
                           "--out", "s.csv"], {}, "--eps does not apply to --variant passive-arm", {}),
    ("sweep-passive-both-fixed", ["sweep", "--variant", "passive-arm", "--H", "2", "--param", "H=1:2:2",
                                  "--out", "s.csv"], {}, "H is both fixed (--H) and swept", {}),
    ("sweep-passive-d2", ["sweep", "--variant", "passive-arm", "--d2", "0.5", "--param", "H=1:2:2",
                          "--out", "s.csv"], {}, "d2=0.5: arm 2 would shrink", {}),
    ("sweep-swimmer-theory", ["sweep", SW, "triangle", "--route", "theory", "--param", STIFF, "--out", "s.csv"],
     {}, "--route theory is the leading order of the paper's swimmers and the passive arm", {}),
    ("sweep-swimmer-field", ["sweep", SW, "triangle", "--param", "arms[2].stifness=1:2:2", "--out", "s.csv"],
     {}, "arms[2].stifness: not a numeric field of arms[2], a spring arm (its fields to sweep: rest, "
         "stiffness, damping)", {}),
    ("sweep-swimmer-syntax", ["sweep", SW, "triangle", "--param", "arm[2].stiffness=1:2:2", "--out", "s.csv"],
     {}, "'arm[2].stiffness' is not a field of a swimmer file: write spheres[I].FIELD or arms[K].FIELD", {}),
    ("sweep-swimmer-stroke", ["sweep", SW, "triangle", "--param", "arms[0].amplitude=0.01:0.05:3",
                              "--out", "s.csv"], {},
     "arms[0].amplitude: a prescribed arm's rest, amplitude and phase fix its length at t* = 0", {}),
    ("sweep-swimmer-index", ["sweep", SW, "triangle", "--param", "spheres[3].radius=0.01:0.05:3",
                             "--out", "s.csv"], {}, "spheres[3].radius: the swimmer has 3 spheres (indices 0 to 2)", {}),
    ("sweep-swimmer-harmonic-index", ["sweep", SW, "table1", "--eps", "0.5", "--param",
                                      "arms[0].forcing[0][0]=1:2:2", "--out", "s.csv"], {},
     "[h][0] is the index j", {}),
    ("sweep-swimmer-eps", ["sweep", SW, "triangle", "--param", "eps=0.1:0.5:2", "--out", "s.csv"], {},
     "cannot sweep 'eps': this swimmer file has no muscle arm", {}),
    ("sweep-swimmer-no-eps", ["sweep", SW, "table1", "--param", "arms[0].K=1:3:2", "--out", "s.csv"], {},
     "swimmer 'table1' has muscle arms (arms[0], arms[1]): give --eps", {}),
    ("sweep-swimmer-and-variant", ["sweep", SW, "triangle", "--variant", "passive-arm", "--param", STIFF,
                                   "--out", "s.csv"], {}, "give either --swimmer or --variant", {}),
    ("sweep-swimmer-H", ["sweep", SW, "triangle", "--H", "2", "--param", STIFF, "--out", "s.csv"], {},
     "--H does not apply to --swimmer", {}),
    # crosscheck
    ("crosscheck-eps-zero", ["crosscheck", "--quick", "--eps", "0"], {}, "eps=0 is no active tension", {}),
    ("crosscheck-out-file", ["crosscheck", "--quick", "--out", "f"], {"f": "x"},
     "f is a file, not a folder: give a folder name", {}),
    ("crosscheck-out-below-a-file", ["crosscheck", "--quick", "--out", "f/report"], {"f": "x"},
     "f is a file, not a folder, so nothing can be written below it", {}),
    ("crosscheck-variant", ["crosscheck", "--variant", "all"], {}, "invalid choice: 'all'", {}),
]


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    """A small theory sweep over phase, to resume, damage and plot."""
    from mjswim.studies.sweep import Sweep, parse_axis, run_sweep

    path = tmp_path_factory.mktemp("sweep") / "s.csv"
    run_sweep(Sweep("theory", "two-muscle"), [parse_axis("phase=0:1:2")], path, workers=1)
    return path.read_text()


def _listing(folder: Path) -> dict:
    return {str(p.relative_to(folder)): (None if p.is_dir() else p.read_bytes())
            for p in sorted(folder.rglob("*"))}


# One Python process imports the package once and forks a child per case, which runs the
# installed script's entry point (mjswim.cli:main) on the case's argv, cwd and environment with
# its stdout and stderr in files: the start-up (numpy, the parsers) is paid once, not 80 times.
# test_the_driver_matches_the_installed_script runs some cases through the script itself too.
DRIVER = r"""
import json, os, sys, traceback
import mjswim.cli, mjswim.forcing, mjswim.studies.sweep   # numpy and the parsers' imports, once

cases, outdir = json.load(sys.stdin), sys.argv[1]
running, done = {}, {}

def start(k, case):
    pid = os.fork()
    if pid:
        running[pid] = k
        return
    code = 1
    try:
        os.chdir(case["cwd"])
        os.environ.update(case["env"])
        for fd, name in ((1, "out"), (2, "err")):
            f = os.open(os.path.join(outdir, f"{k}.{name}"), os.O_WRONLY | os.O_CREAT, 0o600)
            os.dup2(f, fd)
        sys.argv = ["mjswim", *case["argv"]]
        code = mjswim.cli.main(case["argv"])
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else 1
    except BaseException:
        traceback.print_exc()
    finally:
        sys.stdout.flush(); sys.stderr.flush()
        os._exit(code)

queue = list(enumerate(cases))
while queue or running:
    while queue and len(running) < 4:
        start(*queue.pop(0))
    pid, status = os.wait()
    done[running.pop(pid)] = os.waitstatus_to_exitcode(status)
json.dump(done, sys.stdout)
"""


def _run_cases(cases, folders, stdio):
    payload = [{"argv": argv, "cwd": str(folders[name]), "env": env}
               for name, argv, _, _, env in cases]
    r = subprocess.run([sys.executable, "-c", DRIVER, str(stdio)], input=json.dumps(payload),
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    codes = json.loads(r.stdout)
    return {name: (codes[str(k)], (stdio / f"{k}.out").read_text(), (stdio / f"{k}.err").read_text())
            for k, (name, *_) in enumerate(cases)}


def _prepare(case, root: Path, sweep_file: str) -> Path:
    name, _, given, _, _ = case
    corrupt = sweep_file.replace('"format": "mjswim-sweep", ', '"format": "mjswim-sweep" ')
    folder = root / name
    folder.mkdir()
    for fname, text in given.items():
        if text is None:
            (folder / fname).mkdir()
        else:
            (folder / fname).write_text({"SWEEP": sweep_file, "CORRUPT": corrupt}.get(text, text))
    return folder


@pytest.fixture(scope="module")
def results(tmp_path_factory, sweep_file):
    """{name: (exit status, stdout, stderr, folder listing before, after)} of every case."""
    root, stdio = tmp_path_factory.mktemp("cases"), tmp_path_factory.mktemp("stdio")
    folders = {c[0]: _prepare(c, root, sweep_file) for c in CASES}
    before = {name: _listing(folder) for name, folder in folders.items()}
    ran = _run_cases(CASES, folders, stdio)
    return {name: (*ran[name], before[name], _listing(folders[name])) for name in folders}


def test_the_driver_matches_the_installed_script(tmp_path, sweep_file, results):
    """A few cases through the installed script itself: the same status, stdout and stderr."""
    for case in [c for c in CASES if c[0] in ("forcing-string", "simulate-out-below-a-file",
                                               "sweep-resume-log", "unknown-option")]:
        folder = _prepare(case, tmp_path, sweep_file)
        proc = subprocess.run([SCRIPT, *case[1]], capture_output=True, text=True, timeout=120,
                              cwd=folder, env=dict(os.environ, **case[4]))
        assert (proc.returncode, proc.stdout, proc.stderr) == results[case[0]][:3]


def test_there_are_at_least_forty_cases_over_every_command():
    assert len(CASES) >= 40 and len({c[0] for c in CASES}) == len(CASES)
    commands = {c[1][0] for c in CASES if c[0] != "unknown-command"}
    assert commands >= {"theory", "ode", "optimize", "simulate", "render", "sweep", "sweep-plot",
                        "crosscheck"}


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(results, case):
    name, argv, _, expected, _ = case
    code, stdout, stderr, before, after = results[name]
    lines = stderr.splitlines()
    assert code == 2, stderr
    assert len(lines) == 1, stderr
    prefix = "mjswim: error: " if name == "unknown-command" else f"mjswim {argv[0]}: error: "
    assert lines[0].startswith(prefix), lines[0]
    assert expected in lines[0], lines[0]
    assert "Traceback" not in stderr
    assert stdout == ""
    assert after == before, "the command changed its folder"


# -- the library refuses misspelt choices where they are made ------------------------------------

@pytest.mark.parametrize("make, message", [
    (lambda: __import__("mjswim.studies.optimize").studies.optimize.theory_metrics(*_table1(), 0.7, velocity="papr"),
     "velocity='papr': choose one of paper, oseen"),
    (lambda: __import__("mjswim.studies.optimize").studies.optimize.orbit_metrics(*_table1(), 0.7, convention="fixed"),
     "convention='fixed': choose one of fixed-eps, fixed-force"),
    (lambda: __import__("mjswim.studies.optimize").studies.optimize.theory_metrics(*_table1(), 0.7, mobility="osen"),
     "mobility='osen': choose one of oseen, rpy, stokes"),
    (lambda: __import__("mjswim.studies.sweep").studies.sweep.Sweep("theory", "two-muscle", mobility="osen"),
     "mobility='osen'"),
    (lambda: __import__("mjswim.settings").settings.RunSettings(extrapolation="joined"),
     "extrapolation='joined'"),
])
def test_library_choices_are_checked_where_they_are_made(make, message):
    from mjswim.errors import ParameterError

    with pytest.raises(ParameterError, match=message.replace("(", r"\(").replace(")", r"\)")):
        make()


def _table1():
    from mjswim.forcing import table_forcing
    from mjswim.params import table1

    return table1(), table_forcing("two-muscle")


def test_every_option_keeps_its_name():
    """The parsers are built from shared parents now: no command lost a flag on the way."""
    from mjswim.cli import build_parser

    flags = {}
    for name, sub in build_parser()._subparsers._group_actions[0].choices.items():
        flags[name] = {s for a in sub._actions for s in a.option_strings}
    params = {"--variant", "--Js", "--Jp", "--K", "--H", "--alpha", "--lambda1", "--omega",
              "--a1", "--b1", "--a2", "--b2", "--forcing", "--json"}
    mujoco = {"--mobility", "--stokes-number", "--dt", "--from-rest", "--python", "--ce-fraction",
              "--d1", "--d2", "--phi1", "--phi2", "--eps", "--periods", "--out"}
    assert flags["theory"] >= params | {"--mobility"}
    assert flags["ode"] >= params | {"--mobility", "--eps"}
    assert flags["optimize"] >= params | {"--numerical", "--eps", "--convention", "--velocity",
                                         "--omega-min", "--omega-max", "--grid", "--mobility"}
    assert flags["simulate"] >= params | mujoco | {"--extrapolation", "--levels", "--integrator"}
    assert flags["render"] >= params | mujoco | {"--width", "--height", "--fps", "--frames-per-period",
                                                "--duration", "--panel", "--distance",
                                                "--fixed-camera", "--no-text", "--no-progress"}
    assert flags["sweep"] >= params | {"--route", "--eps", "--mobility", "--param", "--log",
                                      "--workers", "--scheduler", "--out", "--retry-errors",
                                      "--quiet", "--periods", "--stokes-number", "--extrapolation"}
    assert flags["sweep-plot"] >= {"--x", "--y", "--z", "--where", "--out"}
    assert flags["crosscheck"] >= {"--quick", "--out", "--variant", "--eps"}
    # The passive arm and swimmer files (this round's options).
    passive = {"--H", "--lambda1", "--alpha", "--d2", "--phi2", "--damping"}
    for command in ("theory", "ode", "simulate", "render", "sweep", "view"):
        assert flags[command] >= passive, command
    for command in ("ode", "simulate", "render", "sweep", "view"):
        assert "--swimmer" in flags[command], command
    assert "--swimmer" not in flags["theory"] and "--damping" not in flags["optimize"]
    json.dumps(sorted(flags))    # (the names themselves are plain strings)


@pytest.mark.parametrize("arm1, message", [
    (5, r"arm1 must be a list of harmonics \[j, a_j, b_j\], got 5"),
    ("1, 1, 0", "arm1 must be a list of harmonics"),
    ([(1, "0.5", 0.0)], r"arm1\[0\]: a_1 \(the sin\(1 t\*\) coefficient\) must be a number, got '0.5'"),
    ([(1, True, 0.0)], "must be a number, got True"),
    ([(2.0, 1.0, 0.0), (2, 0.0, 1.0)], r"arm1\[1\]: harmonic j=2 is given twice"),
])
def test_forcing_checks_every_field_in_python_too(arm1, message):
    from mjswim.errors import ParameterError
    from mjswim.forcing import Forcing

    with pytest.raises(ParameterError, match=message):
        Forcing(arm1=arm1)
    # numpy numbers are numbers: a sweep builds its forcing from them
    import numpy as np
    assert Forcing(arm1=[(np.int64(1), np.float64(0.5), 0)]).arm1 == ((1, 0.5, 0.0),)
