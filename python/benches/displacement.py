"""Benchmark of the Python package: `displacement` with its gradient on a batch of Panda
configurations, and the cost of one single-configuration call.

    python python/benches/displacement.py [--batch 100000] [--repeats 7]

Prints the median and the fastest of the repeats; the single call is compared with the same
Rust call made inside the extension (no Python in between), in the same process.
"""

import argparse
import statistics
import time

import numpy as np

import rivet


def timed(f, repeats):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return statistics.median(times), min(times)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--batch", type=int, default=100_000)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    robot = rivet.Robot.panda()
    model = rivet.VibrationModel(robot)
    rng = np.random.default_rng(0)
    lo, hi = robot.lower_limits, robot.upper_limits
    qs = lo + (hi - lo) * rng.random((args.batch, robot.dof))
    model.displacement(qs[:100], 70.0, gradient=True)
    median, best = timed(lambda: model.displacement(qs, 70.0, gradient=True), args.repeats)
    print(f"displacement + gradient, batch of {args.batch}: median {median:.3f} s, best {best:.3f} s ({median / args.batch * 1e6:.2f} µs per configuration)")
    median, best = timed(lambda: model.displacement(qs, 70.0), args.repeats)
    print(f"displacement alone, batch of {args.batch}: median {median:.3f} s, best {best:.3f} s")
    q = qs[0]
    calls = 20_000
    def singles():
        for _ in range(calls):
            model.displacement(q, 70.0, gradient=True)
    median, best = timed(singles, args.repeats)
    native = statistics.median(model._native_seconds_per_call(q, 70.0, calls) for _ in range(args.repeats))
    print(f"one configuration with gradient, one call from Python: median {median / calls * 1e6:.2f} µs, best {best / calls * 1e6:.2f} µs;"
          f" the same call inside the extension: {native * 1e6:.2f} µs; the bindings' cost: {(median / calls - native) * 1e6:.2f} µs")
    fk = timed(lambda: [robot.forward_kinematics(q) for _ in range(calls)], args.repeats)
    print(f"forward_kinematics, one call: median {fk[0] / calls * 1e6:.2f} µs")


if __name__ == "__main__":
    main()
