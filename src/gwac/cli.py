"""The ``gwac`` command line.

Every command that takes a scenario takes a file (``.yaml``, ``.yml``, ``.json``) or the name
of a built-in scenario (``gwac scenarios`` lists them). Bad input prints one line naming the
file, the field and the problem, and exits with status 2; an unreachable goal or a blocked run
is a status, reported in plain words with exit status 3.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import re
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ._version import __version__
from .errors import GwacError, OptionError, ScenarioError

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_NO_RESULT = 3
EXIT_FAILED = 1
#: the output pipe was closed by its reader (128 + SIGPIPE, as a shell reports it)
EXIT_BROKEN_PIPE = 141


class _Fail(Exception):
    """A one-line user-facing failure with an exit status."""

    def __init__(self, message: str, status: int = EXIT_BAD_INPUT):
        super().__init__(message)
        self.status = status


# --------------------------------------------------------------------------------------
# helpers


def _load(source: str):
    from .scenario import load_scenario

    return load_scenario(source)


def _write_json(path: str, data: Any) -> None:
    Path(path).write_text(json.dumps(data, indent=1) + "\n")


def _check_out(path: str | None, suffixes: tuple[str, ...], option: str) -> None:
    """Check an output path before long work starts."""
    if path is None:
        return
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        raise _Fail(f"{path}: {option} must end in {' or '.join(suffixes)}")
    if not p.parent.exists():
        raise _Fail(f"{path}: {option}: folder {str(p.parent)!r} does not exist")
    if p.is_dir():
        raise _Fail(f"{path}: {option}: is a directory, not a file")


@contextlib.contextmanager
def _writing(path: str):
    """Turn a failure to write ``path`` into one line (exit 2) instead of a traceback."""
    try:
        yield
    except OSError as exc:
        raise _Fail(f"{path}: cannot write ({exc.strerror or exc})") from None


def _save(args, path: str, write) -> None:
    """Run ``write()`` (which writes ``path``), then say so."""
    with _writing(path):
        write()
    _echo(args, f"wrote {path}")


def _seed_of(args, scn=None) -> int:
    """The ``--seed`` flag (checked: a whole number >= 0), else the scenario's seed."""
    if args.seed is None:
        return scn.planner.seed
    if args.seed < 0:
        raise _Fail(f"--seed: must be >= 0 (got {args.seed})")
    return args.seed


def _progress_factory(args) -> Callable[[int, str], Any] | None:
    """A progress bar maker when stderr is a terminal and not --quiet, else None."""
    if getattr(args, "quiet", False) or not sys.stderr.isatty():
        return None
    from .progress import make_progress

    return make_progress


def _compile_notice(args) -> None:
    """Say so on stderr before a first run compiles the numeric kernels (once per install)."""
    from ._jit import cache_is_cold

    if not getattr(args, "quiet", False) and cache_is_cold():
        print("gwac: compiling numeric kernels (first run only, about a minute)",
              file=sys.stderr)


def _echo(args, text: str = "") -> None:
    if not getattr(args, "quiet", False):
        print(text)


def _ga_overrides(args, scn):
    """GAConfig from the scenario with the CLI flags applied."""
    changes: dict[str, Any] = {}
    for flag, name in (("population", "population"), ("generations", "generations"),
                       ("stall", "stall_generations")):
        value = getattr(args, flag, None)
        if value is not None:
            changes[name] = value
    for op in ("crossover", "mutation", "repair", "gene_inversion", "block_inversion"):
        value = getattr(args, op, None)
        if value is not None:
            changes[op] = {"generation": value[0], "individual": value[1]}
    if not changes:
        return scn.planner.ga
    from pydantic import ValidationError

    from .scenario import GAConfig

    data = scn.planner.ga.model_dump()
    data.update(changes)
    try:
        return GAConfig.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        field = str(err["loc"][0])
        flag = {"stall_generations": "stall"}.get(field, field).replace("_", "-")
        raise _Fail(f"--{flag}: {err['msg']}") from None


# --------------------------------------------------------------------------------------
# commands


def cmd_validate(args) -> int:
    scn = _load(args.file)
    polys = scn.enlarged_obstacles()
    n_vert = sum(len(p) for p in polys)
    name = f" {scn.name!r}" if scn.name else ""
    x0, y0, x1, y1 = scn.world
    n_static, n_moving = len(scn.static_obstacles), len(scn.dynamic_obstacles)
    print(
        f"OK: {args.file}: scenario{name}, world {x1 - x0:g} x {y1 - y0:g} m, "
        f"{n_static} static obstacle{'' if n_static == 1 else 's'} ({n_vert} enlarged "
        f"vertices, {scn.enlarge} margin {scn.margin:g}), {n_moving} moving "
        f"obstacle{'' if n_moving == 1 else 's'}"
    )
    return EXIT_OK


def cmd_schema(args) -> int:
    from .scenario import scenario_json_schema

    print(json.dumps(scenario_json_schema(), indent=1))
    return EXIT_OK


