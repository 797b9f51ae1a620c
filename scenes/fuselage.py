#!/usr/bin/env python3
"""Writes a fuselage section with N holes, and a task that works it from a track along its axis.

The section is the side wall of a cylinder whose axis runs along the world's y axis: an inner
skin radius of 1.5 m, over ±15° about the horizontal, nearest the track 0.60 m away (as the
default panel's skin). Inside it stand frames (rings every 0.5 m along the axis, 0.10 m deep)
and stringers (along the axis at ±3° and ±9°, 0.03 m deep). The holes lie on the skin's inner
face in rows along the axis, two rows in each bay between stringers, a hole every 25 mm between
the frames (none within 60 mm of one): 160 per frame bay. The robot stands on a track at x = 0;
the task places it at the middle of each frame bay it works (`[[cell.station]]`, one per bay).

    python3 scenes/fuselage.py 10000 /tmp/fuselage      # fuselage.json and task.toml there
    rivet optimize --task /tmp/fuselage/task.toml --out /tmp/fuselage/library.arrow

Every shape is a box (the scene format of scenes/README.md): the skin in flat facets 2° wide,
one per frame bay, each with its inner face at the skin radius at its middle (holes lie on their
facet's face, normals along the facet's inward normal); each frame in four straight pieces of
7.5°; each stringer in one piece per frame bay.
"""

import json
import math
import pathlib
import sys

RADIUS = 1.5  # m, inner skin
NEAREST = 0.60  # m from the track (x = 0) to the skin at 0°
AXIS_Z = 0.62  # m, height of the cylinder's axis
ARC = 15.0  # degrees each side of the horizontal
SKIN = 0.004  # m thick
FACET = 2.0  # degrees
FRAME_PITCH, FRAME_DEPTH, FRAME_THICK, FRAME_PIECES = 0.5, 0.10, 0.02, 4
STRINGERS, STRINGER_DEPTH, STRINGER_WIDTH = (-9.0, -3.0, 3.0, 9.0), 0.03, 0.02
ROW_OFFSET = 1.25  # degrees either side of a stringer bay's middle
HOLE_PITCH, FRAME_CLEARANCE = 0.025, 0.06
AXIS_X = NEAREST - RADIUS


def on_cylinder(phi_deg, r, y):
    """The point at angle `phi` (about the horizontal, + up) and distance `r` from the axis."""
    a = math.radians(phi_deg)
    return [AXIS_X + r * math.cos(a), y, AXIS_Z + r * math.sin(a)]


def box(name, phi_deg, r_centre, y, size):
    """A box centred at (`phi`, `r_centre`, y); its local x radial, y along the axis, z along the
    arc (a rotation about y by −phi)."""
    return {
        "name": name,
        "shape": "box",
        "size": [round(s, 9) for s in size],
        "pose": {"position": [round(c, 9) for c in on_cylinder(phi_deg, r_centre, y)], "rpy": [0.0, round(-math.radians(phi_deg), 12), 0.0]},
    }


