"""Write the swimmer files shipped in mjswim/swimmer_files/ (positions to full precision).

The paper's Table 1 and Table 2 swimmers and the Najafi-Golestanian stroke come from the
package's own constructors (tests/test_swimmers.py checks the files against them), the others
are written out here.  Run from the repository root:

    python compare/make_swimmer_files.py [--check]

``--check`` only compares and exits non-zero if a file differs.
"""

import argparse
import json
import math
import sys
from pathlib import Path

from mjswim.forcing import table_forcing
from mjswim.models.stroke import Stroke
from mjswim.params import table1, table2
from mjswim.models.passive_arm import PassiveArmParams, swimmer_spec
from mjswim.swimmers import collinear_positions, from_params, prescribed_three_sphere, swimmer_from_dict

FOLDER = Path(__file__).resolve().parents[1] / "mjswim" / "swimmer_files"


def chain4() -> dict:
    arms = [{"spheres": [0, 1], "kind": "prescribed", "rest": 0.4, "amplitude": 0.04, "phase": 0.0},
            {"spheres": [1, 2], "kind": "prescribed", "rest": 0.4, "amplitude": 0.04,
             "phase": math.pi / 2},
            {"spheres": [2, 3], "kind": "spring", "rest": 0.4, "stiffness": 0.5, "damping": 0.2}]
    lengths = [0.44, 0.4 + 0.04 * math.cos(math.pi / 2), 0.4]
    return {"description": "A linear chain of four spheres on the x axis: two prescribed arms a "
                           "quarter period apart and a damped passive spring at the head.",
            "mobility": "oseen",
            "spheres": [{"radius": 0.05, "position": p} for p in collinear_positions(lengths)],
            "arms": arms}


def triangle() -> dict:
    # Sphere 0 at the right angle; the prescribed arms run along x and y at t* = 0.
    arms = [{"spheres": [0, 1], "kind": "prescribed", "rest": 0.55, "amplitude": 0.05, "phase": 0.0},
            {"spheres": [0, 2], "kind": "prescribed", "rest": 0.4, "amplitude": 0.06,
             "phase": math.pi / 2},
            {"spheres": [1, 2], "kind": "spring", "rest": 0.72, "stiffness": 0.5, "damping": 0.0}]
    l02 = 0.4 + 0.06 * math.cos(math.pi / 2)
    return {"description": "A planar triangle of three spheres: two prescribed arms a quarter "
                           "period apart and a passive spring; it turns in its plane as it swims.",
            "mobility": "oseen",
            "spheres": [{"radius": 0.05, "position": [0.0, 0.0, 0.0]},
                        {"radius": 0.05, "position": [0.6, 0.0, 0.0]},
                        {"radius": 0.05, "position": [0.0, l02, 0.0]}],
            "arms": arms}


def tetrahedron() -> dict:
    # Sphere 0 at the corner of a right-angled tetrahedron; three prescribed arms along x, y, z
    # a third of a period apart and three passive springs between the other spheres.
    phases = (0.0, 2 * math.pi / 3, 4 * math.pi / 3)
    rests, amplitudes = (0.45, 0.42, 0.4), (0.05, 0.04, 0.04)
    arms, positions = [], [[0.0, 0.0, 0.0]]
    for axis in range(3):
        arms.append({"spheres": [0, axis + 1], "kind": "prescribed", "rest": rests[axis],
                     "amplitude": amplitudes[axis], "phase": phases[axis]})
        p = [0.0, 0.0, 0.0]
        p[axis] = rests[axis] + amplitudes[axis] * math.cos(phases[axis])
        positions.append(p)
    for (i, j), k in zip(((1, 2), (2, 3), (1, 3)), (0.5, 0.75, 1.0)):
        arms.append({"spheres": [i, j], "kind": "spring", "rest": 0.6, "stiffness": k, "damping": 0.0})
    return {"description": "A 3D four-sphere swimmer: three prescribed arms from one sphere along "
                           "three perpendicular directions, a third of a period apart, and three "
                           "passive springs of different stiffness; it translates and turns in 3D.",
            "mobility": "oseen",
            "spheres": [{"radius": 0.05, "position": p} for p in positions],
            "arms": arms}


#: The wall example's height: the centroid 6 radii above the wall z = 0, close enough that the
#: wall turns and lifts the swimmer visibly within 10 periods, far enough that no sphere reaches it.
WALL_HEIGHT = 0.3


#: Bending stiffness of the chains of the wall and two-swimmer examples (mu omega l^3 per radian).
BEND = 1.0