def cmd_scenarios(args) -> int:
    from .scenario import builtin_names, load_scenario

    for name in builtin_names():
        scn = load_scenario(name)
        print(f"{name:8s} {len(scn.static_obstacles):3d} static, "
              f"{len(scn.dynamic_obstacles):2d} moving  {scn.name or ''}")
    return EXIT_OK


def cmd_graph(args) -> int:
    scn = _load(args.file)
    _check_out(args.out, (".json",), "--out")
    from .planning.visibility import build_visibility

    graph = build_visibility(scn)
    feasible = int(graph.feasible.sum() // 2)
    _echo(args, f"{args.file}: {graph.n_vertices} vertices + start + goal, "
                f"{feasible} feasible segments")
    if args.out:
        _save(args, args.out, lambda: _write_json(args.out, graph.to_dict()))
    else:
        print(json.dumps(graph.to_dict()))
    return EXIT_OK


def _stop_note(extra: dict) -> str:
    """``, stopped by the time limit of S s`` or ``, stall stop`` (empty when the GA ran all
    its generations)."""
    stopped = extra.get("stopped")
    if stopped == "budget":
        return f", stopped by the time limit of {extra.get('time_budget_s'):g} s"
    return ", stall stop" if stopped == "stall" else ""


def _plan_summary(scn, n_vertices, result, exact) -> list[str]:
    """Table III-like lines: search space, best chromosome, length, time, optimum, ratio."""
    ga = result.method == "ga"
    rows = [
        ("The search space (number of vertices)", f"{n_vertices}"),
        ("Number of dynamic obstacles", f"{len(scn.dynamic_obstacles)}"),
        ("Number of static obstacles", f"{len(scn.static_obstacles)}"),
        ("Method", result.method + (f" (seed {result.extra['seed']})"
                                    if "seed" in result.extra else "")),
        ("Status", result.status.value),
    ]
    chrom = "[" + " ".join(str(v) for v in result.vertices) + "]"
    if ga:
        rows.append(("GA best chromosome" if result.ok else "GA best (infeasible) chromosome",
                     chrom))
        rows.append(("Path length given by the genetic planner (m)",
                     f"{result.length:.4f}" if result.ok else "-"))
        rows.append(("Computation time of genetic planner (s)", f"{result.compute_time_s:.6f}"))
        first = result.extra.get("first_feasible_generation")
        rows.append(("First feasible / best generation",
                     f"{'-' if first is None else first} / {result.extra.get('best_generation')}"
                     f" (of {result.extra.get('generations_run')}"
                     + _stop_note(result.extra) + ")"))
    else:
        rows.append(("Path (nodes)", chrom))
        rows.append(("Path length (m)", f"{result.length:.4f}" if result.ok else "-"))
        rows.append(("Computation time (s)", f"{result.compute_time_s:.6f}"))
    if exact is not result:
        ratio = result.ratio_to(exact)
        rows.append(("Exact optimum (m)",
                     (f"{exact.length:.4f} [" + " ".join(str(v) for v in exact.vertices) + "]")
                     if exact.ok else "no path"))
        rows.append(("Ratio to optimum", f"{ratio:.6f}" if not math.isnan(ratio) else "-"))
    width = max(len(r[0]) for r in rows)
    return [f"{k:<{width}}  {v}" for k, v in rows]


def _bad_end(problem) -> str | None:
    """Why the start or the goal of ``problem`` is not a usable node, or None."""
    from .geometry.polygons import inside_world, obstacles_containing

    for name, p in (("start", problem.start), ("goal", problem.goal)):
        where = f"the {name} ({p[0]:g}, {p[1]:g})"
        if not inside_world(p, problem.world, problem.tol):
            return f"{where} is outside the world"
        inside = obstacles_containing(p, problem.polygons, problem.tol)
        if inside:
            return f"{where} is inside enlarged static obstacle {inside[0]}"
    return None


def _write_query_csv(path: str, rows: list[dict]) -> None:
    import csv

    from .planning.queries import CSV_COLUMNS

    cols = list(CSV_COLUMNS) + (["optimal_octile", "ratio"] if rows and "ratio" in rows[0]
                                else [])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            flat = {"sx": r["start"][0], "sy": r["start"][1], "gx": r["goal"][0],
                    "gy": r["goal"][1], **r}
            w.writerow(["" if flat[c] is None else flat[c] for c in cols])


def _plan_queries(args, scn) -> int:
    """``gwac plan SCENE --queries FILE --out RESULTS``: every query on one prepared scene."""
    for flag, value in (("--start", args.start), ("--goal", args.goal), ("--plot", args.plot),
                        ("--convergence", args.convergence), ("--time-limit", args.time_limit)):
        if value is not None:
            raise _Fail(f"{flag}: not with --queries (each query has its own start and goal)")
    if args.method == "ga":
        raise _Fail("--queries plans with the exact planner only (not --method ga)")
    if args.out is None:
        raise _Fail("--queries needs --out RESULTS.json or RESULTS.csv")
    _check_out(args.out, (".json", ".csv"), "--out")
    import statistics

    from .planning.queries import QueryPlanner, query_rows, read_queries

    queries = read_queries(args.queries, scn.world)
    _compile_notice(args)
    mode = {"on": True, "off": False}.get(args.graph, "auto")
    try:
        planner = QueryPlanner(scn, graph=mode, n_queries=len(queries))
    except OptionError as exc:  # --graph on above GRAPH_MAX_KEPT usable convex vertices
        raise _Fail(f"--graph on: {exc}") from None
    maker = _progress_factory(args)
    bar = maker(len(queries), "queries") if maker is not None else None
    try:
        results = planner.plan_many(
            queries, progress=None if bar is None else (lambda done: bar.update(done)))
    finally:
        if bar is not None:
            bar.close()
    rows = query_rows(queries, results)
    if args.out.lower().endswith(".csv"):
        _save(args, args.out, lambda: _write_query_csv(args.out, rows))
    else:
        _save(args, args.out, lambda: _write_json(args.out, rows))
    counts: dict[str, int] = {}
    for r in results:
        counts[r.status.value] = counts.get(r.status.value, 0) + 1
    times = [r.compute_time_s for r in results]
    _echo(args, f"{args.file}: {len(queries)} queries, {planner.n_vertices} vertices "
                f"({planner.n_kept} usable convex), prepared in {planner.prepare_time_s:.3f} s"
                + (f" with the segment graph ({planner.n_graph_edges} edges, "
                   f"{planner.graph_time_s:.3f} s"
                   + (f", built after {planner.graph_after} lazy "
                      f"{'query' if planner.graph_after == 1 else 'queries'}"
                      if planner.graph_after else "") + "); " if planner.uses_graph
                   else " without the segment graph; ")
                + ", ".join(f"{v} {k}" for k, v in counts.items())
                + f"; query time median {statistics.median(times):.4f} s, "
                  f"max {max(times):.4f} s")
    failed = len(results) - counts.get("ok", 0)
    if failed:
        print(f"{args.queries}: {failed} of {len(results)} queries found no path (see their "
              f"status in {args.out})", file=sys.stderr)
        return EXIT_NO_RESULT
    return EXIT_OK


def cmd_plan(args) -> int:
    scn = _load(args.file)
    if args.queries is not None:
        return _plan_queries(args, scn)
    scn = scn.with_robot(args.start, args.goal)
    _check_out(args.out, (".json",), "--out")
    _check_out(args.plot, (".png", ".svg", ".pdf"), "--plot")
    _check_out(args.convergence, (".png", ".svg", ".pdf"), "--convergence")
    from .planning import PlanStatus, build_visibility, plan, plan_exact

    method = args.method or scn.planner.method
    seed = _seed_of(args, scn)
    ga = _ga_overrides(args, scn)
    limit = args.time_limit
    if limit is not None:
        if not (math.isfinite(limit) and limit > 0):
            raise _Fail(f"--time-limit: must be a number of seconds > 0 (got {limit:g})")
        if method != "ga":
            raise _Fail("--time-limit: for --method ga only (the exact planner has no "
                        "time budget)")
    _compile_notice(args)
    # The exact planner needs no matrices (it prunes the graph and tests segments lazily),
    # so large scenes plan fast; the GA works on A and B. --time-limit counts the graph's
    # construction too.
    called = time.perf_counter()
    graph = build_visibility(scn) if method == "ga" else None
    progress = None
    bar = None
    maker = _progress_factory(args)
    if method == "ga" and maker is not None:
        bar = maker(ga.generations, "GA generations")

        def progress(generation, best_fitness, _bar=bar):
            _bar.update(generation, f"best fitness {best_fitness:.4f}")
    try:
        result = plan(scn, method, seed=seed, ga=ga, graph=graph, progress=progress,
                      time_budget_s=limit, budget_from=called)
    finally:
        if bar is not None:
            bar.close()
    exact = result if method == "exact" else plan_exact(graph)
    data = result.to_dict()
    if method != "exact":
        data["optimum_length"] = float(exact.length) if exact.ok else None
    for line in _plan_summary(scn, result.problem.n_vertices, result, exact):
        _echo(args, line)
    if args.out:
        _save(args, args.out, lambda: _write_json(args.out, data))
    if args.plot:
        from .plotting import plot_plan, save_figure

        _save(args, args.plot, lambda: save_figure(
            lambda ax: plot_plan(result, ax=ax, graph=graph,
                                 node_numbers=args.node_numbers), args.plot))
    if args.convergence:
        if "history" not in result.extra:
            raise _Fail("--convergence needs --method ga (the exact planner has no history)")
        from .plotting import plot_convergence, save_figure

        _save(args, args.convergence, lambda: save_figure(
            lambda ax: plot_convergence(result, ax=ax), args.convergence, figsize=(7.5, 4.5)))
    if not result.ok:
        bad_end = _bad_end(result.problem) if result.status is PlanStatus.NO_PATH else None
        if bad_end:
            print(f"{args.file}: no path: {bad_end}", file=sys.stderr)
        elif result.status is PlanStatus.NO_PATH:
            print(f"{args.file}: no collision-free path from start to goal "
                  f"(the goal is unreachable among the enlarged obstacles)", file=sys.stderr)
        else:
            when = (" within --time-limit" if result.extra.get("stopped") == "budget"
                    else "")
            print(f"{args.file}: the GA found no feasible path{when}; the best infeasible "
                  f"chromosome is reported", file=sys.stderr)
        return EXIT_NO_RESULT
    return EXIT_OK


def cmd_simulate(args) -> int:
    scn = _load(args.file)
    _check_out(args.out, (".json",), "--out")
    _check_out(args.plot, (".png", ".svg", ".pdf"), "--plot")
    _check_out(args.animate, (".gif", ".mp4"), "--animate")
    if args.animate and args.animate.lower().endswith(".mp4"):
        import shutil

        if shutil.which("ffmpeg") is None:
            raise _Fail(f"{args.animate}: --animate .mp4 needs ffmpeg on PATH; "
                        f"use a .gif instead")
    from .api import simulate
    from .online.run import summary_lines

    if args.sensing_period is not None:
        from pydantic import ValidationError

        from .scenario import DynamicConfig

        try:
            dyn = DynamicConfig.model_validate(
                {**scn.planner.dynamic.model_dump(), "sensing_period": args.sensing_period})
        except ValidationError:
            raise _Fail(f"--sensing-period: must be a finite number > 0 "
                        f"(got {args.sensing_period:g})") from None
        scn = scn.with_planner(dynamic=dyn)
    method = args.method or scn.planner.method
    seed = _seed_of(args, scn)
    ga = _ga_overrides(args, scn)
    _compile_notice(args)
    run = simulate(scn, method=method, seed=seed, ga=ga, strategy=args.strategy)
    for line in summary_lines(run):
        _echo(args, line)
    data = run.to_dict()
    if args.out:
        _save(args, args.out, lambda: _write_json(args.out, data))
    if args.plot:
        from .plotting import plot_run, save_figure

        _save(args, args.plot, lambda: save_figure(lambda ax: plot_run(run, ax=ax),
                                                   args.plot))
    if args.animate:
        from .plotting import animate_run

        _save(args, args.animate, lambda: animate_run(run, args.animate))
    if not run.reached:
        print(f"{args.file}: the robot did not reach the goal: {run.status} "
              f"({run.reason})", file=sys.stderr)
        return EXIT_NO_RESULT
    return EXIT_OK


def cmd_generate(args) -> int:
    _check_out(args.out, (".yaml", ".yml", ".json"), "--out")
    from .maps.generate import generate_scene
    from .scenario import save_scenario

    if args.obstacles is not None and args.obstacles < 1:
        raise _Fail(f"--obstacles: must be >= 1 (got {args.obstacles})")
    if args.moving is not None and args.moving < 0:
        raise _Fail(f"--moving: must be >= 0 (got {args.moving})")
    _seed_of(args)
    try:
        scn = generate_scene(args.like, n_obstacles=args.obstacles, n_moving=args.moving,
                             seed=args.seed)
    except OptionError as exc:
        raise _Fail(f"generate: {exc}") from None
    with _writing(args.out):
        save_scenario(scn, args.out)
    from .maps.generate import LIKE

    wanted = LIKE[args.like]["moving"] if args.moving is None else args.moving
    short = (f" (only {len(scn.dynamic_obstacles)} of {wanted} could be timed to cross "
             f"the path)" if len(scn.dynamic_obstacles) < wanted else "")
    _echo(args, f"wrote {args.out}: {len(scn.static_obstacles)} static, "
                f"{len(scn.dynamic_obstacles)} moving obstacles (like {args.like}, "
                f"seed {args.seed}){short}")
    return EXIT_OK


def cmd_import_map(args) -> int:
    _check_out(args.out, (".json", ".yaml", ".yml"), "--out")
    if (args.start is None) != (args.goal is None):
        raise _Fail("--start and --goal go together (give both or neither)")
    if args.margin < 0 or not math.isfinite(args.margin):
        raise _Fail(f"--margin: must be a finite number >= 0 (got {args.margin:g})")
    if args.simplify < 0 or not math.isfinite(args.simplify):
        raise _Fail(f"--simplify: must be a finite number >= 0 (got {args.simplify:g})")
    import time

    from .maps.gridmap import load_grid_map, scenario_from_grid
    from .scenario import save_scenario

    t0 = time.perf_counter()
    grid = load_grid_map(args.map, resolution=args.resolution, unknown=args.unknown)
    scn = scenario_from_grid(grid, margin=args.margin, start=args.start, goal=args.goal,
                             simplify=args.simplify)
    with _writing(args.out):
        save_scenario(scn, args.out)
    dt = time.perf_counter() - t0
    h, w = grid.blocked.shape
    n_vert = sum(len(p) for p in scn.static_obstacles)
    _echo(args, f"wrote {args.out}: {h} x {w} cells ({int(grid.blocked.sum())} blocked), "
                f"{len(scn.static_obstacles)} polygons, {n_vert} vertices, "
                f"{dt:.2f} s")
    return EXIT_OK


def cmd_import_crowd(args) -> int:
    _check_out(args.out, (".yaml", ".yml", ".json"), "--out")
    if args.template is None and (args.start is None or args.goal is None):
        raise _Fail("--start and --goal are required without --template")
    for flag, value in (("--dt", args.dt), ("--radius", args.radius), ("--speed", args.speed),
                        ("--max-speed", args.max_speed), ("--sensor-range", args.sensor_range),
                        ("--timeout", args.timeout)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise _Fail(f"{flag}: must be a finite number > 0 (got {value:g})")
    if args.margin is not None and not (math.isfinite(args.margin) and args.margin >= 0):
        raise _Fail(f"--margin: must be a finite number >= 0 (got {args.margin:g})")
    if args.frame_step is not None and args.frame_step < 1:
        raise _Fail(f"--frame-step: must be an integer >= 1 (got {args.frame_step})")
    from .maps.crowd import crowd_scenario, load_crowd
    from .scenario import save_scenario

    template = _load(args.template) if args.template is not None else None
    try:
        crowd = load_crowd(args.file, dt=args.dt, frame_step=args.frame_step)
    except OptionError as exc:  # --dt or --frame-step given for a CSV file
        raise _Fail(str(exc).replace(": dt:", ": --dt:").replace(": frame_step:",
                                                                ": --frame-step:")) from None
    try:
        win = crowd.window(args.t_from, args.t_to)
    except OptionError as exc:
        raise _Fail(f"--from/--to: {exc}") from None
    scn = crowd_scenario(win, start=args.start, goal=args.goal, radius=args.radius,
                         template=template, margin=args.margin, speed=args.speed,
                         max_speed=args.max_speed, sensor_range=args.sensor_range,
                         timeout_s=args.timeout)
    with _writing(args.out):
        save_scenario(scn, args.out)
    skipped = (f" ({len(win.skipped)} skipped: fewer than 2 samples in the window)"
               if win.skipped else "")
    clock = (f", frame step {crowd.frame_step}, {crowd.dt:g} s per step"
             if crowd.frame_step is not None else "")
    x0, y0, x1, y1 = scn.world
    n = len(win.ids)
    _echo(args, f"wrote {args.out}: {n} pedestrian{'' if n == 1 else 's'} as moving "
                f"obstacles{skipped}, "
                f"window [{win.t_from:g}, {win.t_to:g}] s{clock}, at most "
                f"{win.max_at_once()} at once, world {x1 - x0:g} x {y1 - y0:g} m")
    return EXIT_OK


def cmd_demo(args) -> int:
    from .demo import run_demo

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise _Fail(f"{args.out}: --out must be a folder (a file of that name exists)")
    _compile_notice(args)
    with _writing(args.out):
        run_demo(out, quiet=args.quiet, progress=_progress_factory(args))
    return EXIT_OK


# --------------------------------------------------------------------------------------
# parser


def _rate(text: str) -> tuple[float, float]:
    try:
        parts = [float(p) for p in text.replace("/", ",").split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected GEN,IND probabilities such as 0.7,0.6 (got {text!r})") from None
    if len(parts) != 2 or not all(0.0 <= p <= 1.0 for p in parts):
        raise argparse.ArgumentTypeError(
            f"expected two probabilities in [0, 1] such as 0.7,0.6 (got {text!r})")
    return parts[0], parts[1]


def _add_ga_flags(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("GA settings (override planner.ga of the file)")
    g.add_argument("--population", type=int, metavar="N", help="population size (default 30)")
    g.add_argument("--generations", type=int, metavar="G",
                   help="number of generations (default 100)")
    g.add_argument("--stall", type=int, metavar="G",
                   help="stop after G generations without improvement")
    for op, default in (("crossover", "0.7,0.6"), ("mutation", "0.4,0.3"),
                        ("repair", "0.85,0.8"), ("gene-inversion", "0.1,0.05"),
                        ("block-inversion", "0.05,0.5")):
        g.add_argument(f"--{op}", type=_rate, metavar="GEN,IND", dest=op.replace("-", "_"),
                       help=f"{op} probabilities per generation and per individual "
                            f"(default {default})")


#: "-0.67,4.29" and "-1e3,2" are values (a point), not options: argparse takes an argument that
#: starts with "-" for an option unless it looks like a negative number
_NEGATIVE_VALUE = re.compile(r"^-\d+$|^-\d*\.\d+$|^-[\d.eE+-]*,[-\d.eE+]*$")


def _point(text: str) -> tuple[float, float]:
    """An ``X,Y`` option value (negative coordinates work: ``--start -0.67,4.29``)."""
    parts = text.split(",")
    try:
        x, y = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected X,Y (two numbers such as -0.67,4.29), got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise argparse.ArgumentTypeError(f"expected finite numbers X,Y, got {text!r}")
    return x, y


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (and exit 2), like ours, and that
    reads ``-0.67,4.29`` as a value."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_VALUE

    def error(self, message: str):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def cmd_bench_run(args) -> int:
    from .bench.experiment import load_experiment
    from .bench.runner import run_experiment

    if args.workers is not None and args.workers < 1:
        raise _Fail(f"--workers: must be >= 1 (got {args.workers})")
    if args.workers is not None and args.scheduler is not None:
        raise _Fail("--workers and --scheduler: give one of them (the scheduler's cluster "
                    "has its own workers)")
    import sqlite3

    exp = load_experiment(args.experiment)
    try:
        summary = run_experiment(exp, args.out, workers=args.workers,
                                 scheduler=args.scheduler, resume=args.resume,
                                 log=None if args.quiet else sys.stderr,
                                 progress=_progress_factory(args))
    except sqlite3.Error as exc:  # the file went bad under us (disk full, I/O, locked)
        raise _Fail(f"{args.out}: the results database failed: {exc} (the rows committed "
                    f"so far are kept; --resume adds the rest)", status=EXIT_FAILED) from None
    _echo(args, f"wrote {args.out}: {len(summary.done) + len(summary.failed)} runs "
                f"({len(summary.failed)} failed), {len(summary.resumed)} already there, "
                f"{len(summary.skipped)} skipped")
    return EXIT_OK


def cmd_bench_schema(args) -> int:
    from .bench.experiment import experiment_json_schema

    print(json.dumps(experiment_json_schema(), indent=1))
    return EXIT_OK


def cmd_bench_report(args) -> int:
    from .bench.results import load_results
    from .plotting.bench import write_report

    res = load_results(args.results)
    if not res.rows:
        raise _Fail(f"{args.results}: holds no runs")
    if args.metric:
        unknown = [m for m in args.metric if m not in res.metrics]
        if unknown:
            raise _Fail(f"--metric: {unknown[0]!r} is not a metric of {args.results} (it has: "
                        f"{', '.join(res.metrics)})")
    index = write_report(res, args.out, metrics=args.metric)
    _echo(args, f"wrote {index} ({len(res.rows)} runs, {len(res.planners)} planners and "
                f"strategies; figures and CSV beside it)")
    return EXIT_OK


def cmd_bench_export(args) -> int:
    from .bench.export import export_ompl

    files = export_ompl(args.results, args.out, cost=args.cost)
    if not files:
        raise _Fail(f"{args.results}: holds no experiments")
    _echo(args, f"wrote {len(files)} database{'s' if len(files) > 1 else ''} to {args.out} "
                f"(one per scene, OMPL's status numbers, best_cost from {args.cost})")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``gwac`` (exposed for documentation and tests)."""
    parser = _Parser(
        prog="gwac",
        description="Mobile-robot path planning among static and moving polygon obstacles "
                    "(the GWAC planner: GA + Dijkstra off-line, wait/accelerate/maneuver "
                    "on-line).",
        epilog="Scenario arguments take a file or a built-in name (see 'gwac scenarios').",
    )
    parser.add_argument("--version", action="version", version=f"gwac {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    def add(name: str, func, help_: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_, description=help_)
        p.set_defaults(func=func)
        return p

    p = add("validate", cmd_validate, "check a scenario file and summarise it")
    p.add_argument("file", metavar="FILE", help="scenario file or built-in name")

    add("schema", cmd_schema, "print the JSON Schema of the scenario format")
    add("scenarios", cmd_scenarios, "list the built-in scenarios")

    p = add("graph", cmd_graph, "write the visibility graph and the paper's matrices A and B")
    p.add_argument("file", metavar="FILE", help="scenario file or built-in name")
    p.add_argument("--out", metavar="FILE.json", help="write the graph JSON here (else stdout)")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")

    p = add("plan", cmd_plan, "plan the global path (GA by default, or exact Dijkstra)")
    p.add_argument("file", metavar="FILE", help="scenario file or built-in name")
    p.add_argument("--method", choices=("ga", "exact"), help="planner (default: the file's)")
    p.add_argument("--seed", type=int, metavar="S", help="random seed (default: the file's)")
    p.add_argument("--out", metavar="FILE.json",
                   help="write the plan JSON here (with --queries: RESULTS.json or .csv)")
    p.add_argument("--start", type=_point, metavar="X,Y", help="plan from here instead of "
                                                              "the file's robot start")
    p.add_argument("--goal", type=_point, metavar="X,Y", help="plan to here instead of the "
                                                             "file's robot goal")
    p.add_argument("--queries", metavar="FILE",
                   help="plan every start/goal pair of FILE (CSV sx,sy,gx,gy or MovingAI "
                        ".scen) with the exact planner, prepared once; needs --out")
    p.add_argument("--graph", choices=("auto", "on", "off"), default="auto",
                   help="with --queries: also prepare the graph of free tangent segments "
                        "between convex vertices (fast queries in mazes); auto (default): up "
                        "front for 20 queries or more on at most 4000 usable convex "
                        "vertices, else once the lazy queries have cost as much as the graph")
    p.add_argument("--plot", metavar="FILE.png", help="draw the scene and the path")
    p.add_argument("--node-numbers", action="store_true", help="label nodes in --plot")
    p.add_argument("--convergence", metavar="FILE.png",
                   help="draw the GA's minimum and mean fitness per generation")
    p.add_argument("--quiet", action="store_true", help="no summary and no progress bar")
    _add_ga_flags(p)
    p.add_argument("--time-limit", type=float, metavar="S", dest="time_limit",
                   help="GA only: stop evolving after S seconds (graph build included) and "
                        "report the best path so far")

    p = add("simulate", cmd_simulate,
            "plan, then drive the robot through the moving obstacles and audit the run")
    p.add_argument("file", metavar="FILE", help="scenario file or built-in name")
    p.add_argument("--method", choices=("ga", "exact"), help="global planner")
    p.add_argument("--strategy", choices=("gwac", "vo", "gwac-steer", "orca", "wait"),
                   default="gwac",
                   help="on-line strategy: gwac (the paper's W/A C, default), vo (a "
                        "velocity-obstacle baseline), gwac-steer (W/A C, steering like vo "
                        "where it would wait or detour: for crowds), orca (RVO2 through "
                        "pyrvo: pip install gwac[peers]) or wait (stop-and-go along the path)")
    p.add_argument("--seed", type=int, metavar="S", help="random seed (default: the file's)")
    p.add_argument("--sensing-period", type=float, metavar="S",
                   help="sensing period in seconds (default 0.1)")
    p.add_argument("--out", metavar="FILE.json", help="write the run JSON here")
    p.add_argument("--plot", metavar="FILE.png", help="draw the executed run")
    p.add_argument("--animate", metavar="FILE.gif", help="animate the run (.gif, or .mp4 "
                                                         "when ffmpeg is present)")
    p.add_argument("--quiet", action="store_true", help="no summary and no progress bar")
    _add_ga_flags(p)

    p = add("generate", cmd_generate, "write a random scene like the paper's environments")
    p.add_argument("--like", choices=("env1", "env2"), default="env1",
                   help="kind of scene (default env1)")
    p.add_argument("--obstacles", type=int, metavar="N", help="number of static obstacles")
    p.add_argument("--moving", type=int, metavar="M", help="number of moving obstacles")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    p.add_argument("--out", required=True, metavar="FILE.yaml", help="scenario file to write")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")

    p = add("import-map", cmd_import_map,
            "turn an occupancy grid (MovingAI .map, ROS map_server .yaml) into a scene")
    p.add_argument("map", metavar="MAP", help="a MovingAI .map or a ROS map_server .yaml")
    p.add_argument("--out", required=True, metavar="SCENE.json",
                   help="scenario file to write (JSON for large maps)")
    p.add_argument("--margin", type=float, default=0.0, metavar="M",
                   help="robot radius plus clearance in metres (default 0)")
    p.add_argument("--resolution", type=float, metavar="R",
                   help="cell side in metres of a .map file (default 1)")
    p.add_argument("--unknown", choices=("blocked", "free"), default="blocked",
                   help="how unknown cells of a ROS map count (default blocked)")
    p.add_argument("--start", type=_point, metavar="X,Y",
                   help="robot start (default: centre of the first free cell)")
    p.add_argument("--goal", type=_point, metavar="X,Y",
                   help="robot goal (default: centre of the last free cell)")
    p.add_argument("--simplify", type=float, default=0.0, metavar="TOL",
                   help="merge boundary steps outward, moving the walls at most TOL metres "
                        "into free space (default 0: exact)")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")

    p = add("import-crowd", cmd_import_crowd,
            "turn recorded pedestrian trajectories (ETH/UCY text, CSV t,id,x,y) into a scene")
    p.add_argument("file", metavar="FILE",
                   help="ETH/UCY text file (frame id x y ...), CSV t,id,x,y, or a bundled "
                        "name (zara01)")
    p.add_argument("--out", required=True, metavar="SCENE.yaml",
                   help="scenario file to write (.yaml, .yml or .json)")
    p.add_argument("--dt", type=float, metavar="S",
                   help="seconds per frame step of a text file (default 0.4)")
    p.add_argument("--frame-step", type=int, metavar="N",
                   help="frame numbers per time step (default: the most common difference "
                        "between consecutive frame numbers)")
    p.add_argument("--from", type=float, dest="t_from", metavar="T0",
                   help="start of the time window, s on the file's clock (scene time 0; "
                        "default: the first sample)")
    p.add_argument("--to", type=float, dest="t_to", metavar="T1",
                   help="end of the time window, s (default: the last sample)")
    p.add_argument("--radius", type=float, metavar="R",
                   help="pedestrian body radius, m (default 0.25)")
    p.add_argument("--template", metavar="SCENE",
                   help="scene giving the world, static obstacles, margin and robot")
    p.add_argument("--start", type=_point, metavar="X,Y",
                   help="robot start (required without --template)")
    p.add_argument("--goal", type=_point, metavar="X,Y",
                   help="robot goal (required without --template)")
    p.add_argument("--margin", type=float, metavar="M",
                   help="robot radius plus clearance, m (default 0.3, or the template's)")
    p.add_argument("--speed", type=float, metavar="V", help="robot cruise speed, m/s "
                                                            "(default 1.0)")
    p.add_argument("--max-speed", type=float, metavar="V",
                   help="robot top speed, m/s (default 2.0)")
    p.add_argument("--sensor-range", type=float, metavar="R",
                   help="robot sensor range, m (default 6.0)")
    p.add_argument("--timeout", type=float, metavar="S",
                   help="planner.dynamic.timeout_s of the run, s (default 600)")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")

    p = add("bench", None, "benchmarks: planners and on-line strategies side by side")
    p.set_defaults(func=lambda _args, _p=p: _p.print_help())
    bench = p.add_subparsers(dest="bench_command", metavar="COMMAND")
    p = bench.add_parser("run", help="run an experiment (scenes x planners x seeds) on Dask "
                                     "into a results database in OMPL's layout",
                         description="run an experiment (scenes x planners x seeds) on Dask "
                                     "into a results database in OMPL's layout")
    p.set_defaults(func=cmd_bench_run)
    p.add_argument("experiment", metavar="EXPERIMENT.yaml", help="the experiment file")
    p.add_argument("--out", required=True, metavar="RESULTS.db",
                   help="the results database (SQLite, OMPL's benchmark layout)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes of the local Dask cluster (default: the CPU count)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing Dask scheduler (tcp://host:8786) instead of a local "
                        "cluster")
    p.add_argument("--resume", action="store_true",
                   help="skip the runs already in --out (without it a non-empty --out is "
                        "refused)")
    p.add_argument("--quiet", action="store_true",
                   help="print nothing but errors (no per-run lines on stderr, no summary)")
    p = bench.add_parser("schema", help="print the JSON Schema of the experiment file",
                         description="print the JSON Schema of the experiment file")
    p.set_defaults(func=cmd_bench_schema)
    p = bench.add_parser("report", help="figures, tables of medians, CSV and one index.html "
                                        "from a results database",
                         description="figures (box plots per metric, success bars), tables "
                                     "of medians, CSV and one self-contained index.html from "
                                     "a results database")
    p.set_defaults(func=cmd_bench_report)
    p.add_argument("results", metavar="RESULTS.db", help="the results database")
    p.add_argument("--out", required=True, metavar="DIR", help="the report's folder")
    p.add_argument("--metric", action="append", metavar="NAME",
                   help="a metric to show (repeatable; default: the usual ones the database "
                        "has)")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")

    p = bench.add_parser("export", help="one database per scene in OMPL's own conventions "
                                        "(for tools such as ompl_benchmark_plotter)",
                         description="one database per scene (experiment) of a results "
                                     "database, in OMPL's own conventions: status numbered as "
                                     "OMPL's PlannerStatus (6: exact solution), "
                                     "solution_length, best_cost in runs and progress")
    p.set_defaults(func=cmd_bench_export)
    p.add_argument("results", metavar="RESULTS.db", help="the results database")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="the folder of the databases (DIR/SCENE.db)")
    p.add_argument("--cost", default="path_length", metavar="COLUMN",
                   help="the runs column that gives best_cost (default path_length; e.g. "
                        "arrival_time for on-line strategies)")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")

    p = add("demo", cmd_demo,
            "plan and simulate the built-in Environment 1; write figures, animation, run.json")
    p.add_argument("--out", default="gwac-demo", metavar="DIR",
                   help="output folder (default gwac-demo)")
    p.add_argument("--quiet", action="store_true", help="no summary and no progress bar")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``gwac`` command line; returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a usage error (one line, exit 2)
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_OK
    try:
        return int(args.func(args) or 0)
    except ScenarioError as exc:
        print(f"gwac: error: {exc.message}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except _Fail as exc:
        print(f"gwac: error: {exc}", file=sys.stderr)
        return exc.status
    except GwacError as exc:  # e.g. an animation writer that fails
        print(f"gwac: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:  # pragma: no cover - interactive
        print("gwac: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (`gwac schema | head`): stop quietly
        import os

        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # so that the final flush cannot fail too
        return EXIT_BROKEN_PIPE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
