#!/usr/bin/env python3
"""Optimises a task's holes in shards on a Dask cluster and merges them into one library: the
library one `rivet optimize` on a single machine gives, bit for bit (each hole's random stream
depends only on the seed and the hole's index in the task).

Each worker runs `rivet.optimize_shard(task, (i, n), …)` (the task file must be readable at the
same path on the workers: a shared filesystem, or the same checkout); the libraries come back
pickled (as their JSON text) and `rivet.Library.merge` joins them.

    pip install ./python "dask[distributed]"
    python3 examples/dask_shards.py --task task.toml --shards 8 --out library.json \
        [--scheduler tcp://scheduler:8786 | --workers 2] [--configs-per-hole 100] [--omega 70]
"""

import argparse
import sys
import time

import rivet


def optimize_in_shards(client, task, shards, threads=1, **options):
    """The merged library of `shards` shards optimised on the workers of `client`."""
    futures = [client.submit(rivet.optimize_shard, task, (i, shards), threads=threads, pure=False, **options) for i in range(shards)]
    return rivet.Library.merge(client.gather(futures))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default=None, help="task file (TOML) [the embedded default]")
    parser.add_argument("--shards", type=int, required=True)
    parser.add_argument("--out", required=True, help="the merged library (JSON)")
    parser.add_argument("--scheduler", default=None, help="address of a running Dask scheduler [a LocalCluster]")
    parser.add_argument("--workers", type=int, default=2, help="workers of the LocalCluster")
    parser.add_argument("--threads", type=int, default=1, help="threads per shard")
    parser.add_argument("--configs-per-hole", type=int, default=None)
    parser.add_argument("--omega", type=float, action="append", default=None)
    args = parser.parse_args()

    from dask.distributed import Client, LocalCluster

    options = {k: v for k, v in {"configs_per_hole": args.configs_per_hole, "omega": args.omega}.items() if v is not None}
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        client = Client(LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True))
    started = time.perf_counter()
    try:
        library = optimize_in_shards(client, args.task, args.shards, threads=args.threads, **options)
    except rivet.Error as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    finally:
        client.close()
    library.save(args.out)
    print(f"{args.shards} shards on {args.scheduler or f'{args.workers} local workers'}: {len(library)} holes in {time.perf_counter() - started:.1f} s; library: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
