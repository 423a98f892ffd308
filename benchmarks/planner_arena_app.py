"""Serve a gwac results database with Planner Arena's web app and look at it in chromium.

:mod:`benchmarks.planner_arena` calls Planner Arena's plot functions directly; this script
checks the interactive app itself (``pip install plannerarena``, a Shiny app). It serves
``DATABASE`` with ``python -m shiny run plannerarena.app:app`` (the app the ``plannerarena``
command runs, on a port of our choosing), starts headless chromium with a DevTools port, and
drives the page over the Chrome DevTools Protocol (a live websocket, real time: Shiny needs
both, which a one-shot ``chromium --screenshot`` does not give it). For each tab asked for
it waits until the tab's outputs have rendered (the sidebar's widgets and the plot's
``<img>``, or the data tables, with no ``shiny-busy`` left), prints what it sees (the
experiments and planners offered, the plot's size, Shiny's output errors) and saves a
screenshot. It then selects another experiment (scene) on the "Overall performance" tab and
checks that the plot is drawn again. At the end it prints the server's log lines that look
like errors (Python tracebacks).

Exit status 0 when every tab asked for rendered (the performance plot drawn), 1 when a plot
or table never appeared or the server logged a traceback, 2 for bad arguments.

Run it with the Python that has plannerarena (it needs only plannerarena and ``websockets``,
which Shiny brings; gwac need not be installed)::

    /tmp/arena/bin/python benchmarks/planner_arena_app.py results.db --out /tmp/pa

``--tab`` picks tabs (``performance``, ``progress``, ``regression``, ``database_info``;
default all four); ``--all-attributes`` plots every attribute of the performance tab in turn;
``--upload`` serves no database and uploads this one through the app's "Change database"
tab; ``--plannerarena-command`` serves with the ``plannerarena`` console script itself (port
8888) instead of ``python -m shiny run``. The Progress tab draws only when the database has
``progress`` rows and the Regression tab only with more than one version, so for those an
empty plot pane is what Planner Arena shows and is reported, not counted as a failure (an
output error there is).
"""

from __future__ import annotations

import argparse
import asyncio
import base64
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

TABS = ("performance", "progress", "regression", "database_info")
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync",
                  "--hide-scrollbars", "--window-size=1400,1000"]

