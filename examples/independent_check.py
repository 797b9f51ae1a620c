#!/usr/bin/env python3
"""Re-checks rivet's plans against the structure with an outside tool: Pinocchio's collision
model of the URDF (coal, the raw triangle meshes and the bar's cylinder, whole) and the scene's
obstacles as coal primitives.

Every waypoint of each plan (the contact configurations, the standoff lines, the joint-space
motions) gets exact distances to every obstacle; every edge is sampled at most `--step` rad
apart in joint space and tested for collision. Fails (exit 1) on any penetration, printing
where. Pinocchio's meshes are the raw meshes, which rivet's convex hulls contain, so a plan
rivet calls valid must pass here. With `--trajectory trajectory.csv` the timed trajectory (its
blended corners and axis splines, not the plan's polyline) is checked the same way: every row,
and the straight steps between consecutive rows sampled at most `--step` rad apart. With
`--stations TASK.toml`, each part of a plan made with `[[cell.station]]` is checked from its
station's base (read from the task file), and no edge joins two parts.

    pip install pin numpy
    python3 examples/independent_check.py --urdf robots/panda_bucking_bar.urdf \
        --scene scenes/panel64.json rivet-out/plan_robotsp.json rivet-out/plan_replan.json \
        --trajectory rivet-out/trajectory.csv
"""

import argparse
import json
import sys

import coal
import numpy as np
import pinocchio as pin


def rpy_matrix(rpy):
    return pin.rpy.rpyToMatrix(*rpy)


def obstacle_placement(pose):
    position = np.array(pose.get("position", [0.0, 0.0, 0.0]), dtype=float)
    if "quaternion_wxyz" in pose:
        w, x, y, z = pose["quaternion_wxyz"]
        rotation = pin.Quaternion(w, x, y, z).normalized().matrix()
    else:
        rotation = rpy_matrix(pose.get("rpy", [0.0, 0.0, 0.0]))
    return pin.SE3(rotation, position)


