"""Web-app slider latency: a helix-slider move in headless Chromium, and the server's part.

Not a test, and there is no baseline: it measures how long a tuner waits for the held rpm
after moving a slider of the shift-curve page (``cvtlab app``).

- browser: the app (``create_app`` on ``baja-gx9-ch440``) served in this process on a free
  port of 127.0.0.1, in a thread (as ``tests/test_app_browser.py`` serves it); headless
  Chromium driven by Selenium opens the shift-curve page from the menu, clicks the helix
  slider's thumb, then moves it ``--moves`` times by keyboard, end to end and back (Home,
  End, Home, ...). Each move is timed in the page, on its clock (``performance.now()``):
  from the thumb's keydown to the first animation frame whose held-rpm text differs from
  before (the DOM text polled once a frame, before the frame is painted), and to the moment
  the new text is in the DOM (a ``MutationObserver``); the page's record of the slider's
  update requests (``_dash-update-component``, Resource Timing: request sent to response
  read, the longest) is given beside them. The same moves are also timed through
  the driver: from just before Selenium sends the key until its polls (every ``--poll`` s)
  read the new text; that adds the driver's round trips and its send-keys command.
- server: the Dash callback behind the sliders (``on_slider`` of
  ``cvtlab.app.pages.curve``, taken from the app's callback map) called directly with the
  same inputs (the five slider values, the helix at each end in turn, and the page's setup
  store), its outputs serialised as Dash does (``plotly.io.json.to_json_plotly``); and its
  parts one by one: the what-if setup (``slider_overrides`` + ``override_setup``), the
  shift curve, the force map, the figures with the held rpm, cards and message
  (``curve_outputs``), and that JSON. One call is made untimed first.

Medians with min-max; the load average (1, 5, 15 min) before and after.

    python benchmarks/bench_app.py [--moves 8] [--server-repeat 3] [--json bench_app.json]

Needs the ``dev`` extra (Dash, Selenium) and Chromium with its driver
(``chromium``/``chromedriver`` on the PATH, or ``CVTLAB_CHROMIUM``/``CVTLAB_CHROMEDRIVER``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

EXAMPLE = "baja-gx9-ch440"
SLIDER = "helix_angle"
WAIT_S = 30

#: Installed before each move: the time of the thumb's keydown; the first time the DOM holds
#: a new held-rpm text (a MutationObserver); the first animation frame that shows it (the text
#: polled once a frame, before the frame is painted).
WATCH = """
const text = () => (document.getElementById('held-rpm') || {}).textContent;
const before = text();
const bench = window.__bench = {key: null, dom: null, frame: null, frames: 0};
const thumb = document.querySelector('#slider-helix_angle [role=slider]');
thumb.addEventListener('keydown', () => { if (bench.key === null) bench.key = performance.now(); },
                       {capture: true, once: true});
const observer = new MutationObserver(() => {
  if (bench.dom === null && text() !== before) {
    bench.dom = performance.now();
    observer.disconnect();
  }
});
observer.observe(document.body, {childList: true, characterData: true, subtree: true});
const tick = () => {
  bench.frames += 1;
  if (bench.key !== null && text() !== before) { bench.frame = performance.now(); return; }
  requestAnimationFrame(tick);
};
requestAnimationFrame(tick);
performance.clearResourceTimings();
"""
#: After a move: the in-page times and the slider's update requests (ms on the page's clock).
READ = """
const bench = window.__bench;
const requests = performance.getEntriesByType('resource')
  .filter(e => e.name.includes('_dash-update-component'))
  .map(e => ({start: e.startTime, end: e.responseEnd}));
return {key: bench.key, dom: bench.dom, frame: bench.frame, frames: bench.frames,
        requests: requests};
