"""The same atlas on the local process pool and on a local Dask cluster, side by side in one run; prints JSON.

Default: the README's 56-walk atlas (v_d 8 x T_step 7, 200 steps) on 2 local
processes, then on a LocalCluster of 2 single-threaded worker processes on
127.0.0.1, alternating `--repeat` times. Reports every wall time, the best
cluster time over the best local one, the cluster's overhead per walk (its
extra wall time over the walks), the cluster's start-up apart, and whether the
rows are the same. Needs the cluster extra: pip install -e '.[cluster]'.

    python benchmarks/cluster.py [--steps 200] [--workers 2] [--repeat 1]
"""

from __future__ import annotations

import argparse
import json
import time

from biped.params import Params
from biped.sweep import parse_axis, sweep

AXES = ("v_d=0.3:1.0:8", "T_step=0.3:0.6:7")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200, help="steps per walk (default 200)")
    parser.add_argument("--workers", type=int, default=2, help="local processes and cluster workers (default 2)")
    parser.add_argument("--repeat", type=int, default=1, help="alternate local and cluster runs this often (default 1)")
    args = parser.parse_args()
    try:
        from distributed import LocalCluster
    except ImportError:
        parser.exit(2, "this benchmark needs the cluster extra: pip install -e '.[cluster]'\n")
    axes = [parse_axis(text) for text in AXES]
    walks = len(axes[0][1]) * len(axes[1][1])

    local_s, cluster_s, same = [], [], True
    start = time.perf_counter()
    with LocalCluster(
        n_workers=args.workers, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        startup_s = time.perf_counter() - start
        for _ in range(args.repeat):  # alternated, so a change in the machine's load hits both
            start = time.perf_counter()
            local = sweep(Params(), axes, args.steps, jobs=args.workers)
            local_s.append(time.perf_counter() - start)
            start = time.perf_counter()
            remote = sweep(Params(), axes, args.steps, scheduler=cluster.scheduler_address)
            cluster_s.append(time.perf_counter() - start)
            same = same and remote == local
    best_local, best_cluster = min(local_s), min(cluster_s)

    print(
        json.dumps(
            {
                "walks": walks,
                "steps_per_walk": args.steps,
                "workers": args.workers,
                "repeats": args.repeat,
                "local_pool_s": [round(t, 3) for t in local_s],
                "dask_cluster_s": [round(t, 3) for t in cluster_s],
                "dask_cluster_startup_s": round(startup_s, 3),
                "cluster_over_local_best": round(best_cluster / best_local, 3),
                "cluster_overhead_per_walk_ms_best": round(1000 * (best_cluster - best_local) / walks, 1),
                "same_rows": same,
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