def obstacle_geometry(o, scene_dir):
    shape = o["shape"]
    if shape == "box":
        return coal.Box(*o["size"])
    if shape == "cylinder":
        return coal.Cylinder(o["radius"], o["length"])
    if shape == "sphere":
        return coal.Sphere(o["radius"])
    if shape == "mesh":
        scale = np.array(o.get("scale", [1.0, 1.0, 1.0]), dtype=float)
        return coal.MeshLoader().load(f"{scene_dir}/{o['file']}", scale)
    raise SystemExit(f"{o['name']}: shape {shape!r} is not known to this check")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--urdf", required=True)
    parser.add_argument("--scene", required=True)
    parser.add_argument("--package-dir", default=None, help="folder the URDF's mesh paths are relative to [the URDF's]")
    parser.add_argument("--ignore", action="append", default=["panda_link1,floor"], help="link,obstacle pairs not checked (the root link never is)")
    parser.add_argument("--srdf", default=None, help="a MoveIt SRDF: self-collision is checked too, every pair of links on two joints but its disable_collisions pairs (Pinocchio's removeCollisionPairs)")
    parser.add_argument("--step", type=float, default=0.01, help="largest joint-space step (rad) between samples of an edge")
    parser.add_argument("--trajectory", action="append", default=[], help="a timed trajectory.csv (t, q…, …): every row and the straight steps between rows checked too")
    parser.add_argument("--stations", default=None, help="the task file (TOML) of plans made with `[[cell.station]]`: each part of a plan is checked from its station's base")
    parser.add_argument("plans", nargs="*")
    args = parser.parse_args()

    model = pin.buildModelFromUrdf(args.urdf)
    package_dir = args.package_dir or (args.urdf.rsplit("/", 1)[0] if "/" in args.urdf else ".")
    scene = json.load(open(args.scene))
    scene_dir = args.scene.rsplit("/", 1)[0] if "/" in args.scene else "."
    ignore = {tuple(p.split(",")) for p in args.ignore}

    def placed(base):
        """The robot's collision model with the scene's obstacles seen from a base in the world."""
        geom = pin.buildGeomFromUrdf(model, args.urdf, pin.GeometryType.COLLISION, package_dirs=[package_dir])
        robot_geoms = list(range(len(geom.geometryObjects)))
        # Obstacles in the robot's base frame (Pinocchio's world is the root link).
        names = []
        for o in scene["obstacles"]:
            placement = base.inverse() * obstacle_placement(o["pose"])
            obj = pin.GeometryObject(o["name"], 0, 0, placement, obstacle_geometry(o, scene_dir))
            geom.addGeometryObject(obj)
            names.append(o["name"])
        for r in robot_geoms:
            link = geom.geometryObjects[r].name.rsplit("_", 1)[0]
            if geom.geometryObjects[r].parentJoint == 0:
                continue  # the root link stands on the structure
            for k, name in enumerate(names):
                if (link, name) in ignore:
                    continue
                geom.addCollisionPair(pin.CollisionPair(r, len(robot_geoms) + k))
        if args.srdf:
            for a in robot_geoms:
                for b in robot_geoms[a + 1 :]:
                    if geom.geometryObjects[a].parentJoint != geom.geometryObjects[b].parentJoint:
                        geom.addCollisionPair(pin.CollisionPair(a, b))
            pin.removeCollisionPairs(model, geom, args.srdf)
        return geom, pin.GeometryData(geom)

    if args.stations and args.trajectory:
        raise SystemExit("--trajectory: a timed trajectory of stations is not checked here (its rows do not say where the base stands)")
    bases = {}
    if args.stations:
        import tomllib

        with open(args.stations, "rb") as f:
            for k, station in enumerate(tomllib.load(f).get("cell", {}).get("station", [])):
                bases[station.get("name", f"station {k + 1}")] = obstacle_placement(station["base"])
    geom, gdata = placed(obstacle_placement(scene.get("robot_base", {})))
    data = model.createData()
    models = {}

    failed = False
    for path in args.plans:
        plan = json.load(open(path))
        waypoints = [np.array(q, dtype=float) for q in plan["path"]]
        # Per waypoint, the collision model it is checked in; no edge joins two stations' parts
        # (the base moves between them).
        where = [(geom, gdata)] * len(waypoints)
        breaks = set()
        for part in plan.get("stations", []):
            if part["station"] not in bases:
                raise SystemExit(f"{path}: station {part['station']!r} is not in --stations {args.stations}")
            if part["station"] not in models:
                models[part["station"]] = placed(bases[part["station"]])
            first, count = part["first_waypoint"], part["waypoints"]
            where[first : first + count] = [models[part["station"]]] * count
            if first > 0:
                breaks.add(first - 1)
        worst = (np.inf, None, None)
        for i, q in enumerate(waypoints):
            g, gd = where[i]
            pin.computeDistances(model, data, g, gd, q)
            for k, result in enumerate(gd.distanceResults):
                if result.min_distance < worst[0]:
                    pair = g.collisionPairs[k]
                    worst = (result.min_distance, i, (g.geometryObjects[pair.first].name, g.geometryObjects[pair.second].name))
        samples, hits = 0, []
        for i in range(len(waypoints) - 1):
            if i in breaks:
                continue
            g, gd = where[i]
            a, b = waypoints[i], waypoints[i + 1]
            steps = max(1, int(np.ceil(np.max(np.abs(b - a)) / args.step)))
            for s in range(1, steps):
                samples += 1
                if pin.computeCollisions(model, data, g, gd, a + (b - a) * (s / steps), True):
                    hits.append((i, s / steps))
                    break
        print(f"{path}: {len(waypoints)} waypoints, smallest distance {worst[0] * 1e3:.3f} mm "
              f"(waypoint {worst[1]}, {worst[2][0]} – {worst[2][1]}); {samples} edge samples, {len(hits)} edges in collision")
        for i, t in hits[:10]:
            print(f"  edge {i}: collision {100 * t:.1f} % along")
        if worst[0] < 0 or hits:
            failed = True
    for path in args.trajectory:
        with open(path) as f:
            rows = [line.rstrip("\n").split(",") for line in f][1:]
        qs = [np.array([float(x) for x in r[1 : 1 + model.nq]]) for r in rows]
        samples, hits, worst = 0, [], (np.inf, None)
        for i, q in enumerate(qs):
            if i % 25 == 0:
                pin.computeDistances(model, data, geom, gdata, q)
                d = min(r.min_distance for r in gdata.distanceResults)
                if d < worst[0]:
                    worst = (d, i)
            if i + 1 < len(qs):
                a, b = q, qs[i + 1]
                steps = max(1, int(np.ceil(np.max(np.abs(b - a)) / args.step)))
                for s in range(steps):
                    samples += 1
                    if pin.computeCollisions(model, data, geom, gdata, a + (b - a) * (s / steps), True):
                        hits.append((i, s / steps))
                        break
        print(f"{path}: {len(qs)} rows, smallest distance {worst[0] * 1e3:.3f} mm (row {worst[1]}, every 25th row); {samples} samples, {len(hits)} steps in collision")
        for i, t in hits[:10]:
            print(f"  row {i} (t = {rows[i][0]} s, {rows[i][-3]}): collision {100 * t:.1f} % toward the next row")
        if hits:
            failed = True
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