def najafi_golestanian_wall() -> dict:
    s = Stroke()
    data = prescribed_three_sphere(s.alpha, s.lambda1, s.d, s.phi).as_dict()
    for sphere in data["spheres"]:
        sphere["position"][2] = WALL_HEIGHT
    description = (f"The Najafi-Golestanian swimmer of --variant prescribed parallel to a "
                   f"plane no-slip wall (z = 0), {WALL_HEIGHT:g} above it (Swan & Brady's "
                   "rpy-wall), kept straight by a bend at its middle sphere: the wall tilts it "
                   "and changes its height period by period, so it has no periodic orbit; "
                   "follow it with mjswim trajectory.")
    # Above a wall the state is 3D and a chain of three can bend (no arm holds the angle at its
    # middle sphere): a bend keeps it straight, relaxing in about a quarter of a time unit.
    data = {"description": description, "mobility": "rpy-wall", "spheres": data["spheres"],
            "arms": data["arms"], "bends": [{"spheres": [0, 1, 2], "stiffness": BEND}]}
    return data


def two_swimmers() -> dict:
    # Two Najafi-Golestanian swimmers side by side, the second with its phases swapped (it swims
    # the other way), 0.3 apart across and a quarter body length ahead: no arm joins them, the
    # fluid couples them.
    s = Stroke()
    a = prescribed_three_sphere(s.alpha, s.lambda1, s.d, s.phi).as_dict()
    b = prescribed_three_sphere(s.alpha, s.lambda1, s.d, s.phi[::-1]).as_dict()
    n = len(a["spheres"])
    for sphere in b["spheres"]:
        x, y, z = sphere["position"]
        sphere["position"] = [x + 0.25, y + 0.3, z]
    for arm in b["arms"]:
        arm["spheres"] = [i + n for i in arm["spheres"]]
    return {"description": "Two Najafi-Golestanian swimmers in one file, side by side 0.3 apart, "
                           "the second swimming the other way, each kept straight by a bend: two "
                           "swimmers that only the fluid couples (no periodic orbit of one "
                           "rigid body; mjswim trajectory follows each).",
            "mobility": "oseen", "spheres": a["spheres"] + b["spheres"],
            "arms": a["arms"] + b["arms"],
            "bends": [{"spheres": [0, 1, 2], "stiffness": BEND},
                      {"spheres": [3, 4, 5], "stiffness": BEND}]}


def files() -> dict:
    s = Stroke()
    return {
        "table1": from_params(table1(), table_forcing("two-muscle"),
                              "The paper's Table 1 swimmer: two identical muscle arms (Js = 4, "
                              "Jp = 3, K = 2, alpha = 0.1, lambda1 = 1/2), forcing a~1 = 1, "
                              "a~2 = 0.25 (the paper's eps is 0.7).").as_dict(),
        "table2": from_params(table2(), table_forcing("muscle-spring"),
                              "The paper's Table 2 swimmer: a passive spring H = 5 on arm 1 and a "
                              "muscle on arm 2 (Js = 4, Jp = 3, K = 2), forcing a~ = 1 (the paper's "
                              "eps is 0.7).").as_dict(),
        "passive-arm": swimmer_spec(PassiveArmParams(),
                                    "Montino & DeSimone (2015): arm 1 a passive spring H = 5, arm 2 "
                                    "prescribed, L2 = 0.5 + 0.1 cos t* (alpha = 0.1); it swims with "
                                    "the passive arm ahead.").as_dict(),
        "najafi-golestanian": prescribed_three_sphere(
            s.alpha, s.lambda1, s.d, s.phi,
            "The Najafi-Golestanian swimmer of --variant prescribed: L_i = 0.5 + 0.05 cos(t* + "
            "phi_i), phi = (pi/2, 0), alpha = 0.05; arm 1 leads.").as_dict(),
        "chain4": chain4(),
        "triangle": triangle(),
        "tetrahedron": tetrahedron(),
        "najafi-golestanian-wall": najafi_golestanian_wall(),
        "two-swimmers": two_swimmers(),
    }


def dump(data: dict) -> str:
    """JSON with one line per sphere and per arm."""
    lines = []
    for key, value in data.items():
        if isinstance(value, list):
            items = ",\n".join(f"    {json.dumps(v)}" for v in value)
            lines.append(f'  {json.dumps(key)}: [\n{items}\n  ]')
        else:
            lines.append(f"  {json.dumps(key)}: {json.dumps(value)}")
    return "{\n" + ",\n".join(lines) + "\n}\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="compare only; exit 1 on a difference")
    args = ap.parse_args()
    FOLDER.mkdir(exist_ok=True)
    differ = []
    for name, data in files().items():
        swimmer_from_dict(data, name)              # every file must load
        text = dump(data)
        path = FOLDER / f"{name}.json"
        if args.check:
            if not path.is_file() or path.read_text() != text:
                differ.append(name)
        else:
            path.write_text(text)
            print(path)
    if differ:
        print("differ from the generator:", ", ".join(differ), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
