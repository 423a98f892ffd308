"""On-line strategies side by side on generated paper-like scenes (issue 12).

Scenes: ``gwac.maps.generate.generate_scene(like, seed=s)`` for env1 and env2, seeds
``--seeds`` (default 0-19), i.e. ``gwac generate --like env1 --seed S``. Every scene is
driven with each strategy of ``--strategies`` (default gwac,vo,orca,wait; ``orca`` is skipped,
with one line saying so, when ``pyrvo`` is not installed) along the same exact global path
(``gwac.simulate(scene, method="exact", strategy=s)``: same sensing, margin and audit).

Reported per family and strategy: runs, reached %, runs with an avoidable violation and the
number of avoidable violations (:attr:`gwac.evaluation.AuditReport.avoidable`), unavoidable
contacts, median arrival time (s) and median arrival over the ``gwac`` arrival on the same
scene (over the scenes both reached), median decision time (ms) and the wall time per run.

Usage::

    .venv/bin/python benchmarks/strategies.py [--seeds 0-19] [--families env1,env2]
        [--strategies gwac,vo,orca,wait] [--json rows.json]

Progress goes to stderr, the table to stdout.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

import numpy as np

import gwac
from gwac.maps.generate import generate_scene


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out.extend(range(int(a), int(b) + 1))
        elif part:
            out.append(int(part))
    return out


def run_one(scn, strategy: str) -> dict:
    c0 = time.perf_counter()
    run = gwac.simulate(scn, method="exact", strategy=strategy)
    wall = time.perf_counter() - c0
    a = run.audit
    return {"status": str(run.status), "reached": run.status == "reached",
            "arrival": run.arrival_time_s, "avoidable": len(a.avoidable),
            "unavoidable": len(a.unavoidable), "min_clearance": a.min_clearance,
            "decision_ms": float(np.median(run.decision_times_s)) * 1e3
            if run.decision_times_s else 0.0, "wall_s": wall}


def _median(xs):
    return statistics.median(xs) if xs else float("nan")


def table(rows: list[dict], strategies: list[str], families: list[str]) -> list[str]:
    head = (f"{'family':7} {'strategy':9} {'runs':>4} {'reached%':>8} {'avoid runs':>10} "
            f"{'avoid viol':>10} {'unavoid':>7} {'med arrival s':>13} {'med vs gwac':>11} "
            f"{'dec ms':>7} {'wall s':>7}")
    out = [head, "-" * len(head)]
    for fam in families + ["all"]:
        fr = [r for r in rows if fam == "all" or r["family"] == fam]
        gw = {(r["family"], r["seed"]): r for r in fr if r["strategy"] == "gwac"}
        for s in strategies:
            sr = [r for r in fr if r["strategy"] == s]
            if not sr:
                continue
            reached = [r for r in sr if r["reached"]]
            ratio = [r["arrival"] / gw[(r["family"], r["seed"])]["arrival"] for r in reached
                     if (r["family"], r["seed"]) in gw and gw[(r["family"], r["seed"])]["reached"]]
            out.append(
                f"{fam:7} {s:9} {len(sr):4d} {100 * len(reached) / len(sr):8.1f} "
                f"{sum(r['avoidable'] > 0 for r in sr):10d} {sum(r['avoidable'] for r in sr):10d} "
                f"{sum(r['unavoidable'] for r in sr):7d} "
                f"{_median([r['arrival'] for r in reached]):13.2f} {_median(ratio):11.3f} "
                f"{_median([r['decision_ms'] for r in sr]):7.3f} "
                f"{_median([r['wall_s'] for r in sr]):7.2f}")
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", default="0-19", help="scene seeds, e.g. 0-19 or 0,3,5")
    p.add_argument("--families", default="env1,env2", help="comma-separated: env1,env2")
    p.add_argument("--strategies", default="gwac,vo,orca,wait",
                   help="comma-separated strategies (default gwac,vo,orca,wait)")
    p.add_argument("--json", metavar="OUT", help="write every per-run row to OUT")
    args = p.parse_args(argv)
    strategies = [s for s in args.strategies.split(",") if s]
    if "orca" in strategies:
        from gwac.online.orca import missing

        why = missing()
        if why:
            print(f"skipped orca: {why}", file=sys.stderr)
            strategies.remove("orca")
    families = [f for f in args.families.split(",") if f]
    seeds = _seeds(args.seeds)
    rows = []
    for fam in families:
        for seed in seeds:
            scn = generate_scene(fam, seed=seed)
            for s in strategies:
                r = run_one(scn, s)
                r.update(family=fam, seed=seed, strategy=s)
                rows.append(r)
                print(f"{fam} seed {seed} {s}: {r['status']} avoidable {r['avoidable']} "
                      f"arrival {r['arrival']}", file=sys.stderr)
    print(f"{len(families)} families x {len(seeds)} seeds, strategies {','.join(strategies)}")
    print("\n".join(table(rows, strategies, families)))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
