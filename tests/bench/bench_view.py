#!/usr/bin/python3
"""exshade-view benchmark: GET /render latency from a script (one client, keep-alive, and 8 at
once), start to the first image painted in a browser, a control change to the new image painted
(frame-level: exaggeration, light, camera; scene-level: shading, tf, with the server's scene
build), frames per second of an orbit drag, and the server's memory against one exshade-render
process's. Prints a markdown report on stdout.

    /usr/bin/python3 tests/bench/bench_view.py BUILD_DIR STACK.vdb [--rounds N]

Each round starts a fresh server and measures everything once (the figures interleaved, as
bench_render.py does, so drift on a shared machine hits all alike); a figure is the median over
all its samples of all rounds, with min and max. The browser is headless Chromium driven by
python3-selenium (Debian's /usr/bin/chromium and /usr/bin/chromedriver); it is started once,
before the first round, so start-to-paint does not count the browser's own start. Browser timings
are taken in the page (performance.now() from the control change to the MutationObserver callback
of #status's data-frame), beside the page's own request-to-paint time (data-ms)."""
import argparse, http.client, math, os, re, select, signal, subprocess, sys, tempfile, threading, time, urllib.parse
sys.path.insert(0, os.path.dirname(__file__))
from common import machine, median

RES = "512,512"
CHANGES = 11        # control changes of each kind per round
SCRIPT_RENDERS = 11  # single-client renders per round
CLIENTS, PER_CLIENT = 8, 5
DRAG_SECONDS = 3.0
CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"


def die(msg):
    sys.exit("bench_view: " + msg)


def cpu_model():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


def proc_status(pid):
    """VmRSS, VmHWM (bytes) and Threads of a process, or None once it is gone."""
    try:
        text = open("/proc/%d/status" % pid).read()
    except OSError:
        return None
    out = {}
    for key in ("VmRSS", "VmHWM"):
        m = re.search(r"^%s:\s+(\d+) kB" % key, text, re.M)
        out[key] = int(m.group(1)) << 10 if m else 0
    m = re.search(r"^Threads:\s+(\d+)", text, re.M)
    out["Threads"] = int(m.group(1)) if m else 0
    return out


class Viewer:
    """One exshade-view process: started with Popen, ready once it prints its URL."""

    def __init__(self, build, stack):
        self.cmd = [os.path.join(build, "bin", "exshade-view"), stack, "--port", "0"]
        self.err = tempfile.TemporaryFile()
        self.t_popen = time.time()
        self.proc = subprocess.Popen(self.cmd, stdout=subprocess.PIPE, stderr=self.err, stdin=subprocess.DEVNULL)
        ready, _, _ = select.select([self.proc.stdout], [], [], 120)
        line = self.proc.stdout.readline().decode("utf-8", "replace").strip() if ready else "(nothing within 120 s)"
        self.t_ready = time.time()
        m = re.search(r"http://\S+", line)
        if not m:
            self.kill()
            self.err.seek(0)
            die("the server printed %r, not its URL\n%s" % (line, self.err.read().decode("utf-8", "replace")[-3000:]))
        self.url = m.group(0)
        u = urllib.parse.urlsplit(self.url)
        self.host, self.port = u.hostname, u.port
        self.token = urllib.parse.parse_qs(u.query)["token"][0]
        threading.Thread(target=lambda: [None for _ in self.proc.stdout], daemon=True).start()  # drain

    def status(self):
        return proc_status(self.proc.pid)

    def stop(self):
        if self.proc.poll() is not None:
            return "exited before the stop (%d)" % self.proc.returncode
        self.proc.send_signal(signal.SIGINT)
        try:
            rc = self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.kill()
            return "did not stop within 10 s of SIGINT (killed)"
        return None if rc == 0 else "exited %d on SIGINT" % rc

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


def get(conn, path):
    """(status, headers lower-case, body bytes, seconds) of a GET on a keep-alive connection."""
    t0 = time.perf_counter()
    conn.request("GET", path)
    r = conn.getresponse()
    body = r.read()
    return r.status, {k.lower(): v for k, v in r.getheaders()}, body, time.perf_counter() - t0


def render_path(v, params):
    return "/render?" + urllib.parse.urlencode(list(params) + [("token", v.token)], safe=",")


