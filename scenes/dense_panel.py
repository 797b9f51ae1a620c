#!/usr/bin/env python3
"""Writes the default panel's structure (`panel64.json`: skin facets, two shelves, the rib, the
floor) with N holes instead of 64: a grid in each of its six bays (top, middle, bottom; right
and left of the rib), every hole on its facet's inner face with the facet's inward normal. For
the scale benchmarks (BENCHMARKS.md): 100, 1 000, 10 000 holes on one structure.

    python3 scenes/dense_panel.py 1000 > /tmp/panel1000.json
"""

import json
import math
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
BAYS = [("top", 0.76, 0.95), ("middle", 0.46, 0.64), ("bottom", 0.16, 0.34)]
AZ = (7.5, 62.5)  # degrees from the rib, each side


def main():
    n = int(sys.argv[1])
    scene = json.loads((HERE / "panel64.json").read_text())
    p = scene["generator_params"]
    radius, facet = p["R"], (p["az_max"] - p["az_min"]) / p["n_facets"]
    per_bay = max(1, round(n / 6))
    # rows × columns per bay with the columns' arc spacing near the rows' spacing
    height, arc = BAYS[0][2] - BAYS[0][1], math.radians(AZ[1] - AZ[0]) * radius
    rows = max(1, round(math.sqrt(per_bay * height / arc)))
    cols = max(1, math.ceil(per_bay / rows))
    holes = []
    for side, sign in (("R", -1.0), ("L", 1.0)):
        for group, z0, z1 in BAYS:
            k = 0
            for r in range(rows):
                z = z0 + (z1 - z0) * (r + 0.5) / rows
                for c in range(cols):
                    if k == per_bay:
                        break
                    az = sign * (AZ[0] + (AZ[1] - AZ[0]) * (c + 0.5) / cols)
                    centre = p["az_min"] + facet * (math.floor((az - p["az_min"]) / facet) + 0.5)
                    dist = radius / math.cos(math.radians(az - centre))
                    a, ac = math.radians(az), math.radians(centre)
                    holes.append({
                        "id": f"{side}-{group[0].upper()}{k + 1:04d}",
                        "group": group,
                        "cluster": "right" if side == "R" else "left",
                        "position": [round(dist * math.cos(a), 9), round(dist * math.sin(a), 9), round(z, 9)],
                        "normal": [round(-math.cos(ac), 12), round(-math.sin(ac), 12), 0.0],
                    })
                    k += 1
    scene["name"] = f"dense_panel_{len(holes)}"
    scene["description"] = f"The default panel's structure with {len(holes)} holes on a grid in each of its six bays (scenes/dense_panel.py)."
    scene["holes"] = holes
    scene.pop("generator_params", None)
    json.dump(scene, sys.stdout)


if __name__ == "__main__":
    main()
