"""Record the outputs of the ``gwac`` CLI for one source tree, and compare two recordings.

The proof that a refactor changed nothing: record the CLI's outputs before and after, then
compare. The script talks to the CLI only (argv in, files and stdout/stderr out), so it works
on any revision whose CLI has the same commands, whatever the module layout. The CLI runs
in-process (``gwac.cli.main``), so the numba kernels are loaded once per recording.

Usage
-----
Record the source tree that ``PYTHONPATH`` selects (else the installed one)::

    .venv/bin/python benchmarks/identity.py record OUT_DIR [--seeds N]

Compare two recordings (exit status 0 when identical, 1 otherwise)::

    .venv/bin/python benchmarks/identity.py compare DIR_A DIR_B

Record another revision REV from a git worktree of it::

    git worktree add --detach /tmp/wt REV
    PYTHONPATH=/tmp/wt/src .venv/bin/python benchmarks/identity.py record /work/identity/REV
    .venv/bin/python benchmarks/identity.py compare /work/identity/REV /work/identity/OTHER

The first line printed (on stderr) is ``gwac.__file__``: check that it is the tree you meant.
numba caches its compiled kernels in ``__pycache__`` beside the sources, so the first
recording of a fresh worktree compiles them (one or two minutes more).

What is recorded
----------------
Scenes: the built-ins ``fig5``, ``env1``, ``env2`` and, for S = 0..N-1 (``--seeds``, default
25), ``gwac generate --like env1 --seed S`` and the same for env2 (so 3 + 2N scenes). The
generated scene files are part of the record (``scenes/env1-S.yaml``). For every scene
(folder ``runs/SCENE/``):

* ``plan-exact.json``, ``plan-ga.json``: ``gwac plan SCENE --method exact|ga --out ...``
  (default GA settings and seed, i.e. the scene's);
* ``run-exact.json``, ``run-ga.json``: ``gwac simulate SCENE --method exact|ga --out ...``;
* ``NAME.txt`` beside each of them: the argv, the exit status, stdout and stderr of that
  command (``generate.txt`` for a generated scene).

All GA simulations are recorded, on every scene: with the default 25 seeds a recording takes
about 25 s on a 2-core machine once the kernels are compiled, about a minute on the first
recording of a fresh worktree (numba compiles the kernels, ~35 s).

Then ``gwac demo --out demo``: ``demo.txt`` (its output), ``demo/run.json`` and the figures
``demo/scene.png``, ``convergence.png``, ``run.png``, ``run.gif``. The figures are compared
byte for byte too: matplotlib (Agg, no timestamp in the PNG metadata) and Pillow's GIF writer
give byte-identical files for the same data, across processes and across two recordings of
the same revision; their sha256 is also listed in ``_record-info.json``.

The commands run with the recording folder as the working directory and relative paths, so
the paths printed by the CLI ("wrote runs/env1/plan-ga.json") do not depend on where the
recording lives. ``_record-info.json`` (which tree ran, when, how long it took) is not
compared.

Masking
-------
Wall-clock measures are replaced by ``"<t>"`` when recording, so that a recording is directly
diffable: the JSON keys ``compute_time_s`` (plan files, and the ``plan`` of run files),
``wall_time_s`` / ``decision_times_s`` and any key ending in ``wall_time_s`` (not written by
the CLI at the time of writing, masked should they appear); in the text output, every number
on a line that mentions "Computation time" and phrases like "(in 3.7 s)" (the demo's total);
the CLI's "gwac: compiling numeric kernels" line (a cold cache) is dropped.
Simulated times (``arrival_time_s``, ``total_wait_s``, event times ``t``...) are kept. Any
other JSON key ending in ``_time_s``/``_times_s`` that is neither masked nor known to be
simulated time is reported on stderr while recording, so a new timing field is noticed.

Comparing
---------
``compare`` walks both folders and reports every file that differs (JSON files: the first
differing JSON paths with both values; text: the first differing lines; other files: the
sha256), and the files present on one side only. For run files that differ it also prints
the status, the number of events and the arrival time on both sides. The last line is
``N files compared, K differ``; the exit status is 0 when nothing differs, else 1.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import hashlib
import io
import json
import math
import os
import re
import sys
import time
import traceback
from pathlib import Path
from typing import Any

MASK = "<t>"
#: JSON keys holding wall-clock measures.
TIMING_KEYS = frozenset({"compute_time_s", "wall_time_s", "decision_times_s"})
#: JSON keys ending in ``_time_s`` that hold simulated time (kept).
SIMULATED_TIME_KEYS = frozenset({"arrival_time_s"})
INFO_FILE = "_record-info.json"
BUILTINS = ("fig5", "env1", "env2")
KINDS = ("env1", "env2")
FIGURES = ("scene.png", "convergence.png", "run.png", "run.gif")

_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_IN_SECONDS = re.compile(r"\bin [-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)? ?s\b")

_unknown_time_keys: set[str] = set()


# --------------------------------------------------------------------------------------
# masking


def is_timing_key(key: str) -> bool:
    """True for a JSON key that holds a wall-clock measure."""
    return key in TIMING_KEYS or key.endswith("wall_time_s")


def mask_json(data: Any) -> Any:
    """``data`` with every wall-clock value replaced by ``MASK``."""
    if isinstance(data, dict):
        out = {}
        for key, value in data.items():
            if is_timing_key(key):
                out[key] = MASK
                continue
            if (key.endswith(("_time_s", "_times_s")) and key not in SIMULATED_TIME_KEYS):
                _unknown_time_keys.add(key)
            out[key] = mask_json(value)
        return out
    if isinstance(data, list):
        return [mask_json(v) for v in data]
    return data


def mask_text(text: str) -> str:
    """``text`` with computation times replaced by ``MASK``, and without the CLI's notice
    that a cold cache makes it compile (it depends on the machine's cache, not the code)."""
    lines = []
    for line in text.split("\n"):
        if line.startswith("gwac: compiling numeric kernels"):
            continue
        if "computation time" in line.lower():
            line = _NUMBER.sub(MASK, line)
        lines.append(_IN_SECONDS.sub(f"in {MASK} s", line))
    return "\n".join(lines)


def _dump_json(data: Any) -> str:
    return json.dumps(data, indent=1) + "\n"


# --------------------------------------------------------------------------------------
# record


def _run_cli(main, argv: list[str]) -> tuple[str, str, str]:
    """Run ``gwac ARGV`` in-process: (exit status as text, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = str(main(argv))
        except SystemExit as exc:
            status = f"SystemExit {exc.code}"
        except Exception as exc:  # a crash is an outcome to record (without the frames,
            status = "exception"  # whose paths depend on the tree): full text on stderr
            err.write("".join(traceback.format_exception_only(type(exc), exc)))
            sys.__stderr__.write(f"gwac {' '.join(argv)} crashed:\n{traceback.format_exc()}")
    return status, out.getvalue(), err.getvalue()


def _command(main, argv: list[str], log: Path, json_out: str | None = None) -> str:
    """Run one command, write its masked log to ``log`` and mask its JSON output in place."""
    status, out, err = _run_cli(main, argv)
    log.write_text(f"$ gwac {' '.join(argv)}\nexit {status}\n--- stdout\n{mask_text(out)}"
                   f"--- stderr\n{mask_text(err)}")
    if json_out is not None and Path(json_out).is_file():
        path = Path(json_out)
        path.write_text(_dump_json(mask_json(json.loads(path.read_text()))))
    return status


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def record(out_dir: Path, seeds: int) -> int:
    """Record the CLI outputs of the imported ``gwac`` into ``out_dir``."""
    # relative PYTHONPATH entries must survive the chdir below (lazy imports)
    sys.path[:] = [os.path.abspath(p) if p else p for p in sys.path]
    import gwac
    from gwac.cli import main

    print(f"gwac: {gwac.__file__}", file=sys.stderr)
    out_dir = out_dir.resolve()
    if out_dir.exists() and any(out_dir.iterdir()):
        print(f"{out_dir}: exists and is not empty; record into a new folder", file=sys.stderr)
        return 2
    (out_dir / "scenes").mkdir(parents=True)
    (out_dir / "runs").mkdir()
    os.chdir(out_dir)
    t_start = time.perf_counter()
    started = datetime.datetime.now().isoformat(timespec="seconds")

    scenes: list[tuple[str, str]] = [(name, name) for name in BUILTINS]
    for kind in KINDS:
        scenes += [(f"{kind}-{s}", f"scenes/{kind}-{s}.yaml") for s in range(seeds)]
    n = len(scenes)
    for i, (name, source) in enumerate(scenes, 1):
        t0 = time.perf_counter()
        run_dir = Path("runs") / name
        run_dir.mkdir()
        statuses = []
        if source.startswith("scenes/"):
            kind, seed = name.rsplit("-", 1)
            st = _command(main, ["generate", "--like", kind, "--seed", seed, "--out", source],
                          run_dir / "generate.txt")
            statuses.append(f"generate {st}")
        for verb, stem in (("plan", "plan"), ("simulate", "run")):
            for method in ("exact", "ga"):
                target = str(run_dir / f"{stem}-{method}.json")
                st = _command(main, [verb, source, "--method", method, "--out", target],
                              run_dir / f"{stem}-{method}.txt", json_out=target)
                statuses.append(f"{stem}-{method} {st}")
        print(f"[{i:3d}/{n}] {name:8s} {', '.join(statuses)}  "
              f"({time.perf_counter() - t0:.1f} s)", file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    st = _command(main, ["demo", "--out", "demo"], Path("demo.txt"),
                  json_out="demo/run.json")
    print(f"[demo] exit {st}  ({time.perf_counter() - t0:.1f} s)", file=sys.stderr)
    total = time.perf_counter() - t_start
    figures = {f: _sha256(Path("demo") / f) for f in FIGURES if (Path("demo") / f).is_file()}
    info = {
        "gwac_file": gwac.__file__,
        "python": sys.version,
        "argv": sys.argv,
        "seeds": seeds,
        "scenes": n,
        "started": started,
        "record_time_s": round(total, 1),
        "figures_sha256": figures,
        "unmasked_time_keys": sorted(_unknown_time_keys),
    }
    Path(INFO_FILE).write_text(_dump_json(info))
    n_files = sum(1 for p in out_dir.rglob("*") if p.is_file() and p.name != INFO_FILE)
    if _unknown_time_keys:
        print(f"warning: JSON keys ending in _time_s neither masked nor known as simulated "
              f"time: {sorted(_unknown_time_keys)}", file=sys.stderr)
    print(f"recorded {n} scenes, {n_files} files into {out_dir} in {total:.0f} s",
          file=sys.stderr)
    return 0


# --------------------------------------------------------------------------------------
# compare


def _files(root: Path) -> set[str]:
    return {p.relative_to(root).as_posix() for p in root.rglob("*")
            if p.is_file() and p.name != INFO_FILE}


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def json_diffs(a: Any, b: Any, path: str = "$") -> list[str]:
    """Every JSON path where ``a`` and ``b`` differ, with both values."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for key in list(a) + [k for k in b if k not in a]:
            sub = f"{path}.{key}"
            if key not in b:
                out.append(f"{sub}: only in A")
            elif key not in a:
                out.append(f"{sub}: only in B")
            else:
                out += json_diffs(a[key], b[key], sub)
        if not out and list(a) != list(b):
            out.append(f"{path}: same keys in another order")
        return out
    if isinstance(a, list) and isinstance(b, list):
        out = []
        for k, (x, y) in enumerate(zip(a, b, strict=False)):
            out += json_diffs(x, y, f"{path}[{k}]")
        if len(a) != len(b):
            out.append(f"{path}: length {len(a)} vs {len(b)}")
        return out
    if _same(a, b):
        return []
    return [f"{path}: {_short(a)} vs {_short(b)}"]


def _short(value: Any, width: int = 60) -> str:
    text = json.dumps(value)
    return text if len(text) <= width else text[:width - 3] + "..."


def _text_diffs(a: str, b: str) -> list[str]:
    la, lb = a.splitlines(), b.splitlines()
    out = []
    for k in range(max(len(la), len(lb))):
        x = la[k] if k < len(la) else "<no line>"
        y = lb[k] if k < len(lb) else "<no line>"
        if x != y:
            out.append(f"line {k + 1}:\n      A: {x}\n      B: {y}")
    return out


def _run_summary(data: dict) -> str:
    arrival = data.get("arrival_time_s")
    return (f"status {data.get('status')!r}"
            + (f" ({data['reason']})" if data.get("reason") else "")
            + f", {len(data.get('events', []))} events, arrival "
            + ("-" if arrival is None else f"{arrival} s"))


def _drop_keys(data: Any, keys: frozenset[str]) -> Any:
    """``data`` without the dict keys ``keys``, at any depth."""
    if isinstance(data, dict):
        return {k: _drop_keys(v, keys) for k, v in data.items() if k not in keys}
    if isinstance(data, list):
        return [_drop_keys(v, keys) for v in data]
    return data


def compare(dir_a: Path, dir_b: Path, shown: int = 5, ignore: frozenset[str] = frozenset()) -> int:
    """Report every difference between two recordings; 0 when identical, else 1.

    JSON files equal once the keys ``ignore`` are dropped from both (keys a newer version
    added) count as identical; how many is said at the end."""
    for d in (dir_a, dir_b):
        if not d.is_dir():
            print(f"{d}: not a folder", file=sys.stderr)
            return 2
    fa, fb = _files(dir_a), _files(dir_b)
    differ = 0
    ignored = 0
    run_changes = []
    for rel in sorted(fa - fb):
        print(f"only in A: {rel}")
    for rel in sorted(fb - fa):
        print(f"only in B: {rel}")
    for rel in sorted(fa & fb):
        pa, pb = dir_a / rel, dir_b / rel
        ba, bb = pa.read_bytes(), pb.read_bytes()
        if ba == bb:
            continue
        if ignore and rel.endswith(".json") and \
                _drop_keys(json.loads(ba), ignore) == _drop_keys(json.loads(bb), ignore):
            ignored += 1
            continue
        differ += 1
        if rel.endswith(".json"):
            ja, jb = json.loads(ba), json.loads(bb)
            diffs = json_diffs(ja, jb) or ["same JSON, other text (formatting)"]
            if Path(rel).name.startswith("run") and isinstance(ja, dict) and "events" in ja:
                run_changes.append(f"  {rel}:\n    A: {_run_summary(ja)}\n"
                                   f"    B: {_run_summary(jb)}")
        elif rel.endswith((".txt", ".yaml", ".yml")):
            diffs = _text_diffs(ba.decode(), bb.decode()) or ["same lines, other line ends"]
        else:
            diffs = [f"sha256 {hashlib.sha256(ba).hexdigest()[:16]} vs "
                     f"{hashlib.sha256(bb).hexdigest()[:16]}"]
        print(f"differs: {rel}  ({len(diffs)} difference{'s' if len(diffs) != 1 else ''})")
        for line in diffs[:shown]:
            print(f"    {line}")
        if len(diffs) > shown:
            print(f"    ... {len(diffs) - shown} more")
    if run_changes:
        print(f"runs that changed ({len(run_changes)}):")
        print("\n".join(run_changes))
    only = len(fa ^ fb)
    if ignore:
        print(f"{ignored} JSON files equal once {', '.join(sorted(ignore))} dropped")
    print(f"{len(fa | fb)} files compared, {differ + only} differ"
          + (f" ({len(fa - fb)} only in A, {len(fb - fa)} only in B)" if only else ""))
    return 0 if differ + only == 0 else 1


# --------------------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="Record the gwac CLI's outputs for one source tree, or compare two "
                    "recordings (see the module docstring).")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("record", help="record the outputs of the imported gwac")
    p.add_argument("out_dir", type=Path, metavar="OUT_DIR", help="new (or empty) folder")
    p.add_argument("--seeds", type=int, default=25, metavar="N",
                   help="generated scenes per kind, seeds 0..N-1 (default 25)")
    p = sub.add_parser("compare", help="compare two recordings (exit 0 when identical)")
    p.add_argument("dir_a", type=Path, metavar="DIR_A")
    p.add_argument("dir_b", type=Path, metavar="DIR_B")
    p.add_argument("--ignore-key", action="append", default=[], metavar="KEY",
                   help="JSON key to drop from both sides before comparing (repeatable), "
                        "for keys a newer version writes")
    args = parser.parse_args(argv)
    if args.command == "record":
        if args.seeds < 0:
            parser.error("--seeds must be >= 0")
        return record(args.out_dir, args.seeds)
    return compare(args.dir_a, args.dir_b, ignore=frozenset(args.ignore_key))


if __name__ == "__main__":
    sys.exit(main())