# ---------------------------------------------------------------------------- the HTTP figures

def script_latency(v, n, az0):
    """n renders at 512x512 on one keep-alive connection, each a new azimuth (a new frame of the
    Scene), after one not counted: (round-trip seconds, X-Render-Seconds)."""
    conn = http.client.HTTPConnection(v.host, v.port, timeout=60)
    rt, server = [], []
    try:
        for i in range(n + 1):
            s, h, b, t = get(conn, render_path(v, [("res", RES), ("azimuth", "%g" % (az0 + 7 * i))]))
            if s != 200 or b[:8] != b"\x89PNG\r\n\x1a\n":
                die("GET /render answered %d: %r" % (s, b[:200]))
            if i:
                rt.append(t)
                if "x-render-seconds" in h:
                    server.append(float(h["x-render-seconds"]))
    finally:
        conn.close()
    return rt, server


def many_clients(v, az0):
    """CLIENTS threads, each PER_CLIENT renders at 512x512 on its own keep-alive connection, all at
    once: (wall seconds, per-request seconds, statuses)."""
    times, statuses, lock = [], [], threading.Lock()
    go = threading.Barrier(CLIENTS + 1)

    def client(k):
        conn = http.client.HTTPConnection(v.host, v.port, timeout=120)
        conn.connect()
        go.wait()
        try:
            for i in range(PER_CLIENT):
                try:
                    s, h, b, t = get(conn, render_path(v, [("res", RES), ("azimuth", "%g" % (az0 + 3 * k + 30 * i))]))
                    ok = s == 200 and b[:8] == b"\x89PNG\r\n\x1a\n"
                except (OSError, http.client.HTTPException) as e:
                    s, t, ok = "error %s" % type(e).__name__, 0.0, False
                    conn.close()
                    conn = http.client.HTTPConnection(v.host, v.port, timeout=120)
                with lock:
                    statuses.append(s if ok or s != 200 else "bad image")
                    if ok:
                        times.append(t)
        finally:
            conn.close()

    threads = [threading.Thread(target=client, args=(k,)) for k in range(CLIENTS)]
    for t in threads:
        t.start()
    go.wait()
    t0 = time.perf_counter()
    for t in threads:
        t.join()
    return time.perf_counter() - t0, times, statuses


def scene_builds(v, changes):
    """Direct GET /render at 512x512 with each scene-level change in turn (each builds a Scene):
    [(change, X-Scene-Seconds or None, X-Render-Seconds or None, round trip)]."""
    conn = http.client.HTTPConnection(v.host, v.port, timeout=60)
    out = []
    try:
        for name, params in changes:
            s, h, b, t = get(conn, render_path(v, [("res", RES)] + params))
            if s != 200:
                die("GET /render (%s) answered %d: %r" % (name, s, b[:200]))
            sc = float(h["x-scene-seconds"]) if "x-scene-seconds" in h else None
            rs = float(h["x-render-seconds"]) if "x-render-seconds" in h else None
            out.append((name, sc, rs, t))
    finally:
        conn.close()
    return out


def render_tool_peak(build, stack):
    """Peak RSS (bytes) of one `exshade-render STACK -o X.exr` process: /usr/bin/time -v if
    installed, else a thread polling /proc's VmHWM."""
    out = os.path.join(tempfile.gettempdir(), "bench_view.exr")
    cmd = [os.path.join(build, "bin", "exshade-render"), stack, "-o", out]
    try:
        if os.path.exists("/usr/bin/time"):
            p = subprocess.run(["/usr/bin/time", "-v"] + cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            if p.returncode != 0:
                die("%s failed (%d):\n%s" % (" ".join(cmd), p.returncode, p.stderr[-3000:]))
            m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr)
            if m:
                return int(m.group(1)) << 10, "/usr/bin/time -v " + " ".join(cmd)
        peak = [0]
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        while p.poll() is None:
            st = proc_status(p.pid)
            if st:
                peak[0] = max(peak[0], st["VmHWM"], st["VmRSS"])
            time.sleep(0.005)
        if p.returncode != 0:
            die("%s failed (%d)" % (" ".join(cmd), p.returncode))
        return peak[0], " ".join(cmd) + " (VmHWM polled)"
    finally:
        if os.path.exists(out):
            os.remove(out)


