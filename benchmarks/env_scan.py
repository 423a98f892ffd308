"""Avoidable contacts of the on-line phase over a range of generated env1/env2 seeds.

``gwac bench run`` measures the same runs in its 10 000-run experiment
(``benchmarks/bench_scale.py``), with its database, Dask workers and memory sampling; this
script only simulates and audits, in a process pool, so that other seed ranges (held-out
seeds) and other source trees are cheap to compare:

* each run is ``gwac.simulate(generate_scene(kind, seed=s), method="exact")``, as
  ``gwac generate --like KIND --seed S`` and ``gwac simulate``;
* per run: status, avoidable and unavoidable contacts (the audit), whether it came to W/A C's
  last resort (an ``evade`` event: no safe wait, acceleration or detour), its arrival time and
  a hash of its trajectory (to compare trees run by run with ``--compare``).

Usage::

    .venv/bin/python benchmarks/env_scan.py --seeds 5000 15000 --json new.json
    PYTHONPATH=/tmp/old/src .venv/bin/python benchmarks/env_scan.py --seeds 5000 15000 \\
        --json old.json
    .venv/bin/python benchmarks/env_scan.py --compare old.json new.json
    .venv/bin/python benchmarks/env_scan.py --seeds 5000 15000 --crowd 2 --json c2.json
    .venv/bin/python benchmarks/env_scan.py --only new.json --json lr.json

``--crowd N`` runs the same scenes with ``planner.dynamic.crowd: N`` (the crowd steering
whenever N or more moving obstacles are in range); ``--only ROWS.json`` runs only the runs
that came to the last resort in an earlier scan (the others never reach W/A C's last
resort code, so a change there leaves them as they were).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time
from multiprocessing import Pool

os.environ.setdefault("NUMBA_NUM_THREADS", "1")


def _one(job: tuple[str, int, int | None]) -> tuple[str, dict]:
    import numpy as np

    import gwac
    from gwac.maps.generate import generate_scene

    kind, seed, crowd = job
    scn = generate_scene(kind, seed=seed)
    if crowd is not None:  # as `planner: {dynamic: {crowd: N}}` in the scene file
        scn = scn.with_planner(dynamic=scn.planner.dynamic.model_copy(update={"crowd": crowd}))
    run = gwac.simulate(scn, method="exact")
    traj = np.ascontiguousarray(run.trajectory)
    return f"{kind}-{seed}", {
        "status": str(run.status), "avoidable": len(run.audit.avoidable),
        "unavoidable": len(run.audit.unavoidable),
        "last_resort": any(str(e["kind"]) == "evade" for e in run.events),
        "arrival_s": float(traj[-1, 0]),
        "trajectory": hashlib.sha1(traj.tobytes()).hexdigest()[:16],
    }


def summary(rows: dict) -> str:
    """One paragraph: runs, statuses, contacts, last-resort runs, the runs with contacts."""
    status: dict[str, int] = {}
    for r in rows.values():
        status[r["status"]] = status.get(r["status"], 0) + 1
    bad = sorted((k for k, r in rows.items() if r["avoidable"]), key=_order)
    listed = " ".join(f"{k} ({rows[k]['avoidable']})" for k in bad)
    return (f"{len(rows)} runs; status {status}; avoidable contacts "
            f"{sum(r['avoidable'] for r in rows.values())} in {len(bad)} runs; unavoidable "
            f"{sum(r['unavoidable'] for r in rows.values())}; runs that came to the last "
            f"resort {sum(r['last_resort'] for r in rows.values())}\n"
            f"runs with avoidable contacts: {listed}")


def _order(key: str) -> tuple[str, int]:
    kind, seed = key.split("-")
    return kind, int(seed)


def compare(a: dict, b: dict) -> str:
    """Runs whose trajectory differs, and how their contacts changed."""
    common = sorted(set(a) & set(b), key=_order)
    diff = [k for k in common if a[k]["trajectory"] != b[k]["trajectory"]]
    lines = [f"{len(common)} runs in both; {len(diff)} trajectories differ "
             f"({sum(a[k]['last_resort'] or b[k]['last_resort'] for k in diff)} of them came "
             f"to the last resort); avoidable contacts {sum(a[k]['avoidable'] for k in common)}"
             f" -> {sum(b[k]['avoidable'] for k in common)}"]
    for k in diff:
        if a[k]["avoidable"] or b[k]["avoidable"]:
            lines.append(f"  {k}: {a[k]['avoidable']} -> {b[k]['avoidable']}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs=2, metavar=("FROM", "TO"), default=[0, 5000],
                    help="seeds FROM .. TO-1 of each of env1 and env2 (default 0 5000)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--crowd", type=int, default=None, metavar="N",
                    help="steer in a crowd of N or more in range (the scenes' "
                         "planner.dynamic.crowd; default theirs: never)")
    ap.add_argument("--only", metavar="ROWS.json",
                    help="only the runs of this --json output that came to the last resort "
                         "(instead of --seeds)")
    ap.add_argument("--json", help="write the rows here")
    ap.add_argument("--compare", nargs=2, metavar=("OLD", "NEW"),
                    help="compare two --json outputs (no runs)")
    args = ap.parse_args(argv)
    if args.compare:
        try:
            a, b = (json.load(open(p)) for p in args.compare)
        except (OSError, ValueError) as exc:
            print(f"env_scan: {exc}", file=sys.stderr)
            return 2
        print(summary(a))
        print(summary(b))
        print(compare(a, b))
        return 0
    if args.crowd is not None and args.crowd < 1:
        ap.error("--crowd: must be >= 1")
    if args.only:  # its runs that came to the last resort, whatever --seeds says
        try:
            with open(args.only) as f:
                keep = sorted((k for k, r in json.load(f).items() if r["last_resort"]),
                              key=_order)
        except (OSError, ValueError, KeyError, AttributeError, TypeError) as exc:
            print(f"env_scan: --only {args.only}: not an env_scan --json output ({exc})",
                  file=sys.stderr)
            return 2
        if not keep:
            print(f"env_scan: --only {args.only}: no run came to the last resort",
                  file=sys.stderr)
            return 2
        jobs = [(*_order(k), args.crowd) for k in keep]  # _order: (kind, seed)
    else:
        jobs = [(kind, s, args.crowd) for s in range(*args.seeds) for kind in ("env1", "env2")]
    rows: dict = {}
    t0 = time.perf_counter()
    with Pool(args.workers) as pool:
        for i, (key, row) in enumerate(pool.imap_unordered(_one, jobs, chunksize=4), 1):
            rows[key] = row
            if i % 1000 == 0 or i == len(jobs):
                print(f"[{i}/{len(jobs)} {time.perf_counter() - t0:.0f} s]", file=sys.stderr)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(dict(sorted(rows.items(), key=lambda kv: _order(kv[0]))), f)
    print(summary(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
