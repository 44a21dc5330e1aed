#!/usr/bin/env python3
"""exshade-view's page in a real browser (headless Chromium through Selenium): starts the server on
a stack, opens the address it prints and checks, waiting on the page's #status (data-frame counts
paints, data-rest is 1 when the full-resolution frame of the current state is shown):

  - the bad requests: /render?exaggeration=abc with the token is a 400 whose one line names
    --exaggeration, without the token a 403;
  - the first image arrives, at the resolution asked for, and the token is gone from the
    address bar;
  - moving a slider (exaggeration) changes the image and the query;
  - dragging on the image orbits: quarter-resolution previews while the mouse is held, then the
    full resolution; the image changes, the eye moves and keeps its distance from lookat;
  - a click on the image sets the focus (--focus) to a point in (or at) the volume's bounds;
  - a drag on the light sphere sets --light to a unit vector on the side dragged to;
  - at rest, "copy command" gives an exshade-render command line: run with its -o/--preview
    put in a temporary folder, the PNG it writes equals the canvas' pixels at 1:1
    (getImageData, not a screenshot), byte for byte in every RGB channel;
  - no error is shown at the end.

    python3 tests/view/browser_test.py BUILD_DIR STACK.vdb [--screenshot PATH]

BUILD_DIR/bin/exshade-view and BUILD_DIR/bin/exshade-render are used; --screenshot saves the whole
page after the checks (docs/VIEWER.md's picture). Needs python3-selenium, chromium and
chromium-driver (Debian); runs itself again with /usr/bin/python3 when the python3 on PATH has no
selenium. Exit status 0 when every check passed, 1 with a message otherwise."""
import os
import sys

try:
    import selenium  # noqa: F401
except ImportError:
    system = "/usr/bin/python3"
    if os.path.exists(system) and os.path.realpath(sys.executable) != os.path.realpath(system) \
            and not os.environ.get("EXSHADE_BROWSER_TEST_REEXEC"):
        os.environ["EXSHADE_BROWSER_TEST_REEXEC"] = "1"
        os.execv(system, [system] + sys.argv)
    sys.exit("browser_test: no selenium module (apt-get install python3-selenium chromium chromium-driver)")

import argparse
import base64
import math
import queue
import re
import shlex
import struct
import subprocess
import tempfile
import threading
import time
import urllib.error
import urllib.request
import zlib

from selenium import webdriver
from selenium.common.exceptions import TimeoutException, WebDriverException
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
START_TIMEOUT = 30.0   # the server's first line (it loads the stack first)
FRAME_TIMEOUT = 25.0   # one full-resolution frame on a busy 2-core machine
RENDER_TIMEOUT = 60.0  # the copied command


class Fail(Exception):
    pass


def log(msg):
    print("browser_test: " + msg, flush=True)


# ---------------------------------------------------------------------------- PNG

