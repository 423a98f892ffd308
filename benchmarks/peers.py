"""gwac against its peers on paper-like scenes: path length over the exact optimum and
planning time, side by side in one run.

For each scene (``generate_scene(env, seed=s)``: env1 seeds 0-9 and env2 seeds 0-4 by
default) every planner runs as ``gwac bench run`` runs it: one
:func:`gwac.bench.runner.execute_run` per run (a forked child, so that each OMPL run's
seed takes effect), the row's ``time`` (planning seconds) and ``length_ratio`` (to gwac's
exact optimum) collected. OMPL's planners get a budget of ``--budget`` seconds
(``params: {budget_s: ...}``), seed 0; gwac-ga runs with seed 0. Prints a markdown table of
the medians per kind of scene, with the number of runs that gave a valid path.

Usage::

    .venv/bin/python benchmarks/peers.py [--env1 10] [--env2 5] [--budget 1.0]
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time

from gwac.bench import experiment_from_dict
from gwac.bench.adapters import skip_reason
from gwac.bench.runner import execute_run

PLANNERS = ["gwac-exact", "gwac-ga", "extremitypathfinder", "pyvisgraph", "ompl-rrtstar",
            "ompl-bitstar", "ompl-prmstar"]


def _median(values: list[float]) -> float:
    values = [v for v in values if v is not None and math.isfinite(v)]
    return statistics.median(values) if values else math.nan


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env1", type=int, default=10, help="env1 seeds 0..N-1")
    ap.add_argument("--env2", type=int, default=5, help="env2 seeds 0..N-1")
    ap.add_argument("--budget", type=float, default=1.0, help="OMPL budget, s")
    args = ap.parse_args(argv)
    runs = []
    for name in PLANNERS:
        run = {"planner": name}
        if name == "gwac-ga":
            run["seeds"] = [0]
        if name.startswith("ompl-"):
            run |= {"seeds": [0], "params": {"budget_s": args.budget}}
        runs.append(run)
    scenes = [{"generate": k, "seeds": list(range(n))}
              for k, n in (("env1", args.env1), ("env2", args.env2)) if n > 0]
    exp = experiment_from_dict({"experiment": "peers", "scenes": scenes, "runs": runs,
                                "time_limit_s": max(30.0, 5 * args.budget)})
    for cfg in exp.configs:
        why = skip_reason(cfg)
        if why is not None:
            print(why, file=sys.stderr)
    got: dict[tuple[str, str], list[dict]] = {}
    t0 = time.perf_counter()
    for run in exp.expand():
        row = execute_run(run)
        got.setdefault((run.scene.kind, run.config.name), []).append(row)
    wall = time.perf_counter() - t0
    print("| planner | scenes | valid paths | median length / optimum | worst | "
          "median time (s) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for kind in ("env1", "env2"):
        for name in PLANNERS:
            rows = got.get((kind, name), [])
            if not rows:
                continue
            ok = [r for r in rows if r.get("solved")]
            ratios = [r.get("length_ratio", math.nan) for r in ok]
            worst = max((v for v in ratios if math.isfinite(v)), default=math.nan)
            words = sorted({r["status"] for r in rows} - {"ok"})
            note = f" ({', '.join(words)})" if words else ""
            print(f"| {name} | {kind} x {len(rows)} | {len(ok)}{note} | "
                  f"{_median(ratios):.6f} | {worst:.6f} | "
                  f"{_median([r.get('time', math.nan) for r in rows]):.4g} |")
    print(f"\n{sum(len(v) for v in got.values())} runs in {wall:.0f} s "
          f"(OMPL budget {args.budget:g} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