def rows():
    """The hole rows' angles: two per stringer bay, at its middle ± ROW_OFFSET."""
    edges = (-ARC,) + STRINGERS + (ARC,)
    out = []
    for a, b in zip(edges, edges[1:]):
        mid = 0.5 * (a + b)
        out += [mid - ROW_OFFSET, mid + ROW_OFFSET]
    return out


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: fuselage.py N OUT_DIR")
    n = int(sys.argv[1])
    if n < 1:
        sys.exit("N: expected at least one hole")
    out = pathlib.Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    angles = rows()
    per_row = int(round((FRAME_PITCH - 2 * FRAME_CLEARANCE) / HOLE_PITCH)) + 1
    per_bay = per_row * len(angles)
    bays = math.ceil(n / per_bay)
    length = bays * FRAME_PITCH
    obstacles = [{"name": "floor", "shape": "box", "size": [3.0, length + 2.0, 0.05], "pose": {"position": [0.0, 0.5 * length, -0.025], "rpy": [0.0, 0.0, 0.0]}}]
    facets = int(round(2 * ARC / FACET))
    holes, stations = [], []
    for j in range(bays + 1):
        y = j * FRAME_PITCH
        piece = 2 * ARC / FRAME_PIECES
        for p in range(FRAME_PIECES):
            phi = -ARC + (p + 0.5) * piece
            chord = 2 * RADIUS * math.sin(math.radians(piece / 2)) + 0.004
            obstacles.append(box(f"frame{j:03d}_{p}", phi, RADIUS - FRAME_DEPTH / 2, y, [FRAME_DEPTH, FRAME_THICK, chord]))
    for j in range(bays):
        y0, mid = j * FRAME_PITCH, (j + 0.5) * FRAME_PITCH
        for f in range(facets):
            phi = -ARC + (f + 0.5) * FACET
            chord = 2 * RADIUS * math.sin(math.radians(FACET / 2)) + 0.0005
            obstacles.append(box(f"skin{j:03d}_{f:02d}", phi, RADIUS + SKIN / 2, mid, [SKIN, FRAME_PITCH, chord]))
        for s, phi in enumerate(STRINGERS):
            obstacles.append(box(f"stringer{j:03d}_{s}", phi, RADIUS - STRINGER_DEPTH / 2, mid, [STRINGER_DEPTH, FRAME_PITCH - FRAME_THICK, STRINGER_WIDTH]))
        ids = []
        for r, phi in enumerate(angles):
            centre = -ARC + FACET * (math.floor((phi + ARC) / FACET) + 0.5)
            dist = RADIUS / math.cos(math.radians(phi - centre))
            ac = math.radians(centre)
            ks = range(per_row) if r % 2 == 0 else reversed(range(per_row))
            for k in ks:
                if len(holes) == n:
                    break
                y = y0 + FRAME_CLEARANCE + k * HOLE_PITCH
                a = math.radians(phi)
                hid = f"B{j:03d}-R{r:02d}-{k:02d}"
                holes.append({
                    "id": hid,
                    "group": f"row{r:02d}",
                    "cluster": f"bay{j:03d}",
                    "position": [round(AXIS_X + dist * math.cos(a), 9), round(y, 9), round(AXIS_Z + dist * math.sin(a), 9)],
                    "normal": [round(-math.cos(ac), 12), 0.0, round(-math.sin(ac), 12)],
                })
                ids.append(hid)
        stations.append((f"bay {j:03d}", mid, ids))
    scene = {
        "name": f"fuselage_{len(holes)}",
        "description": f"A fuselage section's side wall, {length:.1f} m long: skin, {bays + 1} frames, {len(STRINGERS)} stringers, {len(holes)} holes in rows (scenes/fuselage.py).",
        "units": {"length": "m", "angle": "rad"},
        "robot_base": {"position": [0.0, stations[0][1], 0.0], "quaternion_wxyz": [1.0, 0.0, 0.0, 0.0]},
        "generator_params": {"radius": RADIUS, "nearest": NEAREST, "axis_z": AXIS_Z, "arc_deg": ARC, "frame_pitch": FRAME_PITCH, "stringers_deg": list(STRINGERS), "rows_deg": angles, "holes": len(holes)},
        "obstacles": obstacles,
        "holes": holes,
    }
    (out / "fuselage.json").write_text(json.dumps(scene))
    task = [
        f"# A fuselage section of {len(holes)} holes, worked from a track: one station per frame bay (scenes/fuselage.py).",
        'tip = "bar_tip"',
        'scene = "fuselage.json"',
        "",
        "[optimize]",
        "configs_per_hole = 100",
        "",
        "[vibration]",
        "omegas = [70.0]",
        "",
        "[plan]",
        'order = "tsp"',
        "",
        "[collision]",
        'ignore_pairs = [["panda_link1", "floor"]]',
        "",
    ]
    for name, y, ids in stations:
        if not ids:
            continue
        task += ["[[cell.station]]", f'name = "{name}"', f"base = {{ position = [0.0, {y!r}, 0.0] }}", "holes = [" + ", ".join(f'"{i}"' for i in ids) + "]", ""]
    (out / "task.toml").write_text("\n".join(task))
    print(f"{out / 'fuselage.json'}: {len(holes)} holes, {len(obstacles)} boxes, {len(stations)} stations; {out / 'task.toml'}")


if __name__ == "__main__":
    main()
