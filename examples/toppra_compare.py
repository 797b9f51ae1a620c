"""Times the default tour's motions with TOPP-RA (the `toppra` package) on the same paths and
limits as rivet, and prints each motion's duration ratio (rivet / TOPP-RA).

    cargo run --release --example timing_paths -- PLAN.json paths.json
    python examples/toppra_compare.py paths.json
"""

import json
import statistics
import sys
import time

import numpy as np
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint

ta.setup_logging("WARNING")


def main():
    doc = json.load(open(sys.argv[1]))
    vmax, amax = np.array(doc["velocity"]), np.array(doc["acceleration"])
    ratios, seconds = [], []
    for m in doc["motions"]:
        s, q = np.array(m["s"]), np.array(m["q"])
        path = ta.SplineInterpolator(s, q)
        pc_vel = constraint.JointVelocityConstraint(np.vstack([-vmax, vmax]).T)
        pc_acc = constraint.JointAccelerationConstraint(np.vstack([-amax, amax]).T)
        grid = np.linspace(0, s[-1], max(100, int(s[-1] * 400)) + 1)
        instance = algo.TOPPRA([pc_vel, pc_acc], path, gridpoints=grid, parametrizer="ParametrizeConstAccel")
        t0 = time.perf_counter()
        trajectory = instance.compute_trajectory(0, 0)
        seconds.append(time.perf_counter() - t0)
        if trajectory is None:
            print(f"{m['from']} → {m['to']}: TOPP-RA found no parametrisation")
            continue
        ratio = m["rivet_s"] / trajectory.duration
        ratios.append(ratio)
        print(f"{m['from']:>6} → {m['to']:<6} length {m['length']:.3f} rad: rivet {m['rivet_s']:.4f} s, TOPP-RA {trajectory.duration:.4f} s, ratio {ratio:.4f}")
    print(f"{len(ratios)} motions: ratio rivet / TOPP-RA median {statistics.median(ratios):.4f}, min {min(ratios):.4f}, max {max(ratios):.4f};"
          f" TOPP-RA {statistics.median(seconds) * 1e3:.1f} ms median per motion")


if __name__ == "__main__":
    main()