"""
#: Waits in the page (up to ``arguments[0]`` ms) for the frame that shows the new text.
SHOWN = """
const [limit, done] = arguments;
const started = performance.now();
const check = () => {
  const bench = window.__bench;
  if (bench.frame !== null && bench.dom !== null) { done(true); return; }
  if (performance.now() - started > limit) { done(false); return; }
  setTimeout(check, 5);
};
check();
"""


def executable(variable: str, *names: str) -> str | None:
    given = os.environ.get(variable)
    if given:
        return given if Path(given).is_file() else None
    return next((found for found in map(shutil.which, names) if found), None)


def serve(db: Path):
    """The app on a free port of 127.0.0.1, in a thread: (app, base URL, stop)."""
    import logging

    from werkzeug.serving import make_server

    import cvtlab
    from cvtlab.app import create_app

    logging.getLogger("werkzeug").setLevel(logging.ERROR)  # no line per request
    app = create_app(cvtlab.example(EXAMPLE), label=EXAMPLE, db=db)
    httpd = make_server("127.0.0.1", 0, app.server, threaded=True)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()

    def stop():
        httpd.shutdown()
        thread.join(10)

    return app, f"http://127.0.0.1:{httpd.server_port}", stop


def chromium(binary: str, driver: str):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = binary
    for argument in ("--headless=new", "--no-sandbox", "--disable-gpu",
                     "--disable-dev-shm-usage", "--window-size=1400,1000",
                     "--force-device-scale-factor=1"):
        options.add_argument(argument)
    browser = webdriver.Chrome(service=Service(driver), options=options)
    browser.set_page_load_timeout(WAIT_S)
    return browser


def browser_moves(browser, url: str, moves: int, poll: float) -> dict:
    """Open the shift-curve page from the menu and move the helix slider ``moves`` times."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support import expected_conditions as seen
    from selenium.webdriver.support.ui import WebDriverWait

    def visible(selector):
        return WebDriverWait(browser, WAIT_S).until(
            seen.visibility_of_element_located((By.CSS_SELECTOR, selector)))

    browser.get(url + "/")
    visible("#nav-curve").click()
    WebDriverWait(browser, WAIT_S).until(lambda b: b.current_url == url + "/curve")
    visible("#curve-graph .main-svg")
    WebDriverWait(browser, WAIT_S).until(lambda b: len(b.find_elements(
        By.CSS_SELECTOR, "#curve-graph .scatterlayer .trace")) >= 5)
    held = visible("#held-rpm")
    thumb = browser.find_element(By.CSS_SELECTOR, f"#slider-{SLIDER} [role=slider]")
    thumb.click()  # focus; on the thumb itself, so the value does not change
    out = {"key_to_frame_ms": [], "key_to_dom_ms": [], "request_ms": [],
           "driver_ms": [], "send_keys_ms": [], "held": [held.text]}
    for move in range(moves):
        key = Keys.HOME if move % 2 == 0 else Keys.END
        before = held.text
        browser.execute_script(WATCH)
        start = time.perf_counter()
        thumb.send_keys(key)
        sent = time.perf_counter()
        WebDriverWait(browser, WAIT_S, poll_frequency=poll).until(
            lambda b, before=before: held.text != before)
        out["driver_ms"].append((time.perf_counter() - start) * 1e3)
        out["send_keys_ms"].append((sent - start) * 1e3)
        if not browser.execute_async_script(SHOWN, WAIT_S * 1e3):
            raise RuntimeError("the page never showed the new held rpm in a frame")
        page = browser.execute_script(READ)
        if page["key"] is None:
            raise RuntimeError("the slider's thumb saw no keydown")
        out["key_to_frame_ms"].append(page["frame"] - page["key"])
        out["key_to_dom_ms"].append(page["dom"] - page["key"])
        # the slider's requests sent after the key (its value readout and the curve): the longest
        requests = [r["end"] - r["start"] for r in page["requests"]
                    if r["start"] >= page["key"] and r["end"] > 0]
        out["request_ms"].append(max(requests) if requests else float("nan"))
        out["held"].append(held.text)
    return out


def slider_callback(app):
    """``on_slider`` as written in the page (the function Dash wraps), found by its output."""
    for key, entry in app.callback_map.items():
        if "held-rpm.children" in key and "allow_duplicate" not in key:
            return entry["callback"].__wrapped__
    raise LookupError("no callback has the output held-rpm.children")


def server_part(app, repeat: int, moves: int) -> dict:
    """The slider's callback and its parts, called directly with the browser's inputs."""
    from plotly.io.json import to_json_plotly

    import cvtlab
    from cvtlab.app.pages import curve as page
    from cvtlab.app.pages.curve import SLIDER_NAMES, CurveView, curve_outputs, slider_specs
    from cvtlab.app.state import current_setup, stored

    store = stored(cvtlab.example(EXAMPLE), EXAMPLE)
    setup = current_setup(store)
    specs = {spec.name: spec for spec in slider_specs(setup)}
    ends = (specs[SLIDER].low, specs[SLIDER].high)
    inputs = []
    for move in range(moves):
        values = {name: specs[name].value for name in SLIDER_NAMES}
        values[SLIDER] = ends[move % 2]
        inputs.append(values)
    callback = slider_callback(app)

    def call(values):
        return to_json_plotly(list(callback(*[values[n] for n in SLIDER_NAMES], store)))

    call(inputs[0])
    parts = {name: [] for name in ("callback", "what_if_setup", "shift_curve", "force_map",
                                   "outputs", "json")}
    held = []
    for _ in range(repeat):
        for values in inputs:
            t0 = time.perf_counter()
            call(values)
            t1 = time.perf_counter()
            overrides = page.slider_overrides(current_setup(store), values)
            what_if = cvtlab.override_setup(current_setup(store), overrides, option="slider")
            t2 = time.perf_counter()
            curve = cvtlab.shift_curve(what_if)
            t3 = time.perf_counter()
            forces = cvtlab.force_map(what_if)
            t4 = time.perf_counter()
            shown = curve_outputs(CurveView(what_if, overrides, curve, forces))
            t5 = time.perf_counter()
            to_json_plotly(list(shown))
            t6 = time.perf_counter()
            held.append(shown[2])
            for name, seconds in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4,
                                             t6 - t5), strict=True):
                parts[name].append(seconds * 1e3)
    return {"ms": parts, "held": sorted(set(held)), "helix_ends_deg": list(ends),
            "calls": len(parts["callback"])}