# ---------------------------------------------------------------------------- the browser

WAIT_IDLE_JS = """
const [quiet, timeout, done] = [arguments[0], arguments[1], arguments[arguments.length - 1]];
const st = document.getElementById('status');
if (!st) { done('no #status'); return; }
let last = st.dataset.frame, since = performance.now();
const t0 = since;
const iv = setInterval(() => {
  const f = st.dataset.frame;
  if (f !== last) { last = f; since = performance.now(); }
  if (st.dataset.rest === '1' && Number(f) >= 1 && performance.now() - since >= quiet) { clearInterval(iv); done('ok'); }
  else if (performance.now() - t0 > timeout) { clearInterval(iv); done('timeout: frame ' + f + ' rest ' + st.dataset.rest); }
}, 10);
"""

# arguments: the action (a function body), the timeout in ms. Resolves at the first paint of a
# full-resolution frame of the new state: data-frame grown, data-rest "1", data-query not the one
# before the change.
CHANGE_JS = """
const [action, timeout, done] = [arguments[0], arguments[1], arguments[arguments.length - 1]];
const st = document.getElementById('status');
const f0 = Number(st.dataset.frame), q0 = st.dataset.query;
let previews = 0, finished = false;
const finish = (r) => { if (finished) return; finished = true; obs.disconnect(); clearTimeout(timer); done(r); };
const obs = new MutationObserver(() => {
  const f = Number(st.dataset.frame);
  if (f <= f0) return;
  if (st.dataset.rest === '1' && st.dataset.query !== q0)
    finish({ms: performance.now() - t0, page_ms: Number(st.dataset.ms), query: st.dataset.query, previews: f - f0 - 1});
});
obs.observe(st, {attributes: true, attributeFilter: ['data-frame', 'data-rest', 'data-query']});
const timer = setTimeout(() => finish({timeout: true, frame: st.dataset.frame, rest: st.dataset.rest,
                                      query: st.dataset.query, error: (document.getElementById('error') || {}).textContent}), timeout);
const t0 = performance.now();
try { new Function(action)(); } catch (e) { finish({error: 'the action threw: ' + e}); }
"""

SET_JS = """
const el = document.getElementById(%r);
el.value = %r;
%s
"""
INPUT_CHANGE = "el.dispatchEvent(new Event('input', {bubbles: true})); el.dispatchEvent(new Event('change', {bubbles: true}));"
CHANGE_ONLY = "el.dispatchEvent(new Event('change', {bubbles: true}));"

# the paints of the page, recorded from now on (for the drag)
RECORD_JS = """
window.__paints = [];
window.__drag = {};
const st = document.getElementById('status');
if (window.__paintObs) window.__paintObs.disconnect();
window.__paintObs = new MutationObserver(() => {
  const f = Number(st.dataset.frame), p = window.__paints;
  if (!p.length || p[p.length - 1].f !== f) p.push({t: performance.now(), f, rest: st.dataset.rest, q: st.dataset.query, ms: Number(st.dataset.ms)});
});
window.__paintObs.observe(st, {attributes: true, attributeFilter: ['data-frame']});
const c = document.getElementById('image');
c.addEventListener('pointerdown', () => { window.__drag.down = performance.now(); }, {capture: true, once: true});
c.addEventListener('pointerup', () => { window.__drag.up = performance.now(); }, {capture: true, once: true});
"""

# at document start: the wall-clock time (ms since the epoch) of the first paint
FIRST_PAINT_JS = """
(() => {
  const obs = new MutationObserver(() => {
    const st = document.getElementById('status');
    if (st && Number(st.dataset.frame) >= 1 && !window.__firstPaint) { window.__firstPaint = Date.now(); obs.disconnect(); }
  });
  obs.observe(document, {attributes: true, subtree: true, childList: true, attributeFilter: ['data-frame']});
})();
"""