# What the page shows, as one JSON-able object. ``tab`` is the Shiny module id.
_STATE_JS = r"""
(tab) => {
  const q = (s) => document.querySelector(s);
  const qa = (s) => Array.from(document.querySelectorAll(s));
  const sel = q('#' + tab + '-problem');
  const problems = sel ? Array.from(sel.options).map(o => o.value) : [];
  const selectize = sel && sel.selectize ? sel.selectize : null;
  const problemOptions = selectize ? Object.keys(selectize.options) : problems;
  const planners = qa('#' + tab + '-planners input[type=checkbox]').map(
      c => ({name: c.value, checked: c.checked}));
  const versions = qa('#' + tab + '-version option, #' + tab + '-versions input').map(
      o => o.value);
  const attr = q('#' + tab + '-attribute');
  const plots = qa('#' + tab + ' .shiny-plot-output, [id^="' + tab + '-"].shiny-plot-output')
      .map(p => {
        const img = p.querySelector('img');
        return {id: p.id, img: !!img, src: img ? img.src.length + ':' + img.src.slice(-40) : '',
                width: img ? img.naturalWidth : 0, height: img ? img.naturalHeight : 0,
                recalculating: p.classList.contains('recalculating')};
      });
  const tables = qa('shiny-data-frame[id^="' + tab + '-"]')
      .map(t => ({id: t.id, rows: t.querySelectorAll('tbody tr').length}));
  const errors = qa('.shiny-output-error').filter(e => e.id && e.id.startsWith(tab + '-'))
      .map(e => {
        const c = e.cloneNode(true);
        c.querySelectorAll('style, script').forEach(n => n.remove());
        return e.id + ': ' + c.textContent.trim().slice(0, 300);
      });
  const notes = qa('.shiny-notification').map(n => n.textContent.trim().slice(0, 200));
  const shiny = window.Shiny && Shiny.shinyapp;
  return {
    connected: !!(shiny && shiny.isConnected()),
    busy: document.documentElement.classList.contains('shiny-busy'),
    active: (q('#navbar a.nav-link.active') || {}).textContent || '',
    problems: problemOptions,
    problem: selectize ? selectize.getValue() : (sel ? sel.value : null),
    attribute: attr ? attr.value : null,
    versions: versions,
    planners: planners,
    plots: plots,
    tables: tables,
    errors: errors,
    notifications: notes,
    disconnected: !!q('#shiny-disconnected-overlay'),
  };
}
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class CDP:
    """A minimal Chrome DevTools Protocol client for one page (commands and events)."""

    def __init__(self, ws):
        self.ws = ws
        self.next_id = 0
        self.pending: dict[int, asyncio.Future] = {}
        self.console: list[str] = []
        self.reader = asyncio.create_task(self._read())

    async def _read(self) -> None:
        from websockets.exceptions import ConnectionClosed

        try:
            await self._read_all()
        except ConnectionClosed:
            pass

    async def _read_all(self) -> None:
        async for raw in self.ws:
            msg = json.loads(raw)
            if "id" in msg and msg["id"] in self.pending:
                self.pending.pop(msg["id"]).set_result(msg)
            elif msg.get("method") == "Runtime.exceptionThrown":
                d = msg["params"]["exceptionDetails"]
                text = d.get("exception", {}).get("description") or d.get("text")
                self.console.append(f"page exception: {text}")
            elif msg.get("method") == "Runtime.consoleAPICalled":
                p = msg["params"]
                if p["type"] == "error":
                    args = " ".join(str(a.get("value", a.get("description", "")))
                                    for a in p["args"])
                    self.console.append(f"console.{p['type']}: {args}")

    async def send(self, method: str, **params) -> dict:
        self.next_id += 1
        fut = asyncio.get_running_loop().create_future()
        self.pending[self.next_id] = fut
        await self.ws.send(json.dumps({"id": self.next_id, "method": method,
                                       "params": params}))
        msg = await asyncio.wait_for(fut, 60)
        if "error" in msg:
            raise RuntimeError(f"{method}: {msg['error']}")
        return msg["result"]

    async def js(self, expr: str):
        r = await self.send("Runtime.evaluate", expression=expr, returnByValue=True,
                            awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"JS error: {r['exceptionDetails']}")
        return r["result"].get("value")

    async def state(self, tab: str) -> dict:
        return await self.js(f"({_STATE_JS})({json.dumps(tab)})")

    async def screenshot(self, path: Path) -> None:
        r = await self.send("Page.captureScreenshot", format="png", captureBeyondViewport=True)
        path.write_bytes(base64.b64decode(r["data"]))


async def set_select(cdp: CDP, element_id: str, value: str) -> None:
    """Choose ``value`` in the Shiny select input ``element_id`` (plain or selectize)."""
    await cdp.js(f"""(() => {{
        const el = document.getElementById({json.dumps(element_id)});
        if (el.selectize) {{ el.selectize.setValue({json.dumps(value)}); return; }}
        el.value = {json.dumps(value)};
        $(el).trigger('change');
    }})()""")


async def change_and_wait(cdp: CDP, tab: str, timeout: float,
                          changes: list[tuple[str, str]]) -> tuple[bool, dict]:
    """Set inputs of ``tab`` (``problem`` / ``attribute`` to a value, ``planners`` to
    ``all``), then wait for a new plot image (or an output error) and for it to settle."""
    before = [p["src"] for p in (await cdp.state(tab))["plots"]]
    for name, value in changes:
        if name == "planners":
            await cdp.js(f"document.querySelectorAll('#{tab}-planners input[type=checkbox]')"
                         f".forEach(c => {{if (!c.checked) c.click()}})")
        else:
            await set_select(cdp, f"{tab}-{name}", value)
        await asyncio.sleep(0.3)
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        st = await cdp.state(tab)
        if st["errors"] or [p["src"] for p in st["plots"]] != before:
            break
        await asyncio.sleep(0.25)
    else:
        return False, st  # unchanged: the same plot as before (or none)
    return await wait_rendered(cdp, tab, max(1.0, end - time.monotonic()))


def _rendered(tab: str, st: dict) -> bool:
    """Has ``tab`` finished drawing (its widgets, plot or tables, nothing busy)?"""
    if st["busy"] or any(p["recalculating"] for p in st["plots"]):
        return False
    if st["errors"]:
        return True  # drawn, as an error
    if tab == "database_info":
        return any(t["rows"] > 0 for t in st["tables"])
    if not st["problems"] or not st["planners"]:
        return False
    if tab == "performance":
        return any(p["img"] and p["width"] > 0 for p in st["plots"])
    return True  # progress / regression: the plot may stay empty (see the docstring)


async def wait_rendered(cdp: CDP, tab: str, timeout: float, settle: float = 1.5) -> tuple[
        bool, dict]:
    """Poll the page until ``tab`` is drawn and stays so for ``settle`` s, or ``timeout``."""
    end = time.monotonic() + timeout
    since = None
    st: dict = {}
    while time.monotonic() < end:
        st = await cdp.state(tab)
        if _rendered(tab, st):
            since = since or time.monotonic()
            if time.monotonic() - since >= settle:
                return True, await cdp.state(tab)
        else:
            since = None
        await asyncio.sleep(0.25)
    return False, st


def verdict(ok: bool, st: dict) -> str:
    """``rendered``, ``drew output errors`` or ``NOT rendered``."""
    if st.get("errors"):
        return "drew output errors"
    return "rendered" if ok else "NOT rendered"


def describe(tab: str, st: dict) -> list[str]:
    lines = [f"  connected: {st['connected']}, busy: {st['busy']}, active tab: "
             f"{st['active'].strip()!r}"]
    if st["problems"]:
        lines.append(f"  experiments: {len(st['problems'])} ({', '.join(st['problems'][:6])}"
                     f"{', ...' if len(st['problems']) > 6 else ''}); selected "
                     f"{st['problem']!r}")
    if st["attribute"] is not None:
        lines.append(f"  attribute: {st['attribute']!r}")
    if st["versions"]:
        lines.append(f"  versions: {', '.join(st['versions'])}")
    if st["planners"]:
        lines.append("  planners: " + ", ".join(
            p["name"] + ("" if p["checked"] else " (unchecked)") for p in st["planners"]))
    for p in st["plots"]:
        lines.append(f"  plot {p['id']}: " + (f"image {p['width']}x{p['height']}"
                                             if p["img"] and p["width"] else "empty"))
    for t in st["tables"]:
        lines.append(f"  table {t['id']}: {t['rows']} rows shown")
    lines += [f"  output error {e}" for e in st["errors"]]
    lines += [f"  notification: {n}" for n in st["notifications"]]
    return lines


def server_errors(log: str) -> list[str]:
    """The tracebacks and error lines of the server's log."""
    out, block = [], []
    for line in log.splitlines():
        if line.startswith("Traceback") or block:
            block.append(line)
            if block and not line.startswith((" ", "Traceback")) and len(block) > 1:
                out.append("\n".join(block))
                block = []
        elif re.search(r"\bERROR\b|Error:|Exception", line):
            out.append(line)
    if block:
        out.append("\n".join(block))
    return out


