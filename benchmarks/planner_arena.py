"""Open a gwac results database with Planner Arena's own code (its loader and plot functions).

Planner Arena (``pip install plannerarena``, a Shiny app) reads OMPL benchmark databases. This
script does, without the browser, what its "Overall performance" tab does for each
experiment (scene): :func:`plannerarena.database.load_database`, the rows of that experiment,
and for each attribute asked for its box plot (:func:`plannerarena.performance.boxplot`) or,
for an enum attribute such as ``status``, its stacked bars
(:func:`plannerarena.performance.enums_plot`), saved as PNG. It prints what the loader found
(experiments, planners, attributes, experiment parameters).

plannerarena needs numpy >= 2 and polars, which the ``peers`` extra's extremitypathfinder
(numpy < 2) does not allow in the same environment, so run it from its own::

    python3 -m venv /tmp/arena && /tmp/arena/bin/pip install plannerarena
    /tmp/arena/bin/python benchmarks/planner_arena.py results.db --out /tmp/arena-plots

(gwac need not be installed there: the script imports only plannerarena.) The interactive
app itself (served, driven in headless chromium, screenshots) is checked by
``benchmarks/planner_arena_app.py``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("database", type=Path)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--attribute", action="append",
                    help="attributes to plot, as Planner Arena names them (default: time, "
                         "length ratio, arrival ratio, status)")
    ap.add_argument("--experiments", type=int, default=2, help="how many experiments to plot")
    args = ap.parse_args(argv)
    import polars as pl
    from plannerarena.database import load_database
    from plannerarena.performance import boxplot, enums_plot

    data = load_database(args.database)
    print(f"experiments: {len(data['problem_names'])} ({', '.join(data['problem_names'][:5])}"
          f"{', ...' if len(data['problem_names']) > 5 else ''})")
    print(f"planners: {', '.join(map(str, data['planner_configs']['planner'].to_list()))}")
    print(f"attributes: {', '.join(data['attributes'])}")
    print(f"experiment parameters: {', '.join(data['parameters'])}")
    print(f"runs: {data['runs'].height}")
    attrs = args.attribute or ["time", "length ratio", "arrival ratio", "status"]
    missing = [a for a in attrs if a not in data["attributes"]]
    if missing:
        print(f"not attributes of this database: {', '.join(missing)}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    version = data["runs"]["version"].unique().to_list()[0]
    for problem in data["problem_names"][: args.experiments]:
        df = data["runs"].filter((pl.col("experiment") == problem)
                                 & (pl.col("version") == version))
        for attr in attrs:
            enums = data["enums"].filter(pl.col("name") == attr)
            if len(enums) > 0:
                plot = enums_plot(df, enums, [])
            else:
                plot = boxplot(df.drop_nulls(attr), attr, [], "o", False)
            path = args.out / f"{problem}-{attr.replace(' ', '_')}.png"
            plot.save(path, width=6, height=4, dpi=90, verbose=False)
            print(f"wrote {path} ({df.drop_nulls(attr).height} runs with a value)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