class Browser:
    def __init__(self):
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
        opts = webdriver.ChromeOptions()
        opts.binary_location = CHROMIUM
        for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000"):
            opts.add_argument(a)
        self.driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
        self.driver.set_script_timeout(60)
        self.driver.set_page_load_timeout(60)
        self.driver.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": FIRST_PAINT_JS})
        self.version = self.driver.capabilities.get("browserVersion", "?")

    def quit(self):
        try:
            self.driver.quit()
        except Exception:
            pass

    def js(self, script, *args):
        return self.driver.execute_script(script, *args)

    def open(self, v):
        """Loads the server's page; returns (seconds from Popen to the URL printed, to the page's
        load event, to the first image painted)."""
        self.driver.get(v.url)
        t_loaded = time.time()
        deadline = time.time() + 60
        while True:
            fp = self.js("return window.__firstPaint || null;")
            if fp:
                break
            if time.time() > deadline:
                die("no image painted within 60 s of the page's load (#status: %r; #error: %r)" % (
                    self.js("const s = document.getElementById('status'); return s ? s.outerHTML : null;"),
                    self.js("const e = document.getElementById('error'); return e ? e.textContent : null;")))
            time.sleep(0.01)
        return v.t_ready - v.t_popen, t_loaded - v.t_popen, fp / 1000.0 - v.t_popen

    def idle(self, quiet_ms=300, timeout_ms=30000):
        r = self.driver.execute_async_script(WAIT_IDLE_JS, quiet_ms, timeout_ms)
        if r != "ok":
            die("the page did not come to rest: %s" % r)

    def has(self, el_id):
        return bool(self.js("return !!document.getElementById(arguments[0]);", el_id))

    def value(self, el_id):
        return self.js("const e = document.getElementById(arguments[0]); return e ? e.value : null;", el_id)

    def change(self, action, timeout_ms=20000):
        """Rests, then runs action (JS) and waits for the full-resolution frame of the new state."""
        self.idle()
        r = self.driver.execute_async_script(CHANGE_JS, action, timeout_ms)
        if not isinstance(r, dict) or r.get("timeout") or r.get("error"):
            die("a control change did not paint: action %s -> %r" % (action.strip()[:200], r))
        return r

    def drag(self, seconds):
        """Drags across #image with CDP mouse events at about 60 Hz: (frames painted while the
        button was down, seconds it was down, preview queries seen, page ms of those frames)."""
        self.idle()
        rect = self.js("const r = document.getElementById('image').getBoundingClientRect(); return [r.left, r.top, r.width, r.height];")
        cx, cy = rect[0] + rect[2] / 2, rect[1] + rect[3] / 2
        ax, ay = min(150, rect[2] * 0.3), min(40, rect[3] * 0.1)
        self.js(RECORD_JS)
        cdp = self.driver.execute_cdp_cmd

        def at(t):
            return cx + ax * math.sin(2 * math.pi * t / 1.5), cy + ay * math.sin(2 * math.pi * t / 3.0)

        x, y = at(0)
        cdp("Input.dispatchMouseEvent", {"type": "mouseMoved", "x": x, "y": y})
        cdp("Input.dispatchMouseEvent", {"type": "mousePressed", "x": x, "y": y, "button": "left", "buttons": 1, "clickCount": 1})
        t0 = time.perf_counter()
        while True:
            t = time.perf_counter() - t0
            if t >= seconds:
                break
            x, y = at(t)
            cdp("Input.dispatchMouseEvent", {"type": "mouseMoved", "x": x, "y": y, "button": "left", "buttons": 1})
            time.sleep(max(0.0, 1 / 60 - (time.perf_counter() - t0 - t)))
        cdp("Input.dispatchMouseEvent", {"type": "mouseReleased", "x": x, "y": y, "button": "left", "buttons": 0, "clickCount": 1})
        self.idle()
        d = self.js("return [window.__drag, window.__paints];")
        drag, paints = d
        if not drag or "down" not in drag or "up" not in drag:
            die("the drag did not reach #image (pointer events %r)" % drag)
        during = [p for p in paints if drag["down"] <= p["t"] <= drag["up"]]
        held = (drag["up"] - drag["down"]) / 1000.0
        res = sorted({dict(urllib.parse.parse_qsl(p["q"])).get("res", "?") for p in during})
        return len(during), held, res, [p["ms"] for p in during if p["rest"] != "1"]


# ---------------------------------------------------------------------------- one round