async def drive(args, url: str, devtools: int, log_path: Path) -> int:
    from websockets.asyncio.client import connect

    with urllib.request.urlopen(f"http://127.0.0.1:{devtools}/json/list") as r:
        pages = [t for t in json.load(r) if t["type"] == "page"]
    async with connect(pages[0]["webSocketDebuggerUrl"], max_size=None) as ws:
        cdp = CDP(ws)
        await cdp.send("Runtime.enable")
        await cdp.send("Page.enable")
        await cdp.send("Emulation.setDeviceMetricsOverride", width=1400, height=1000,
                       deviceScaleFactor=1, mobile=False)
        await cdp.send("Page.navigate", url=url)
        t0 = time.monotonic()
        while not await cdp.js("!!(window.Shiny && Shiny.shinyapp && Shiny.shinyapp"
                               ".isConnected() && document.querySelector('#navbar a"
                               "[data-value=\"performance\"]'))"):
            if time.monotonic() - t0 > args.timeout:
                print(f"the page did not connect to Shiny in {args.timeout:.0f} s")
                await cdp.screenshot(args.out / "page.png")
                return 1
            await asyncio.sleep(0.25)
        print(f"page loaded, Shiny websocket connected after {time.monotonic() - t0:.1f} s")
        ok_all = True
        if args.upload:
            # the "Change database" tab's file input, as a user picking the file
            await cdp.js("document.querySelector('#navbar a[data-value=\"database\"]')"
                         ".click()")
            doc = await cdp.send("DOM.getDocument")
            node = await cdp.send("DOM.querySelector", nodeId=doc["root"]["nodeId"],
                                  selector="input#database")
            await cdp.send("DOM.setFileInputFiles", nodeId=node["nodeId"],
                           files=[str(args.database.resolve())])
            t0 = time.monotonic()
            while (await cdp.state("performance"))["active"].strip() != "Overall performance":
                if time.monotonic() - t0 > args.timeout:
                    print("the app did not switch to its performance tab after the upload")
                    await cdp.screenshot(args.out / "upload.png")
                    return 1
                await asyncio.sleep(0.25)
            print(f"uploaded {args.database} through the Change database tab; the app "
                  f"switched to Overall performance after {time.monotonic() - t0:.1f} s")
        for tab in args.tab:
            t0 = time.monotonic()
            await cdp.js(f"document.querySelector('#navbar a[data-value=\"{tab}\"]').click()")
            ok, st = await wait_rendered(cdp, tab, args.timeout)
            shot = args.out / f"{tab}.png"
            await cdp.screenshot(shot)
            print(f"tab {tab}: {verdict(ok, st)} after "
                  f"{time.monotonic() - t0:.1f} s; screenshot {shot}")
            print("\n".join(describe(tab, st)))
            if not ok or st["errors"]:
                ok_all = False
            if tab == "performance" and ok and len(st["problems"]) > 1:
                # another experiment, and all its planners: the plot must be drawn again
                other = args.experiment or st["problems"][-1]
                ok2, st2 = await change_and_wait(cdp, tab, args.timeout, [
                    ("problem", other), ("planners", "all")]
                    + ([("attribute", args.attribute)] if args.attribute else []))
                ok2 = ok2 and st2["problem"] == other
                shot = args.out / f"{tab}-{re.sub(r'[^A-Za-z0-9_.-]', '_', other)}.png"
                await cdp.screenshot(shot)
                print(f"tab {tab}, experiment {other!r}, all planners: "
                      f"{verdict(ok2, st2)}; screenshot {shot}")
                print("\n".join(describe(tab, st2)))
                ok_all = ok_all and ok2 and not st2["errors"]
            if tab == "performance" and ok and args.all_attributes:
                attrs = await cdp.js("Array.from(document.querySelectorAll("
                                     "'#performance-attribute option')).map(o => o.value)")
                bad = []
                for attr in attrs:
                    ok3, st3 = await change_and_wait(cdp, tab, args.timeout,
                                                     [("attribute", attr)])
                    drawn = [p for p in st3["plots"] if p["img"] and p["width"]]
                    seen = ("error: " + "; ".join(st3["errors"]) if st3["errors"]
                               else "plot drawn" if ok3 and drawn else "NO plot")
                    print(f"  attribute {attr!r}: {seen}")
                    if seen != "plot drawn":
                        bad.append(attr)
                    await cdp.screenshot(args.out / f"{tab}-attribute-"
                                         f"{re.sub(r'[^A-Za-z0-9_.-]', '_', attr)}.png")
                print(f"  attributes without a plot: {', '.join(bad) or 'none'} "
                      f"(of {len(attrs)}; screenshots {args.out}/{tab}-attribute-*.png)")
                ok_all = ok_all and not bad
            if tab == "database_info" and ok:
                await cdp.js("Array.from(document.querySelectorAll('a.nav-link')).find("
                             "a => a.textContent.trim() === 'Planner Configuration').click()")
                await asyncio.sleep(0.5)
                ok4, st4 = await wait_rendered(cdp, tab, args.timeout)
                rows = {t["id"]: t["rows"] for t in st4["tables"]}
                ok4 = ok4 and rows.get("database_info-planner_configs", 0) > 0
                ok_all = ok_all and not st4["errors"]
                shot = args.out / f"{tab}-planners.png"
                await cdp.screenshot(shot)
                print(f"tab {tab}, Planner Configuration: "
                      f"{verdict(ok4, st4)} "
                      f"({rows.get('database_info-planner_configs', 0)} rows); "
                      f"screenshot {shot}")
                ok_all = ok_all and ok4
        for line in cdp.console:
            print(f"browser: {line}")
        cdp.reader.cancel()
    return 0 if ok_all else 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("database", type=Path)
    ap.add_argument("--out", type=Path, default=Path("/tmp/pa"),
                    help="folder for the screenshots and server.log (default /tmp/pa)")
    ap.add_argument("--tab", action="append", choices=TABS,
                    help="tabs to check (default: all four)")
    ap.add_argument("--experiment", help="the experiment to switch to on the performance tab "
                                         "(default: the last one)")
    ap.add_argument("--attribute", help="the attribute to plot after switching (e.g. "
                                        "'status'; default: keep the app's choice, time)")
    ap.add_argument("--all-attributes", action="store_true",
                    help="on the performance tab, choose every attribute in turn and report "
                         "those that draw no plot (and their errors)")
    ap.add_argument("--upload", action="store_true",
                    help="serve no database and upload DATABASE through the app's "
                         "'Change database' tab instead of passing it as $DATABASE")
    ap.add_argument("--plannerarena-command", action="store_true",
                    help="serve with the `plannerarena` command next to this Python (its "
                         "fixed port 8888) instead of `python -m shiny run` on a free port")
    ap.add_argument("--timeout", type=float, default=60.0,
                    help="seconds to wait for a tab to render (default 60)")
    ap.add_argument("--chromium", default="/usr/bin/chromium")
    args = ap.parse_args(argv)
    args.tab = args.tab or list(TABS)
    if not args.database.is_file():
        print(f"{args.database}: no such file", file=sys.stderr)
        return 2
    if shutil.which(args.chromium) is None:
        print(f"{args.chromium}: chromium not found", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    if args.plannerarena_command:
        # the `plannerarena` console script: its run() always serves 127.0.0.1:8888
        command = [str(Path(sys.executable).with_name("plannerarena"))]
        port = 8888
        with socket.socket() as sock:
            if sock.connect_ex(("127.0.0.1", port)) == 0:
                print("port 8888 is in use; the plannerarena command needs it", file=sys.stderr)
                return 2
    else:
        port = free_port()
        command = [sys.executable, "-m", "shiny", "run", "--host", "127.0.0.1",
                   "--port", str(port), "plannerarena.app:app"]
    log_path = args.out / "server.log"
    procs: list[subprocess.Popen] = []
    profile = tempfile.mkdtemp(prefix="pa-chromium-")
    # --upload: no default database (a path that does not exist), the file is uploaded
    served = Path(profile) / "none.db" if args.upload else args.database.resolve()
    env = dict(os.environ, DATABASE=str(served), PYTHONUNBUFFERED="1")
    with open(log_path, "w") as log:
        server = subprocess.Popen(command, env=env, stdout=log, stderr=subprocess.STDOUT)
        procs.append(server)
        try:
            url = f"http://127.0.0.1:{port}/"
            for _ in range(120):
                try:
                    urllib.request.urlopen(url, timeout=2).close()
                    break
                except OSError:
                    if server.poll() is not None:
                        break
                    time.sleep(0.25)
            if server.poll() is not None:
                print(f"the server exited ({server.returncode}):\n{log_path.read_text()}")
                return 1
            print(f"serving {served} at {url} with {' '.join(command)} (log {log_path})")
            browser = subprocess.Popen([args.chromium, *CHROMIUM_FLAGS,
                                        f"--user-data-dir={profile}",
                                        "--remote-debugging-port=0", "about:blank"],
                                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            procs.append(browser)
            port_file = Path(profile) / "DevToolsActivePort"
            for _ in range(120):
                if port_file.exists() and port_file.read_text().strip():
                    break
                time.sleep(0.25)
            else:
                print("chromium did not open its DevTools port", file=sys.stderr)
                return 1
            devtools = int(port_file.read_text().split()[0])
            status = asyncio.run(drive(args, url, devtools, log_path))
        finally:
            for p in reversed(procs):
                p.terminate()
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    p.kill()
            shutil.rmtree(profile, ignore_errors=True)
    errors = server_errors(log_path.read_text())
    # the same exception reaches every output that depends on it: show each once
    distinct: dict[str, list[str]] = {}
    for e in errors:
        distinct.setdefault(e.splitlines()[-1], []).append(e)
    print(f"server log: {len(errors)} error(s), {len(distinct)} distinct")
    for last, group in distinct.items():
        print(f"--- {len(group)} x {last}\n{group[0]}")
    status = 1 if errors else status
    print("RESULT: " + ("every tab checked rendered, no server errors" if status == 0
                        else "FAILED (see above)"))
    return status


if __name__ == "__main__":
    raise SystemExit(main())