def decode_png(data):
    """(width, height, RGB bytes) of an 8-bit non-interlaced PNG (grey, RGB, grey+alpha, RGBA)."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise Fail("the command's PNG has no PNG signature")
    pos, idat, ihdr = 8, [], None
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos:pos + 4])
        tag = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if tag == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif tag == b"IDAT":
            idat.append(body)
        elif tag == b"IEND":
            break
    if ihdr is None:
        raise Fail("the command's PNG has no IHDR")
    w, h, depth, ctype, _, _, interlace = ihdr
    channels = {0: 1, 2: 3, 4: 2, 6: 4}.get(ctype)
    if depth != 8 or channels is None or interlace != 0:
        raise Fail("the command's PNG is not 8-bit, non-interlaced grey/RGB(A) (depth %d, colour type %d, interlace %d)"
                   % (depth, ctype, interlace))
    raw = zlib.decompress(b"".join(idat))
    stride = w * channels
    out = bytearray(h * stride)
    prev = bytearray(stride)
    p = 0
    for y in range(h):
        ftype = raw[p]
        line = bytearray(raw[p + 1:p + 1 + stride])
        p += 1 + stride
        if ftype == 1:
            for i in range(channels, stride):
                line[i] = (line[i] + line[i - channels]) & 255
        elif ftype == 2:
            for i in range(stride):
                line[i] = (line[i] + prev[i]) & 255
        elif ftype == 3:
            for i in range(stride):
                left = line[i - channels] if i >= channels else 0
                line[i] = (line[i] + ((left + prev[i]) >> 1)) & 255
        elif ftype == 4:
            for i in range(stride):
                a = line[i - channels] if i >= channels else 0
                b = prev[i]
                c = prev[i - channels] if i >= channels else 0
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                pred = a if pa <= pb and pa <= pc else b if pb <= pc else c
                line[i] = (line[i] + pred) & 255
        elif ftype != 0:
            raise Fail("the command's PNG has filter type %d" % ftype)
        out[y * stride:(y + 1) * stride] = line
        prev = line
    if channels == 3:
        return w, h, bytes(out)
    rgb = bytearray(w * h * 3)
    for i in range(w * h):
        px = out[i * channels:(i + 1) * channels]
        rgb[i * 3:i * 3 + 3] = px[:3] if channels == 4 else bytes([px[0]] * 3)
    return w, h, bytes(rgb)


# ---------------------------------------------------------------------------- the server

class Server:
    def __init__(self, build, stack):
        self.binary = os.path.join(build, "bin", "exshade-view")
        if not os.access(self.binary, os.X_OK):
            raise Fail("no server binary " + self.binary + " (build first)")
        self.stderr = tempfile.TemporaryFile()
        self.proc = subprocess.Popen([self.binary, stack, "--port", "0"], stdout=subprocess.PIPE,
                                     stderr=self.stderr, stdin=subprocess.DEVNULL)
        self.lines = queue.Queue()
        threading.Thread(target=self._drain, daemon=True).start()
        try:
            first = self.lines.get(timeout=START_TIMEOUT)
        except queue.Empty:
            raise Fail("the server printed nothing in %.0f s%s" % (START_TIMEOUT, self.tail()))
        if first is None:
            raise Fail("the server ended before printing its address (status %s)%s" % (self.proc.poll(), self.tail()))
        m = re.search(r"http://\S+", first)
        if not m:
            raise Fail("the server's first line has no address: %r" % first)
        self.url = m.group(0)
        t = re.search(r"[?&]token=([^&\s]+)", self.url)
        if not t:
            raise Fail("the server's address has no token: %r" % self.url)
        self.token = t.group(1)
        self.base = re.match(r"http://[^/]+", self.url).group(0)

    def _drain(self):
        for raw in self.proc.stdout:
            self.lines.put(raw.decode("utf-8", "replace").rstrip("\n"))
        self.lines.put(None)

    def tail(self):
        try:
            self.stderr.seek(0)
            text = self.stderr.read().decode("utf-8", "replace").strip()
        except (OSError, ValueError):
            return ""
        return ("\nserver stderr:\n" + "\n".join(text.splitlines()[-20:])) if text else ""

    def get(self, path, token=True):
        """(status, body) of GET path (token in the query when asked)."""
        url = self.base + path
        if token:
            url += ("&" if "?" in path else "?") + "token=" + self.token
        try:
            with urllib.request.urlopen(url, timeout=FRAME_TIMEOUT) as r:
                return r.status, r.read()
        except urllib.error.HTTPError as e:
            return e.code, e.read()

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


# ---------------------------------------------------------------------------- the page

STATUS_JS = """const s = document.getElementById('status'), c = document.getElementById('image');
if (!s || !c) return [0, '', '', '', 0, 0];
return [Number(s.dataset.frame || 0), s.dataset.rest || '', s.dataset.query || '', s.dataset.ms || '',
        c.width, c.height];"""

HASH_JS = """const c = document.getElementById('image');
const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
let h = 2166136261;
for (let i = 0; i < d.length; i++) { h ^= d[i]; h = Math.imul(h, 16777619); }
return [c.width, c.height, h >>> 0];"""

PIXELS_JS = """const c = document.getElementById('image');
const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
let s = '';
for (let i = 0; i < d.length; i += 0x8000) s += String.fromCharCode.apply(null, d.subarray(i, i + 0x8000));
return [c.width, c.height, btoa(s)];"""

WATCH_JS = """window.__paints = [];
const s = document.getElementById('status'), c = document.getElementById('image');
new MutationObserver(() => window.__paints.push([Number(s.dataset.frame), s.dataset.rest, c.width, c.height]))
  .observe(s, {attributes: true, attributeFilter: ['data-frame']});"""


class Page:
    def __init__(self, driver):
        self.d = driver

    def status(self):
        f, rest, query, ms, w, h = self.d.execute_script(STATUS_JS)
        return {"frame": f, "rest": rest, "query": query, "ms": ms, "width": w, "height": h}

    def wait(self, cond, timeout, what):
        try:
            return WebDriverWait(self.d, timeout, poll_frequency=0.05).until(lambda d: cond())
        except TimeoutException:
            err = self.error()
            raise Fail("timed out (%.0f s) waiting for %s; status %r%s" % (
                timeout, what, self.status(), ("; #error: " + err) if err else ""))

    def wait_rest(self, after, what, timeout=FRAME_TIMEOUT, contains=None):
        """The full-resolution frame of the current state, painted after frame `after`."""
        def ok():
            s = self.status()
            if s["frame"] > after and s["rest"] == "1" and (contains is None or contains in s["query"]):
                return s
            return None
        return self.wait(ok, timeout, what)

    def hash(self):
        return tuple(self.d.execute_script(HASH_JS))

    def error(self):
        return self.d.execute_script(
            "const e = document.getElementById('error'); return e && !e.hidden ? e.textContent : '';")

    def value(self, element_id):
        return self.d.execute_script("const e = document.getElementById(arguments[0]); return e ? e.value : null;",
                                     element_id)


def vec(text, what):
    try:
        v = [float(x) for x in (text or "").split(",")]
    except ValueError:
        v = []
    if len(v) != 3 or not all(math.isfinite(x) for x in v):
        raise Fail("%s is not X,Y,Z: %r" % (what, text))
    return v


def dist(a, b):
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))


def bounds(server):
    status, body = server.get("/api/stacks")
    if status != 200:
        raise Fail("/api/stacks: %d %r" % (status, body[:200]))
    import json
    j = json.loads(body)
    stacks = j["stacks"] if isinstance(j, dict) else j
    s = stacks[0]
    return [float(x) for x in s["min"]], [float(x) for x in s["max"]]


def check_bad_requests(server):
    status, body = server.get("/render?exaggeration=abc")
    text = body.decode("utf-8", "replace").strip()
    if status != 400:
        raise Fail("/render?exaggeration=abc: status %d, not 400 (%r)" % (status, text[:200]))
    if "\n" in text or "--exaggeration" not in text:
        raise Fail("/render?exaggeration=abc: the message is not one line naming --exaggeration: %r" % text[:300])
    status, body = server.get("/render?exaggeration=abc", token=False)
    if status != 403:
        raise Fail("/render without the token: status %d, not 403" % status)
    status, _ = server.get("/render?res=32,32", token=False)
    if status != 403:
        raise Fail("/render?res=32,32 without the token: status %d, not 403" % status)
    log("bad requests: 400 %r; 403 without the token" % text)


def run_command(build, command, tmp):
    """Runs the copied command with its outputs in `tmp`: the PNG's bytes."""
    args = shlex.split(command)
    if not args or os.path.basename(args[0]) != "exshade-render":
        raise Fail("the command does not start with exshade-render: %r" % command[:200])
    args[0] = os.path.join(build, "bin", "exshade-render")
    exr, png = os.path.join(tmp, "copied.exr"), os.path.join(tmp, "copied.png")
    out, seen = [], {"exr": False, "png": False}
    i = 0
    while i < len(args):
        a = args[i]
        if a in ("-o", "--output", "--preview") and i + 1 < len(args):
            key = "png" if a == "--preview" else "exr"
            out += [a, png if key == "png" else exr]
            seen[key] = True
            i += 2
            continue
        if a.startswith("--output=") or a.startswith("--preview="):
            key = "png" if a.startswith("--preview=") else "exr"
            out.append(a.split("=", 1)[0] + "=" + (png if key == "png" else exr))
            seen[key] = True
        elif a.startswith("-o") and len(a) > 2 and not a.startswith("--"):
            out.append("-o" + exr)
            seen["exr"] = True
        else:
            out.append(a)
        i += 1
    if not seen["exr"]:
        out += ["-o", exr]
    if not seen["png"]:
        out += ["--preview", png]
    t = time.time()
    p = subprocess.run(out, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       timeout=RENDER_TIMEOUT)
    if p.returncode != 0:
        raise Fail("the copied command failed (status %d): %s\n%s" % (
            p.returncode, shlex.join(out), p.stderr.decode("utf-8", "replace")[-2000:]))
    if not os.path.exists(png):
        raise Fail("the copied command wrote no PNG: " + shlex.join(out))
    log("ran the copied command in %.2f s" % (time.time() - t))
    with open(png, "rb") as f:
        return f.read()