def exaggeration_values(current):
    seq = ["2", "3", "4.5", "6", "2.5", "5", "3.5", "8", "1.5", "7", "4", "5.5", "2.25"]
    out, prev = [], current
    for i in range(CHANGES):
        v = seq[i % len(seq)]
        if v == prev:
            v = seq[(i + 5) % len(seq)]
        out.append(v)
        prev = v
    return out


def light_values():
    return ["%.3f,%.3f,0.8" % (math.cos(math.radians(40 + 33 * i)), math.sin(math.radians(40 + 33 * i))) for i in range(CHANGES)]


def one_round(k, args, br, fig, notes):
    v = Viewer(args.build, args.stack)
    try:
        if br:
            ready, loaded, painted = br.open(v)
            fig["start: URL printed"].append(ready)
            fig["start: page loaded"].append(loaded)
            fig["start: first image painted"].append(painted)
            br.idle()
        rt, srv = script_latency(v, SCRIPT_RENDERS, 10 * k)
        fig["script: GET /render"] += rt
        fig["script: server render (X-Render-Seconds)"] += srv
        wall, times, statuses = many_clients(v, 10 * k)
        fig["8 clients: wall"].append(wall)
        fig["8 clients: per request"] += times
        fig["8 clients: answered 200"].append(sum(1 for s in statuses if s == 200))
        bad = [s for s in statuses if s != 200]
        if bad:
            notes.append("round %d, 8 clients: %d of %d not 200: %s" % (k + 1, len(bad), len(statuses), bad[:8]))

        if br:
            # frame-level controls
            if br.has("opt-exaggeration"):
                for val in exaggeration_values(br.value("opt-exaggeration")):
                    r = br.change(SET_JS % ("opt-exaggeration", val, INPUT_CHANGE))
                    fig["change: exaggeration"].append(r["ms"] / 1e3)
                    fig["change: exaggeration (page data-ms)"].append(r["page_ms"] / 1e3)
            if br.has("opt-light"):
                for val in light_values():
                    r = br.change(SET_JS % ("opt-light", val, CHANGE_ONLY))
                    fig["change: light"].append(r["ms"] / 1e3)
                    fig["change: light (page data-ms)"].append(r["page_ms"] / 1e3)
            views = br.js("return Array.from(document.querySelectorAll('[id^=\"view-\"]')).map(e => e.id);") or []
            order = [x for x in ("view-superior", "view-left", "view-anterior", "view-right", "view-posterior", "view-inferior")
                     if x in views] + sorted(x for x in views if x not in ("view-superior", "view-left", "view-anterior",
                                                                            "view-right", "view-posterior", "view-inferior"))
            if len(order) >= 2:
                for i in range(CHANGES):
                    r = br.change("document.getElementById(%r).click();" % order[i % len(order)])
                    fig["change: camera (view button)"].append(r["ms"] / 1e3)
                    fig["change: camera (page data-ms)"].append(r["page_ms"] / 1e3)
            elif br.has("opt-azimuth"):
                if k == 0:
                    notes.append("no view buttons (the stack is not anatomical): the camera change is #opt-azimuth")
                for i in range(CHANGES):
                    r = br.change(SET_JS % ("opt-azimuth", str(20 + 25 * i), CHANGE_ONLY))
                    fig["change: camera (azimuth)"].append(r["ms"] / 1e3)
                    fig["change: camera (page data-ms)"].append(r["page_ms"] / 1e3)
            # scene-level controls
            if br.has("opt-shading"):
                first = br.value("opt-shading") or "exaggerated"
                back = first if first != "lit" else "exaggerated"
                for val in ("lit", back, "lit", back):
                    r = br.change(SET_JS % ("opt-shading", val, CHANGE_ONLY))
                    fig["scene: shading (browser)"].append(r["ms"] / 1e3)
            if br.has("opt-tf"):
                first = br.value("opt-tf") or "auto"
                other = "mri-brain" if first != "mri-brain" else "auto"
                for val in (other, first, other, first):
                    r = br.change(SET_JS % ("opt-tf", val, CHANGE_ONLY))
                    fig["scene: tf (browser)"].append(r["ms"] / 1e3)
            # the orbit drag
            n, held, res, ms = br.drag(DRAG_SECONDS)
            fig["drag: frames per second"].append(n / held if held > 0 else 0.0)
            fig["drag: preview request to paint (page data-ms)"] += [x / 1e3 for x in ms]
            if k == 0:
                notes.append("drag: %d frames in %.2f s held, at res %s" % (n, held, ", ".join(res)))

        # the server's own scene build, by direct requests
        for name, sc, rs, t in scene_builds(v, [("shading lit", [("shading", "lit")]),
                                                ("shading exaggerated", [("shading", "exaggerated")]),
                                                ("tf mri-brain", [("tf", "mri-brain")]),
                                                ("tf auto", [("tf", "auto")])]):
            kind = "shading" if name.startswith("shading") else "tf"
            fig["scene: %s, GET /render" % kind].append(t)
            if sc is not None:
                fig["scene: %s, X-Scene-Seconds" % kind].append(sc)
        st = v.status()
        if st:
            fig["server VmRSS after the runs"].append(st["VmRSS"])
            fig["server VmHWM"].append(st["VmHWM"])
            fig["server threads"].append(st["Threads"])
    finally:
        err = v.stop()
        if err:
            notes.append("round %d: the server %s" % (k + 1, err))
    peak, how = render_tool_peak(args.build, args.stack)
    fig["exshade-render peak RSS"].append(peak)
    fig["_render_cmd"] = how