def spread(values) -> str:
    if not values:
        return "—"
    return (f"{statistics.median(values):.0f} ms ({min(values):.0f}-{max(values):.0f}, "
            f"n={len(values)})")


def summary(values) -> dict:
    return {"median": statistics.median(values), "min": min(values), "max": max(values),
            "n": len(values)} if values else None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=8,
                        help="helix-slider moves, end to end and back (default 8)")
    parser.add_argument("--poll", type=float, default=0.005,
                        help="how often the page's text is read, s (default 0.005)")
    parser.add_argument("--server-repeat", type=int, default=3,
                        help="times the server's part runs the same moves (default 3)")
    parser.add_argument("--json", type=Path, help="write every figure to this JSON file")
    args = parser.parse_args()
    console = Console() if sys.stdout.isatty() else Console(width=140)
    binary = executable("CVTLAB_CHROMIUM", "chromium", "chromium-browser")
    driver = executable("CVTLAB_CHROMEDRIVER", "chromedriver")
    if binary is None or driver is None:
        sys.exit(f"headless Chromium not found (chromium: {binary or 'missing'}, "
                 f"chromedriver: {driver or 'missing'})")
    load_before = os.getloadavg()
    console.print(f"load average before: {', '.join(f'{x:.2f}' for x in load_before)} "
                  f"(1, 5, 15 min) on {os.cpu_count()} cores")

    with tempfile.TemporaryDirectory(prefix="cvtlab-bench-app-") as folder:
        app, url, stop = serve(Path(folder) / "book.db")
        browser = chromium(binary, driver)
        try:
            version = browser.capabilities.get("browserVersion", "?")
            page = browser_moves(browser, url, args.moves, args.poll)
        finally:
            browser.quit()
            stop()
        server = server_part(app, args.server_repeat, args.moves)
    load_after = os.getloadavg()

    table = Table(title=f"shift-curve page, helix slider ({EXAMPLE}, {args.moves} moves end "
                        f"to end; Chromium {version} headless; median (min-max, n))")
    for column in ("what", "time"):
        table.add_column(column)
    table.add_row("key press to the new held rpm shown (keydown to the first frame with it)",
                  spread(page["key_to_frame_ms"]))
    table.add_row("  keydown to the new text in the page's DOM", spread(page["key_to_dom_ms"]))
    table.add_row("  the slider's update request, sent to response read",
                  spread(page["request_ms"]))
    table.add_row("through the driver: send keys until its polls read the new text",
                  spread(page["driver_ms"]))
    table.add_row("  of which the send-keys command", spread(page["send_keys_ms"]))
    table.add_row(f"server's part: the slider callback with its JSON, called directly "
                  f"(x{args.server_repeat})", spread(server["ms"]["callback"]))
    for name, label in (("what_if_setup", "what-if setup"), ("shift_curve", "shift curve"),
                        ("force_map", "force map"), ("outputs", "figures, held rpm, cards"),
                        ("json", "outputs as JSON")):
        table.add_row(f"  {label}", spread(server["ms"][name]))
    console.print(table)
    console.print(f"held rpm shown, move by move: {' -> '.join(page['held'])}; the callback "
                  f"gave {', '.join(server['held'])} at helix {server['helix_ends_deg'][0]:g} / "
                  f"{server['helix_ends_deg'][1]:g} deg")
    console.print(f"load average after: {', '.join(f'{x:.2f}' for x in load_after)}")
    if args.json:
        report = {"example": EXAMPLE, "moves": args.moves, "poll_s": args.poll,
                  "chromium": version, "python": platform.python_version(),
                  "cores": os.cpu_count(), "load_before": load_before, "load_after": load_after,
                  "browser": {**page, **{f"{k}_summary": summary(v) for k, v in page.items()
                                         if k.endswith("_ms")}},
                  "server": {**server, "summary": {k: summary(v)
                                                   for k, v in server["ms"].items()}}}
        args.json.write_text(json.dumps(report, indent=1))
        console.print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
