"""End-to-end test of `poppet serve` in a real headless browser (Debian's chromium, driven by
Playwright): load the page, move the q slider and see the regime readout and the plot change,
open the chart, click it and land in the simulate view, open the bifurcation diagram and drag
its q line; the κ, β, r sliders; stale views marked after a change; a busy server (one worker,
two heavy views, then a slider move: the final readout is that of a direct API call at the
final q); the physical view's axes in ms and l/min. Screenshots go to the folder given as the
second argument.

Usage: python scripts/e2e_explorer.py PATH/TO/poppet OUT_DIR
"""
import json
import os
import subprocess
import sys
import time
import urllib.error
import urllib.request

from playwright.sync_api import sync_playwright

BIN, OUT = sys.argv[1], sys.argv[2]
os.makedirs(OUT, exist_ok=True)
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")


def fail(msg):
    print(f"e2e: FAIL: {msg}", flush=True)
    sys.exit(1)


def start(*extra):
    """A server on a free port; returns the process and its address."""
    proc = subprocess.Popen([BIN, "serve", "--port", "0", *extra], stdout=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    if "http://" not in line:
        fail(f"no address printed: {line!r}")
    return proc, "http://" + line.split("http://", 1)[1].split()[0]


def post(base, path, body):
    """A direct API call, asked again while the server answers busy (503)."""
    for _ in range(600):
        req = urllib.request.Request(base.rstrip("/") + path, data=json.dumps(body).encode(),
                                     headers={"content-type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=120) as r:
                return json.loads(r.read())
        except urllib.error.HTTPError as e:
            if e.code != 503:
                raise
            time.sleep(0.2)
    fail(f"{path} stayed busy")


def slide(page, name, value):
    page.locator(f"#{name}-slider").evaluate(
        f"el => {{ el.value = '{value}'; el.dispatchEvent(new Event('input', {{bubbles: true}})); }}"
    )


server = subprocess.Popen([BIN, "serve", "--port", "0"], stdout=subprocess.PIPE, text=True)
try:
    line = server.stdout.readline()
    if "http://" not in line:
        fail(f"no address printed: {line!r}")
    url = line.split("http://", 1)[1].split()[0]
    url = "http://" + url
    print("e2e: server at", url, flush=True)
    errors = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1200, "height": 1000})
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.goto(url)
        # The first simulation (q = 2, δ = 10) runs on load.
        page.wait_for_function("document.getElementById('regime').textContent.length > 0", timeout=20000)
        regime0 = page.inner_text("#regime")
        v0 = int(page.get_attribute("#ts-plot", "data-version"))
        png0 = page.evaluate("document.getElementById('ts-plot').toDataURL()")
        print("e2e: regime at q = 2:", regime0, flush=True)
        if "impacting orbit with 1 impact" not in regime0:
            fail(f"unexpected regime at q = 2, δ = 10: {regime0}")
        page.screenshot(path=os.path.join(OUT, "1-simulate-q2.png"))
        # Move δ to 20, then the q slider to 0.1: chatter with sticking.
        page.locator("#delta-slider").evaluate(
            "el => { el.value = '20'; el.dispatchEvent(new Event('input', {bubbles: true})); }"
        )
        t0 = time.time()
        page.locator("#q-slider").evaluate(
            "el => { el.value = '0.1'; el.dispatchEvent(new Event('input', {bubbles: true})); }"
        )
        page.wait_for_function(
            f"+document.getElementById('ts-plot').dataset.version > {v0} && "
            "document.getElementById('regime').textContent.includes('chatter')",
            timeout=20000,
        )
        print(f"e2e: slider to readout in {1000 * (time.time() - t0):.0f} ms", flush=True)
        regime1 = page.inner_text("#regime")
        png1 = page.evaluate("document.getElementById('ts-plot').toDataURL()")
        if png1 == png0:
            fail("the time series did not change when q moved")
        if page.input_value("#q-num") != "0.1":
            fail("the q field does not follow the slider")
        print("e2e: regime at q = 0.1:", regime1, flush=True)
        page.screenshot(path=os.path.join(OUT, "2-simulate-q0.1.png"))
        # Time single updates (t = 200): slider moved, request answered, plots redrawn.
        times = []
        for q in ["0.12", "0.14", "0.16", "0.18", "0.2"]:
            v = int(page.get_attribute("#ts-plot", "data-version"))
            t0 = time.time()
            page.locator("#q-slider").evaluate(
                f"el => {{ el.value = '{q}'; el.dispatchEvent(new Event('input', {{bubbles: true}})); }}"
            )
            page.wait_for_function(f"+document.getElementById('ts-plot').dataset.version > {v}", timeout=20000)
            # The page's own clock: from the input event to the end of the redraw.
            times.append(float(page.get_attribute("#ts-plot", "data-latency")))
            page.wait_for_timeout(100)
        times.sort()
        print(f"e2e: one update (t = 200) takes {times[2]:.0f} ms from input to redrawn plots (median of 5; min {times[0]:.0f}, max {times[-1]:.0f})", flush=True)
        # The chart: computed on opening, refined progressively.
        page.click("#tab-chart")
        page.wait_for_function("+document.getElementById('chart-canvas').dataset.ready >= 12", timeout=60000)
        page.screenshot(path=os.path.join(OUT, "3-chart.png"))
        box = page.locator("#chart-canvas").bounding_box()
        # Hovering reads out the point and its class (that of the map's cell there).
        page.mouse.move(box["x"] + 0.5 * box["width"], box["y"] + 0.5 * box["height"])
        page.wait_for_function("document.getElementById('chart-hover').textContent.includes('δ =')", timeout=5000)
        hover = page.inner_text("#chart-hover")
        cell = page.evaluate("""(() => { const d = window.poppet.state().chartData, t = document.getElementById('chart-hover').textContent;
            const m = /q = ([0-9.e+-]+), δ = ([0-9.e+-]+)/.exec(t); const q = +m[1], dl = +m[2];
            const near = (v, x) => v.reduce((b, w, i) => Math.abs(w - x) < Math.abs(v[b] - x) ? i : b, 0);
            return d.classes[near(d.delta, dl) * d.q.length + near(d.q, q)]; })()""")
        if cell not in hover:
            fail(f"the hover readout {hover!r} does not name the cell's class {cell!r}")
        print(f"e2e: chart hover: {hover}", flush=True)
        # Click in the middle of the plot area.
        page.mouse.click(box["x"] + 0.5 * box["width"], box["y"] + 0.5 * box["height"])
        page.wait_for_selector("#view-simulate.active", timeout=5000)
        q = float(page.input_value("#q-num"))
        d = float(page.input_value("#delta-num"))
        if not (0.05 < q < 12 and 1 < d < 20):
            fail(f"the click landed at q = {q}, δ = {d}, outside the chart")
        page.wait_for_function("document.getElementById('regime').textContent.length > 0", timeout=20000)
        print(f"e2e: chart click opened q = {q}, δ = {d}: {page.inner_text('#regime')}", flush=True)
        page.screenshot(path=os.path.join(OUT, "4-simulate-from-chart.png"))
        # Loading a chart's output files (read in the browser, no file path sent anywhere).
        files = os.path.join(OUT, "chart-files")
        subprocess.run([BIN, "chart", "--n", "6", "--quiet", "--out", files], check=True, capture_output=True)
        page.click("#tab-chart")
        page.set_input_files("#map-file", os.path.join(files, "map", "map.csv"))
        page.wait_for_function("document.getElementById('chart-status').textContent.includes('loaded a 6')", timeout=10000)
        page.set_input_files("#map-file", os.path.join(files, "curves.csv"))
        page.wait_for_function("document.getElementById('chart-status').textContent.includes('curves')", timeout=10000)
        print("e2e: loaded map.csv and curves.csv of poppet chart:", page.inner_text("#chart-status"), flush=True)
        page.screenshot(path=os.path.join(OUT, "4b-chart-loaded.png"))
        # The bifurcation diagram, and dragging its q line.
        page.click("#tab-diagram")
        page.wait_for_function("document.getElementById('diagram-canvas').dataset.ready === '1'", timeout=90000)
        page.screenshot(path=os.path.join(OUT, "5-diagram.png"))
        q_before = float(page.input_value("#q-num"))
        dbox = page.locator("#diagram-canvas").bounding_box()
        px = page.evaluate(
            "(() => { const c = document.getElementById('diagram-canvas'); "
            "const q = window.poppet.P.q; const lo = +document.getElementById('bq0').value, "
            "hi = +document.getElementById('bq1').value; return 62 + (q - lo) / (hi - lo) * (c._w - 74); })()"
        )
        y = dbox["y"] + 150
        page.mouse.move(dbox["x"] + px, y)
        page.mouse.down()
        page.mouse.move(dbox["x"] + px + 80, y, steps=5)
        page.mouse.up()
        q_after = float(page.input_value("#q-num"))
        if not q_after > q_before:
            fail(f"dragging the q line did not move q ({q_before} -> {q_after})")
        print(f"e2e: dragged q from {q_before} to {q_after}", flush=True)
        page.screenshot(path=os.path.join(OUT, "6-diagram-dragged.png"))
        # Every view's study file runs through `poppet run --check`; the exports download.
        for view, prefix in [("diagram", "diagram"), ("chart", "chart"), ("simulate", "sim")]:
            page.click(f"#tab-{view}")
            page.wait_for_timeout(1200)
            with page.expect_download() as dl:
                page.click(f"#{prefix}-study")
            path = os.path.join(OUT, f"study-{view}.toml")
            dl.value.save_as(path)
            chk = subprocess.run([BIN, "run", "--check", path], capture_output=True, text=True)
            if chk.returncode != 0:
                fail(f"the {view} view's study file does not check: {chk.stderr.strip()}")
            for kind in ["csv", "svg", "png"]:
                page.wait_for_timeout(1200)  # chromium throttles rapid successive downloads
                with page.expect_download() as dl:
                    page.click(f"#{prefix}-{kind}")
                path = os.path.join(OUT, f"export-{view}.{kind}")
                dl.value.save_as(path)
                if os.path.getsize(path) < 100:
                    fail(f"the {view} {kind} export is empty")
        print("e2e: study files and exports of the three views check", flush=True)
        # κ, β and r move the simulation too.
        page.click("#tab-simulate")
        for name, value in [("kappa", "0.6"), ("beta", "35"), ("r", "0.5")]:
            v = int(page.get_attribute("#ts-plot", "data-version"))
            slide(page, name, value)
            page.wait_for_function(f"+document.getElementById('ts-plot').dataset.version > {v}", timeout=20000)
            shown = page.evaluate(f"window.poppet.state().sim.params.{name}")
            if abs(shown - float(value)) > 1e-12:
                fail(f"the {name} slider did not reach the simulation ({shown})")
        print("e2e: the κ, β and r sliders reach the simulation", flush=True)
        # A bad initial state is one plain line, not a parser's message.
        page.fill("#y0-1", "abc")
        page.dispatch_event("#y0-1", "change")
        page.wait_for_function("document.getElementById('sim-stats').textContent.includes('not a number')", timeout=5000)
        msg = page.inner_text("#sim-stats")
        if "invalid type" in msg or "expected" in msg:
            fail(f"a raw message for a bad initial state: {msg!r}")
        page.fill("#y0-1", "")
        page.dispatch_event("#y0-1", "change")
        page.wait_for_function("!document.getElementById('sim-stats').classList.contains('error')", timeout=20000)
        print(f"e2e: a bad initial state reads: {msg}", flush=True)
        # Stale views: the diagram after a δ change, the chart after a κ change, marked.
        slide(page, "delta", "12")
        page.wait_for_function("document.getElementById('diagram-stale').classList.contains('on')", timeout=5000)
        note = page.inner_text("#diagram-stale")
        if "delta = 12" not in note:
            fail(f"the diagram's stale note does not name the change: {note!r}")
        page.click("#tab-chart")
        page.click("#chart-compute")
        page.wait_for_function("!document.getElementById('chart-stale').classList.contains('on') && "
                               "+document.getElementById('chart-canvas').dataset.ready >= 12", timeout=60000)
        page.click("#tab-simulate")
        slide(page, "kappa", "1.1")
        page.wait_for_function("document.getElementById('chart-stale').classList.contains('on')", timeout=5000)
        page.click("#tab-chart")
        page.screenshot(path=os.path.join(OUT, "7-chart-stale.png"))
        print("e2e: stale views marked:", note, "|", page.inner_text("#chart-stale"), flush=True)
        # The physical view: a valve file loaded, axes in ms and l/min in the exports.
        page.click("#tab-simulate")
        page.click("#units-panel summary")
        with open(os.path.join(os.path.dirname(__file__), "..", "examples", "hand-valve.toml")) as f:
            page.fill("#valve-text", f.read())
        v = int(page.get_attribute("#ts-plot", "data-version"))
        page.click("#valve-apply")
        page.wait_for_function("!document.getElementById('physical').disabled", timeout=10000)
        page.check("#physical")
        page.wait_for_timeout(1500)
        page.screenshot(path=os.path.join(OUT, "8-simulate-physical.png"))
        with page.expect_download() as dl:
            page.click("#sim-svg")
        path = os.path.join(OUT, "export-simulate-physical.svg")
        dl.value.save_as(path)
        svg = open(path, encoding="utf-8").read()
        for unit in ["ms", "bar", "mm"]:
            if unit not in svg:
                fail(f"the physical simulate export has no {unit} axis")
        print("e2e: the physical view's export is in ms, mm and bar", flush=True)
        # Exports carry the parameters and the key; the PNG is drawn at twice the size.
        for key_text in ["poppet, relief valve:", "impact", "sticking on the seat", "l/min"]:
            if key_text not in svg:
                fail(f"the simulate export lacks {key_text!r}")
        with page.expect_download() as dl:
            page.click("#sim-png")
        path = os.path.join(OUT, "export-simulate-physical.png")
        dl.value.save_as(path)
        with open(path, "rb") as f:
            head = f.read(24)
        png_w = int.from_bytes(head[16:20], "big")
        svg_w = int(svg.split('width="', 1)[1].split('"', 1)[0])
        if png_w != 2 * svg_w:
            fail(f"the PNG export is {png_w} px wide, not twice the figure's {svg_w}")
        print(f"e2e: exports carry parameters and key; PNG at 2x ({png_w} px)", flush=True)
        # Events visible: chatter at q = 0.1, δ = 20, zoomed by a drag on the time series;
        # the transient dropped with "show from"; the impact map filled.
        page.uncheck("#physical")
        slide(page, "kappa", "1.25"); slide(page, "beta", "20"); slide(page, "r", "0.8")
        slide(page, "delta", "20")
        v = int(page.get_attribute("#ts-plot", "data-version"))
        slide(page, "q", "0.1")
        page.wait_for_function(f"+document.getElementById('ts-plot').dataset.version > {v} && "
                               "document.getElementById('regime').textContent.includes('chatter')", timeout=20000)
        box = page.locator("#ts-plot").bounding_box()
        v = int(page.get_attribute("#ts-plot", "data-version"))
        page.mouse.move(box["x"] + 0.30 * box["width"], box["y"] + 100)
        page.mouse.down()
        page.mouse.move(box["x"] + 0.36 * box["width"], box["y"] + 100, steps=5)
        page.mouse.up()
        page.wait_for_function(f"+document.getElementById('ts-plot').dataset.version > {v}", timeout=20000)
        w = page.evaluate("window.poppet.state().sim.window")
        if not w or not (0 < w[0] < w[1] < 200) or w[1] - w[0] > 40:
            fail(f"the drag did not zoom the time series: window {w}")
        orange = page.evaluate("""(() => { const c = document.getElementById('ts-plot'), g = c.getContext('2d');
            const d = g.getImageData(0, 0, c.width, c.height / 2).data; let n = 0;
            for (let i = 0; i < d.length; i += 4) if (d[i] > 240 && Math.abs(d[i + 1] - 159) < 20 && d[i + 2] < 60) n++;
            return n; })()""")
        if orange < 20:
            fail(f"no chatter marker visible in the zoomed window {w} ({orange} orange pixels)")
        page.screenshot(path=os.path.join(OUT, "10-simulate-zoomed-chatter.png"))
        page.click("#zoom-reset")
        page.fill("#t-from", "100")
        page.dispatch_event("#t-from", "change")
        page.wait_for_function("(window.poppet.state().sim.window || [0])[0] === 100", timeout=20000)
        st = page.evaluate("(() => { const s = window.poppet.state().sim; return [s.window, Math.min(...s.t)]; })()")
        if st[0] != [100, 200] or st[1] < 100:
            fail(f"show from t = 100 did not drop the transient: {st}")
        hits = page.evaluate("(document.getElementById('impact-map')._ops || []).filter(o => o.t === 'dots').reduce((n, o) => n + o.pts.length, 0)")
        if hits < 10:
            fail(f"the impact map shows {hits} impacts")
        print(f"e2e: zoom {w[0]:.1f} to {w[1]:.1f} shows chatter ({orange} px); transient dropped; impact map of {hits} impacts", flush=True)
        page.fill("#t-from", "0")
        page.dispatch_event("#t-from", "change")
        # The oil valve's diagram study file, with its valve file beside it, runs.
        page.fill("#valve-text", open(os.path.join(os.path.dirname(__file__), "..", "examples", "oil-valve.toml")).read())
        page.click("#valve-apply")
        page.wait_for_timeout(800)
        page.click("#tab-diagram")
        page.click("#diagram-compute")
        page.wait_for_function("document.getElementById('diagram-status').textContent.startsWith('computed')", timeout=90000)
        page.check("#physical")
        page.wait_for_timeout(500)
        page.screenshot(path=os.path.join(OUT, "11-diagram-oil-physical.png"))
        run_dir = os.path.join(OUT, "oil-study")
        os.makedirs(run_dir, exist_ok=True)
        got = []
        page.on("download", lambda d: got.append(d))
        page.click("#diagram-study")
        for _ in range(50):
            if len(got) >= 2:
                break
            page.wait_for_timeout(100)
        if len(got) != 2:
            fail(f"the study file of a physical valve came with {len(got) - 1} valve files")
        for d in got:
            d.save_as(os.path.join(run_dir, d.suggested_filename))
        valve_name = got[1].suggested_filename
        res = subprocess.run([os.path.abspath(BIN), "run", "study.toml"], cwd=run_dir, capture_output=True, text=True)
        if res.returncode != 0:
            fail(f"the oil valve's diagram study file fails: {res.stderr.strip()}")
        print(f"e2e: the oil valve's diagram study file runs ({valve_name} beside it)", flush=True)
        browser.close()

        # High-DPI and a narrow window: canvases drawn at the pixel density, nothing wider
        # than a 700 px window.
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 700, "height": 1000}, device_scale_factor=2)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(url)
        page.wait_for_function("document.getElementById('regime').textContent.length > 0", timeout=20000)
        dims = page.evaluate("(() => { const c = document.getElementById('ts-plot'); return [c.width, c._w, document.documentElement.scrollWidth]; })()")
        if dims[0] != 2 * dims[1]:
            fail(f"the canvas is not drawn at the pixel density 2: {dims}")
        if dims[2] > 700:
            fail(f"the page is {dims[2]} px wide in a 700 px window")
        page.screenshot(path=os.path.join(OUT, "12-narrow-hidpi.png"), full_page=True)
        print(f"e2e: high-DPI canvas {dims[0]} px for {dims[1]} logical; page {dims[2]} px wide in 700", flush=True)
        browser.close()

    # A busy server: one worker; the chart and the diagram, then a slider move. The readout
    # must end at the answer of a direct call at the final q.
    busy, burl = start("--workers", "1")
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
            page = browser.new_page(viewport={"width": 1200, "height": 1000})
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(burl)
            page.wait_for_function("document.getElementById('regime').textContent.length > 0", timeout=20000)
            page.click("#tab-chart")
            page.wait_for_timeout(100)
            page.click("#tab-diagram")
            page.wait_for_timeout(100)
            page.click("#tab-simulate")
            for q in ["3.1", "3.3", "3.5"]:
                slide(page, "q", q)
                page.wait_for_timeout(50)
            page.wait_for_function("window.poppet.state().sim && window.poppet.state().sim.params.q === 3.5 && "
                                   "!document.getElementById('sim-stale').classList.contains('on')", timeout=120000)
            want = post(burl, "/api/simulate", {"q": 3.5, "delta": 10, "kappa": 1.25, "beta": 20, "r": 0.8,
                                                "t_end": 200, "samples": 2000})
            got = page.inner_text("#regime")
            busy_answers = page.evaluate("window.poppet.state().busyAnswers")
            if busy_answers == 0:
                fail("the busy path was not exercised (no 503 answer seen by the page)")
            if got != want["regime"]["label"]:
                fail(f"after the busy server the readout is {got!r}, a direct call says {want['regime']['label']!r}")
            page.screenshot(path=os.path.join(OUT, "9-busy-settled.png"))
            print(f"e2e: busy server ({busy_answers} busy answers asked again): the readout settled at q = 3.5 on {got!r}", flush=True)
            browser.close()
    finally:
        busy.terminate()
        busy.wait(timeout=10)
    if errors:
        fail("browser errors: " + "; ".join(errors))
    print("e2e: 1 passed, 0 failed", flush=True)
finally:
    server.terminate()
    server.wait(timeout=10)