# ---------------------------------------------------------------------------- the report

ROWS = [
    # figure, unit, how, target (op, value) or None
    ("script: GET /render", "ms", "one client, http.client keep-alive, 512x512 PNG, a new azimuth each, %d a round" % SCRIPT_RENDERS, ("<=", 0.100)),
    ("script: server render (X-Render-Seconds)", "ms", "the server's render time of those", None),
    ("8 clients: wall", "s", "%d threads x %d renders at 512x512 at once, own keep-alive connections" % (CLIENTS, PER_CLIENT), None),
    ("8 clients: per request", "ms", "the same, each request's round trip (waiting included)", None),
    ("8 clients: answered 200", "", "of %d" % (CLIENTS * PER_CLIENT), ("==", CLIENTS * PER_CLIENT)),
    ("start: URL printed", "s", "Popen of exshade-view to its URL line (stack loaded)", None),
    ("start: page loaded", "s", "Popen to the page's load event (driver.get returned)", None),
    ("start: first image painted", "s", "Popen to #status data-frame >= 1 (Date.now() in the page)", ("<=", 1.5)),
    ("change: exaggeration", "ms", "#opt-exaggeration set, input+change, to the new 512x512 frame painted", ("<=", 0.120)),
    ("change: exaggeration (page data-ms)", "ms", "the page's own request-to-paint of that frame", None),
    ("change: light", "ms", "#opt-light set, change, to painted", ("<=", 0.120)),
    ("change: light (page data-ms)", "ms", "the page's request-to-paint", None),
    ("change: camera (view button)", "ms", "a #view-NAME click (/api/camera, then the frame) to painted", ("<=", 0.120)),
    ("change: camera (azimuth)", "ms", "#opt-azimuth set, change (/api/camera, then the frame) to painted", ("<=", 0.120)),
    ("change: camera (page data-ms)", "ms", "the page's request-to-paint of the frame", None),
    ("scene: shading (browser)", "ms", "#opt-shading lit <-> back, change, to painted (a Scene build each)", None),
    ("scene: tf (browser)", "ms", "#opt-tf mri-brain <-> back, change, to painted (a Scene build each)", None),
    ("scene: shading, GET /render", "ms", "direct GET /render 512x512, shading lit then exaggerated", None),
    ("scene: shading, X-Scene-Seconds", "ms", "the server's Scene build of those (response header)", None),
    ("scene: tf, GET /render", "ms", "direct GET /render 512x512, tf mri-brain then auto", None),
    ("scene: tf, X-Scene-Seconds", "ms", "the server's Scene build of those", None),
    ("drag: frames per second", "/s", "CDP mouse drag across #image at 60 Hz for %.0f s: frames painted while held" % DRAG_SECONDS, (">=", 15)),
    ("drag: preview request to paint (page data-ms)", "ms", "the page's request-to-paint of the drag's preview frames", None),
    ("server threads", "", "/proc/PID/status Threads after the runs", None),
    ("server VmRSS after the runs", "MB", "/proc/PID/status", None),
    ("server VmHWM", "MB", "/proc/PID/status: the server's peak", None),
    ("exshade-render peak RSS", "MB", "one exshade-render STACK -o X.exr (512x512, defaults)", None),
]