def make_driver():
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000",
              "--disable-dev-shm-usage", "--no-first-run", "--no-default-browser-check",
              "--disable-extensions", "--force-device-scale-factor=1"):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=opts)


def browser_checks(server, driver, build, screenshot):
    page = Page(driver)
    t0 = time.time()
    driver.get(server.url)
    first = page.wait_rest(0, "the first image")
    log("first image: %dx%d, frame %d, %s ms (%.2f s after opening)" % (
        first["width"], first["height"], first["frame"], first["ms"], time.time() - t0))
    res = page.value("opt-res") or "512,512"
    W, H = [int(x) for x in res.split(",")]
    if (first["width"], first["height"]) != (W, H):
        raise Fail("the first image is %dx%d, not the res %dx%d" % (first["width"], first["height"], W, H))
    if "token" in driver.execute_script("return location.search"):
        raise Fail("the token is still in the address bar: " + driver.current_url)
    if "stream=" not in first["query"] or "token" in first["query"]:
        raise Fail("data-query should carry stream= and no token: %r" % first["query"])
    keys = {kv.split("=", 1)[0] for kv in first["query"].split("&")}
    if not {"eye", "lookat", "up"} <= keys or keys - {"stack", "eye", "lookat", "up", "stream"}:
        raise Fail("the first frame should send the camera (eye, lookat, up) and no option left at its default: %r"
                   % first["query"])
    if not re.fullmatch(r"\d+", first["ms"]):
        raise Fail("data-ms is not a whole number of milliseconds: %r" % first["ms"])
    h0 = page.hash()

    # a slider: exaggeration (else the first range there is)
    sliders = driver.find_elements(By.ID, "opt-exaggeration-range")
    if not sliders:
        sliders = driver.find_elements(By.CSS_SELECTOR, "#controls input[type=range]")
    if not sliders:
        raise Fail("no slider on the page (#opt-exaggeration-range)")
    slider = sliders[0]
    name = slider.get_attribute("id")[len("opt-"):-len("-range")]
    before = page.value("opt-" + name)
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", slider)
    width = slider.size["width"]
    f = page.status()["frame"]
    ActionChains(driver).move_to_element_with_offset(slider, -width // 4, 0).click_and_hold() \
        .move_by_offset(width // 8, 0).move_by_offset(width // 8, 0).move_by_offset(width // 6, 0).release().perform()
    after = page.value("opt-" + name)
    if after == before:
        raise Fail("moving the %s slider left its value at %r" % (name, before))
    s = page.wait_rest(f, "the frame after moving the %s slider" % name, contains=name + "=")
    h1 = page.hash()
    if h1 == h0:
        raise Fail("the image did not change when %s went from %r to %r" % (name, before, after))
    log("slider: %s %s -> %s, frame %d, %s ms, image changed" % (name, before, after, s["frame"], s["ms"]))

    # orbit: hold, move (previews), then release (the full resolution)
    image = driver.find_element(By.ID, "image")
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", image)
    eye0, look0 = vec(page.value("opt-eye"), "opt-eye"), vec(page.value("opt-lookat"), "opt-lookat")
    driver.execute_script(WATCH_JS)
    f = page.status()["frame"]
    chain = ActionChains(driver).move_to_element(image).click_and_hold()
    for _ in range(6):
        chain.move_by_offset(14, 0)
    for _ in range(3):
        chain.move_by_offset(0, 9)
    chain.perform()
    page.wait(lambda: any(p[2] < W or p[3] < H for p in driver.execute_script("return window.__paints")),
              FRAME_TIMEOUT, "a preview frame (quarter resolution) while dragging")
    ActionChains(driver).release().perform()
    s = page.wait_rest(f, "the frame after the orbit drag")
    paints = driver.execute_script("return window.__paints")
    previews = [p for p in paints if p[2] < W or p[3] < H]
    eye1, look1 = vec(page.value("opt-eye"), "opt-eye"), vec(page.value("opt-lookat"), "opt-lookat")
    moved = dist(eye0, eye1)
    r0, r1 = dist(eye0, look0), dist(eye1, look1)
    if moved < 1e-3 * r0:
        raise Fail("the orbit drag did not move the eye (%r -> %r)" % (eye0, eye1))
    if dist(look0, look1) > 1e-9 * max(1.0, r0) or abs(r1 - r0) > 1e-6 * r0:
        raise Fail("the orbit moved lookat or changed the distance: lookat %r -> %r, distance %r -> %r"
                   % (look0, look1, r0, r1))
    if "eye=" + page.value("opt-eye") not in s["query"]:
        raise Fail("the frame's query does not carry the eye shown: %r" % s["query"])
    h2 = page.hash()
    if h2 == h1:
        raise Fail("the image did not change with the orbit")
    log("orbit: eye moved %.4g (distance %.6g kept), %d preview frames (%dx%d), then frame %d at %dx%d, %s ms"
        % (moved, r1, len(previews), previews[0][2], previews[0][3], s["frame"], s["width"], s["height"], s["ms"]))

    # click: the focus
    lo, hi = bounds(server)
    margin = [0.02 * (b - a) + 1e-9 for a, b in zip(lo, hi)]
    focus = None
    misses = []
    for dx, dy in ((0, 0), (W // 10, 0), (-W // 10, 0), (0, H // 10), (0, -H // 10)):
        f = page.status()["frame"]
        old = page.value("opt-focus")
        driver.execute_script("document.getElementById('status').textContent = ''")
        ActionChains(driver).move_to_element_with_offset(image, dx, dy).click().perform()
        # the focus is set, or the page says the ray hit nothing
        page.wait(lambda: page.value("opt-focus") not in ("", None, old) or "no surface" in driver.execute_script(
            "return document.getElementById('status').textContent"), 10, "the answer to a click (pick)")
        if page.value("opt-focus") not in ("", None, old):
            focus = page.value("opt-focus")
            break
        misses.append((dx, dy))
    if focus is None:
        raise Fail("clicking on the image set no focus (no surface at the offsets %r from its centre); #error %r"
                   % (misses, page.error()))
    p = vec(focus, "opt-focus")
    if not all(a - m <= x <= b + m for x, a, b, m in zip(p, lo, hi, margin)):
        raise Fail("the focus %r is outside the volume's bounds %r..%r" % (p, lo, hi))
    s = page.wait_rest(f, "the frame with the focus", contains="focus=")
    log("click: focus %s (bounds %s..%s), frame %d" % (focus, lo, hi, s["frame"]))

    # the light sphere: a drag sets --light (camera space, unit length)
    lights = driver.find_elements(By.ID, "light")
    if not lights:
        raise Fail("no light sphere (#light)")
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", lights[0])
    f = page.status()["frame"]
    size = lights[0].size["width"]
    ActionChains(driver).move_to_element(lights[0]).click_and_hold().move_by_offset(size // 5, size // 8) \
        .move_by_offset(size // 10, size // 10).release().perform()
    s = page.wait_rest(f, "the frame after dragging the light", contains="light=")
    lv = vec(page.value("opt-light"), "opt-light")
    if abs(math.sqrt(sum(x * x for x in lv)) - 1) > 2e-3 or not (lv[0] > 0 and lv[1] < 0 and lv[2] > 0):
        raise Fail("the light dragged right and down of the sphere's centre is %r (want x > 0, y < 0, z > 0, unit)" % lv)
    log("light: %s, frame %d" % (page.value("opt-light"), s["frame"]))

    # copy command: the same pixels from exshade-render
    s = page.wait_rest(0, "the frame at rest")
    old = page.value("command")
    driver.find_element(By.ID, "copy-command").click()
    page.wait(lambda: page.value("command") not in ("", None, old), 10, "the command in #command")
    command = page.value("command").strip()
    log("command: " + command)
    if page.status()["frame"] != s["frame"]:
        s = page.wait_rest(0, "the frame at rest")
    w, h, b64 = driver.execute_script(PIXELS_JS)
    rgba = base64.b64decode(b64)
    with tempfile.TemporaryDirectory(prefix="exshade-browser-") as tmp:
        png = run_command(build, command, tmp)
    pw, ph, rgb = decode_png(png)
    if (pw, ph) != (w, h):
        raise Fail("the command's PNG is %dx%d, the canvas %dx%d" % (pw, ph, w, h))
    canvas_rgb = bytearray(w * h * 3)
    canvas_rgb[0::3], canvas_rgb[1::3], canvas_rgb[2::3] = rgba[0::4], rgba[1::4], rgba[2::4]
    if bytes(canvas_rgb) != rgb:
        diff = [abs(a - b) for a, b in zip(canvas_rgb, rgb) if a != b]
        first_bad = next(i for i in range(len(rgb)) if canvas_rgb[i] != rgb[i])
        raise Fail("the canvas differs from the command's PNG in %d of %d channel values (max difference %d; first "
                   "at pixel %d,%d channel %d: canvas %d, PNG %d)" % (
                       len(diff), len(rgb), max(diff), (first_bad // 3) % w, (first_bad // 3) // w, first_bad % 3,
                       canvas_rgb[first_bad], rgb[first_bad]))
    alpha = set(rgba[3::4])
    if alpha != {255}:
        raise Fail("the canvas is not opaque (alpha values %r)" % sorted(alpha)[:8])
    log("canvas = the command's PNG: %dx%d, every RGB byte equal" % (w, h))

    err = page.error()
    if err:
        raise Fail("the page shows an error at the end: " + err)
    if screenshot:
        driver.get(server.url)  # the page as a user first sees it: the default look
        page.wait_rest(0, "the first image after a reload")
        driver.execute_script("const p = document.getElementById('panel'); if (p) p.scrollTop = 0;")
        driver.save_screenshot(screenshot)
        log("screenshot: " + screenshot)


def main():
    ap = argparse.ArgumentParser(description="exshade-view's page in headless Chromium")
    ap.add_argument("build")
    ap.add_argument("stack")
    ap.add_argument("--screenshot")
    a = ap.parse_args()
    build = os.path.abspath(a.build)
    stack = os.path.abspath(a.stack)
    if not os.path.exists(stack):
        print("browser_test: FAIL: no stack " + stack, file=sys.stderr)
        return 1
    t0 = time.time()
    server = driver = None
    try:
        server = Server(build, stack)
        log("server: " + server.base)
        check_bad_requests(server)
        try:
            driver = make_driver()
        except WebDriverException as e:
            raise Fail("cannot start headless Chromium (%s, %s): %s" % (CHROMIUM, CHROMEDRIVER, e.msg or e))
        browser_checks(server, driver, build, os.path.abspath(a.screenshot) if a.screenshot else None)
        log("OK (%.1f s)" % (time.time() - t0))
        return 0
    except (Fail, WebDriverException, subprocess.TimeoutExpired) as e:
        msg = str(e) if isinstance(e, Fail) else "%s: %s" % (type(e).__name__, e)
        print("browser_test: FAIL: " + msg, file=sys.stderr)
        if driver is not None:
            try:
                for entry in driver.get_log("browser")[-15:]:
                    print("  console %s: %s" % (entry.get("level"), entry.get("message")), file=sys.stderr)
            except WebDriverException:
                pass
        if server is not None:
            tail = server.tail()
            if tail:
                print(tail, file=sys.stderr)
        return 1
    finally:
        if driver is not None:
            try:
                driver.quit()
            except WebDriverException:
                pass
        if server is not None:
            server.stop()


if __name__ == "__main__":
    sys.exit(main())