def shown(x, unit):
    if unit == "ms":
        return "%.1f" % (x * 1e3)
    if unit == "MB":
        return "%.1f" % (x / 2**20)
    if unit in ("", "/s") and float(x).is_integer():
        return "%d" % x
    if unit == "/s":
        return "%.1f" % x
    return "%.3f" % x


def met(value, target, unit):
    op, t = target
    ok = {"<=": value <= t, ">=": value >= t, "==": value == t}[op]
    return ("yes" if ok else "**no**") + " (%s %s)" % (op, shown(t, unit))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("build")
    ap.add_argument("stack")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--no-browser", action="store_true", help="the HTTP figures only")
    args = ap.parse_args()
    exe = os.path.join(args.build, "bin", "exshade-view")
    for p in (exe, os.path.join(args.build, "bin", "exshade-render"), args.stack):
        if not os.path.exists(p):
            die("no %s" % p)

    notes, br = [], None
    try:
        if args.no_browser:
            raise ImportError("--no-browser")
        import selenium
        if not (os.path.exists(CHROMIUM) and os.path.exists(CHROMEDRIVER)):
            raise ImportError("no %s or %s" % (CHROMIUM, CHROMEDRIVER))
        br = Browser()
        notes.append("browser: Chromium %s headless (selenium %s), started before the rounds" % (br.version, selenium.__version__))
    except Exception as e:  # no browser: the HTTP figures alone
        notes.append("no browser figures: %s: %s" % (type(e).__name__, str(e).splitlines()[0] if str(e) else ""))
        br = None

    fig = {row[0]: [] for row in ROWS}
    t0 = time.time()
    try:
        for k in range(args.rounds):
            one_round(k, args, br, fig, notes)
            print("round %d of %d done (%.0f s)" % (k + 1, args.rounds, time.time() - t0), file=sys.stderr)
    finally:
        if br:
            br.quit()
    render_cmd = fig.pop("_render_cmd", "exshade-render")

    print("# exshade-view benchmark\n")
    print("Command: `/usr/bin/python3 tests/bench/bench_view.py %s %s --rounds %d`; stack `%s`; %d rounds, each a fresh "
          "`exshade-view STACK --port 0` (default threads: all cores), figures interleaved; median (min-max) over all "
          "samples of all rounds." % (args.build, args.stack, args.rounds, os.path.basename(args.stack), args.rounds))
    print("Machine: %s; nproc %d; CPU %s.\n" % (machine(), os.cpu_count(), cpu_model()))
    print("| figure | how | n | median | min | max | target |")
    print("|---|---|---|---|---|---|---|")
    for name, unit, how, target in ROWS:
        xs = fig.get(name) or []
        if not xs:
            continue
        m = median(xs)
        label = name + (" (%s)" % unit if unit else "")
        print("| %s | %s | %d | %s | %s | %s | %s |" % (label, how, len(xs), shown(m, unit), shown(min(xs), unit),
                                                      shown(max(xs), unit), met(m, target, unit) if target else ""))
    hwm, peak = fig["server VmHWM"], fig["exshade-render peak RSS"]
    if hwm and peak:
        ratio = median(hwm) / median(peak)
        rss = median(fig["server VmRSS after the runs"])
        print("\nMemory: the server's peak (VmHWM) %.1f MB against the peak of `%s`, %.1f MB: **%.2fx** (target <= 1.5x: "
              "%s); its VmRSS after the runs %.1f MB: %.2fx." % (median(hwm) / 2**20, render_cmd, median(peak) / 2**20, ratio,
                                                               "yes" if ratio <= 1.5 else "**no**", rss / 2**20, rss / median(peak)))
    if fig["server threads"]:
        print("Threads: the server renders with its default `--threads 0`, all %d cores; its process has %d threads after "
              "the runs (/proc/PID/status: HTTP handlers, the render worker, render threads, the signal thread)." % (
                  os.cpu_count(), median(fig["server threads"])))
    for n in notes:
        print("- " + n)
    print("\nTotal %.0f s." % (time.time() - t0))


if __name__ == "__main__":
    main()
