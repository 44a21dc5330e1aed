#!/usr/bin/env python3
"""exshade-view under load and faults: 8 client threads send 50 requests each, mixed, to one
server: valid renders (PNG and EXR, small sizes, varying options), bad values, unknown and
forbidden options, missing or wrong tokens, foreign Host and Origin headers, unknown paths,
requests of shared streams (a waiting one may be answered 409), bursts of one stream, and
connections cut mid-request or mid-response. Checks every answer's status against its kind (and
the images: a PNG's or EXR's signature and size), the server still answering and alive at the
end, its resident memory bounded (peak <= the RSS after the first render + 300 MB), and that
Ctrl-C (SIGINT) stops it with status 0 within 5 s. Then a second server, stopped while an idle
keep-alive connection is open (as a browser tab keeps one): status 0 within 10 s is required,
and how long it took is printed (with a warning past 1 s).

    python3 tests/view/load_test.py BUILD_DIR STACK.vdb

Standard library only. The request mix is fixed (seeded); only the timing-dependent answers
(409 for a replaced stream request, 503 when more than 32 wait) vary, and both are accepted
where they may occur (503s at most half of the valid requests)."""
import http.client, json, os, random, re, signal, socket, statistics, struct, subprocess, sys, tempfile, threading, time
import urllib.parse

THREADS = 8
REQUESTS = 50
MAX_PIXELS = 262144
RSS_MARGIN = 300 << 20
TIMEOUT = 30.0          # one request, seconds (a hang shows as a failure, not a stuck test)
CLIENT_DEADLINE = 120.0  # all client threads together
START_TIMEOUT = 60.0    # the server's first line (it loads the stack first)

PNG_SIG = b"\x89PNG\r\n\x1a\n"
EXR_MAGIC = struct.pack("<I", 20000630)  # 0x762f3101: bytes 76 2f 31 01

# kind -> statuses allowed. 503 (more than 32 waiting) is allowed wherever a request may wait
# for the renderer; the 503s of valid requests are counted and bounded separately.
VALID_KINDS = {"render", "exr", "cookie", "host-ok", "origin-ok", "api", "slow"}
ALLOWED = {
    "render": {200, 503}, "exr": {200, 503}, "cookie": {200, 503}, "host-ok": {200, 503},
    "origin-ok": {200, 503}, "api": {200, 503}, "slow": {200, 503},
    "bad-value": {400}, "forbidden": {400}, "unknown-option": {400}, "bad-stack": {400, 404},
    "token": {403}, "host": {403}, "origin": {403}, "no-host": {400, 403},
    "path": {404}, "traversal": {400, 403, 404},
    "stream": {200, 409, 503}, "burst": {200, 409, 503},
    "garbage": {400, 404, 405, 414, 431, 501, 505}, "huge": {400, 404, 414, 431},
}


class Fail(Exception):
    pass


# ---------------------------------------------------------------------------- the images

def png_size(data):
    if data[:8] != PNG_SIG:
        raise ValueError("no PNG signature (first bytes %r)" % data[:8])
    if data[12:16] != b"IHDR":
        raise ValueError("PNG without IHDR first")
    if data[-8:-4] != b"IEND":
        raise ValueError("PNG does not end with IEND (truncated?)")
    return struct.unpack(">II", data[16:24])


def exr_size(data):
    """The dataWindow of the (first) header of an OpenEXR file."""
    if data[:4] != EXR_MAGIC:
        raise ValueError("no EXR magic 0x762f3101 (first bytes %r)" % data[:4])
    pos = 8
    while pos < len(data):
        end = data.index(b"\0", pos)
        name = data[pos:end]
        if not name:
            break
        tend = data.index(b"\0", end + 1)
        atype = data[end + 1:tend]
        (size,) = struct.unpack("<i", data[tend + 1:tend + 5])
        value = data[tend + 5:tend + 5 + size]
        if name == b"dataWindow" and atype == b"box2i":
            x0, y0, x1, y1 = struct.unpack("<iiii", value)
            return x1 - x0 + 1, y1 - y0 + 1
        pos = tend + 5 + size
    raise ValueError("EXR header without a dataWindow")


# ---------------------------------------------------------------------------- the server

class Server:
    def __init__(self, build, stack):
        exe = os.path.join(build, "bin", "exshade-view")
        if not os.path.exists(exe):
            raise Fail("no server binary %s" % exe)
        self.cmd = [exe, stack, "--port", "0", "--max-pixels", str(MAX_PIXELS)]
        self.err = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(self.cmd, stdout=subprocess.PIPE, stderr=self.err, stdin=subprocess.DEVNULL)
        self.lines = []

    def wait_ready(self):
        first = []
        got = threading.Event()

        def drain():  # the first line, then whatever else the server prints (it must not block on a full pipe)
            for raw in self.proc.stdout:
                line = raw.decode("utf-8", "replace").rstrip("\n")
                if not first:
                    first.append(line)
                    got.set()
                else:
                    self.lines.append(line)
            got.set()

        threading.Thread(target=drain, daemon=True).start()
        if not got.wait(START_TIMEOUT) or not first:
            try:
                rc = self.proc.wait(1)
            except subprocess.TimeoutExpired:
                rc = None
            if rc is not None:
                raise Fail("the server exited with status %d before printing its URL" % rc)
            raise Fail("the server printed no first line within %.0f s" % START_TIMEOUT)
        self.first = first[0]
        m = re.search(r"http://\S+", self.first)
        if not m or not self.first.startswith("exshade-view: serving 1 stack at "):
            raise Fail("unexpected first line: %r" % self.first)
        url = urllib.parse.urlsplit(m.group(0))
        self.host, self.port = url.hostname, url.port
        self.token = urllib.parse.parse_qs(url.query).get("token", [""])[0]
        if not self.token or not self.port:
            raise Fail("no port or token in %r" % self.first)
        name = "[%s]" % self.host if ":" in self.host else self.host
        self.origin = "http://%s:%d" % (name, self.port)
        self.hostport = "%s:%d" % (name, self.port)

    def stderr(self, tail=4000):
        try:
            self.err.seek(0)
            text = self.err.read().decode("utf-8", "replace")
        except (OSError, ValueError):
            return ""
        return ("server stderr (last %d chars):\n" % tail + text[-tail:]) if text else "server stderr: empty"

    def rss(self):
        """(VmRSS, VmHWM) in bytes, or None once the process is gone."""
        try:
            with open("/proc/%d/status" % self.proc.pid) as f:
                text = f.read()
        except OSError:
            return None
        vals = {}
        for key in ("VmRSS", "VmHWM"):
            m = re.search(r"^%s:\s+(\d+) kB" % key, text, re.M)
            vals[key] = int(m.group(1)) << 10 if m else 0
        return vals["VmRSS"], vals["VmHWM"]

    def stop(self, limit=5.0):
        """SIGINT, as Ctrl-C: must exit 0 within `limit` seconds. Returns an error text, or None;
        self.stop_seconds is how long it took."""
        self.stop_seconds = None
        if self.proc.poll() is not None:
            return "the server had already exited with status %d" % self.proc.returncode
        t0 = time.perf_counter()
        self.proc.send_signal(signal.SIGINT)
        try:
            rc = self.proc.wait(limit)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            return "the server did not exit within %.0f s of SIGINT (killed)" % limit
        self.stop_seconds = time.perf_counter() - t0
        if rc != 0:
            return "the server exited with status %d on SIGINT (expected 0)" % rc
        return None

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


class Sampler(threading.Thread):
    """Samples the server's VmRSS every 20 ms; peak is the largest sample."""

    def __init__(self, server):
        super().__init__(daemon=True)
        self.server, self.peak, self.hwm, self.samples = server, 0, 0, 0
        self.halt = threading.Event()

    def run(self):
        while not self.halt.is_set():
            r = self.server.rss()
            if r is None:
                break
            self.peak = max(self.peak, r[0])
            self.hwm = max(self.hwm, r[1])
            self.samples += 1
            self.halt.wait(0.02)


# ---------------------------------------------------------------------------- the requests

def query(params):
    return urllib.parse.urlencode(params, safe=",/")


def valid_options(rng, exr=False, big=False):
    w, h = (256, 256) if big else (rng.randint(64, 256), rng.randint(64, 256))
    p = [("res", "%d,%d" % (w, h)),
         ("exaggeration", "%.3g" % rng.uniform(0.5, 8.0)),
         ("azimuth", "%.4g" % rng.uniform(-180, 180)),
         ("shading", rng.choice(["none", "lit", "toon", "exaggerated"]))]
    if rng.random() < 0.5:
        p.append(("elevation", "%.3g" % rng.uniform(-60, 60)))
    if rng.random() < 0.3:
        p.append(("light", "%.3g,%.3g,1" % (rng.uniform(-1, 1), rng.uniform(-1, 1))))
    if rng.random() < 0.2:
        p.append(("ortho", "1"))
    if rng.random() < 0.2:
        p.append(("ambient", "%.2g" % rng.uniform(0, 0.5)))
    if exr:
        p.append(("format", "exr"))
        if rng.random() < 0.3:
            p.append(("float", "1"))
        if rng.random() < 0.3:
            p.append(("depth", "1"))
    elif rng.random() < 0.2:
        p.append(("format", "png"))
    return p, (w, h)


# (option=value, a word the one-line 400 must name, any of)
BAD_VALUES = [
    ("exaggeration=abc", ["exaggeration"]), ("exaggeration=0", ["exaggeration"]), ("exaggeration=", ["exaggeration"]),
    ("res=0,0", ["res"]), ("res=5000,5000", ["res", "pixels"]), ("res=600,600", ["res", "pixels"]),
    ("res=64", ["res"]), ("res=64,64,64", ["res"]), ("azimuth=1e9", ["azimuth"]), ("shading=phong", ["shading"]),
    ("light=1,2", ["light"]), ("fov=0", ["fov"]), ("format=tiff", ["format"]), ("ortho=2", ["ortho"]),
    ("termination=0.2", ["termination"]), ("step=0", ["step"]), ("elevation=91", ["elevation"]),
    ("background=2,2,2", ["background"]), ("tf=/nonexistent/tf.json", ["tf", "nonexistent"]),
    ("focus-radius=5", ["focus"]), ("combine=mix", ["combine"]), ("weight-scheme=x", ["weight-scheme"]),
    ("stream=" + "s" * 65, ["stream"]), ("level=99", ["level"]),
    # a value with a line break: the answer is still one line (the value is not echoed raw)
    ("exaggeration=1%0A2", ["exaggeration"]), ("shading=lit%0D%0AX-Injected:%201", ["shading"]),
]
FORBIDDEN = ["output=/tmp/x.exr", "preview=/tmp/x.png", "grid=density", "turntable=3", "repeat=2", "threads=1",
             "verbose=1", "quiet=1", "help=1", "brick-budget=64"]
UNKNOWN = ["frobnicate=1", "Exaggeration=2", "res_x=64", "o=/tmp/x.exr"]


class Client(threading.Thread):
    def __init__(self, tid, srv, results, lock):
        super().__init__(daemon=True)
        self.tid, self.srv, self.results, self.lock = tid, srv, results, lock
        self.rng = random.Random(1000 + tid)
        self.conn = None
        self.used = False  # the connection answered a request before (a retry on a closed keep-alive is fair)
        self.error = None
        self.last = ""
        self.bad_count = 0

    # one result: (kind, status or None, seconds, problem or None)
    def record(self, kind, status, secs, problem=None):
        with self.lock:
            self.results.append((kind, status, secs, problem))

    def connect(self):
        if self.conn:
            self.conn.close()
        self.conn = http.client.HTTPConnection(self.srv.host, self.srv.port, timeout=TIMEOUT)
        self.used = False

    def get(self, path, headers=None):
        """GET on the thread's keep-alive connection: (status, headers dict lower-case, body, seconds)."""
        self.last = self.describe(path, headers)
        for attempt in (0, 1):
            if self.conn is None:
                self.connect()
            t0 = time.perf_counter()
            try:
                self.conn.request("GET", path, headers=headers or {})
                r = self.conn.getresponse()
                body = r.read()
                secs = time.perf_counter() - t0
                hdrs = {k.lower(): v for k, v in r.getheaders()}
                if r.will_close:
                    self.conn.close()
                    self.conn = None
                else:
                    self.used = True
                return r.status, hdrs, body, secs
            except (http.client.RemoteDisconnected, http.client.BadStatusLine, ConnectionResetError, BrokenPipeError) as e:
                reused = self.used
                self.conn.close()
                self.conn = None
                if attempt == 0 and reused:
                    continue  # the server closed an idle keep-alive connection: a fresh one, once
                raise Fail("%s: no answer on a fresh connection (%s: %s)" % (self.last, type(e).__name__, e))
            except socket.timeout:
                self.conn.close()
                self.conn = None
                raise Fail("%s: no answer within %.0f s (server hung?)" % (self.last, TIMEOUT))
            except http.client.HTTPException as e:
                self.conn.close()
                self.conn = None
                raise Fail("%s: a broken answer (%s: %s)" % (self.last, type(e).__name__, e))

    def describe(self, path, headers=None):
        """The request as a failure names it: the path without the token, and special headers."""
        text = path.replace(self.srv.token, "TOKEN")
        text = text[:160] + ("..." if len(text) > 160 else "")
        for k, v in (headers or {}).items():
            text += " [%s: %s]" % (k, v.replace(self.srv.token, "TOKEN")[:80])
        return text

    def path(self, route, params, token=True):
        q = list(params) + ([("token", self.srv.token)] if token else [])
        return route + ("?" + query(q) if q else "")

    def check_error_body(self, status, hdrs, body, names=None):
        ctype = hdrs.get("content-type", "")
        if not ctype.startswith("text/plain"):
            return "%d with Content-Type %r, not text/plain" % (status, ctype)
        text = body.decode("utf-8", "replace")
        line = text[:-1] if text.endswith("\n") else text
        if not line.strip() or "\n" in line:
            return "%d body is not one line: %r" % (status, text[:300])
        if names and not any(n.lower() in line.lower() for n in names):
            return "%d body %r names none of %s" % (status, line[:300], names)
        return None

    def check_image(self, hdrs, body, size, exr):
        ctype = hdrs.get("content-type", "")
        try:
            if exr:
                if ctype != "image/x-exr":
                    return "EXR with Content-Type %r" % ctype
                got = exr_size(body)
            else:
                if ctype != "image/png":
                    return "PNG with Content-Type %r" % ctype
                got = png_size(body)
        except (ValueError, struct.error) as e:
            return "bad image (%d bytes): %s" % (len(body), e)
        if size and tuple(got) != tuple(size):
            return "image is %dx%d, asked %dx%d" % (got[0], got[1], size[0], size[1])
        return None

    def shown(self, hdrs, body):
        ctype = hdrs.get("content-type", "")
        if ctype.startswith("text/") or ctype.startswith("application/json"):
            return "%r" % body[:200].decode("utf-8", "replace")
        return "%d bytes of %s" % (len(body), ctype or "no Content-Type")

    def judge(self, kind, status, hdrs, body, secs, size=None, exr=False, names=None, api=None, what=None):
        problem = None
        if status not in ALLOWED[kind]:
            problem = "status %d not in %s; body %s" % (status, sorted(ALLOWED[kind]), self.shown(hdrs, body))
        elif status == 200 and api:
            problem = api(hdrs, body)
        elif status == 200:
            problem = self.check_image(hdrs, body, size, exr)
        else:
            problem = self.check_error_body(status, hdrs, body, names if status == 400 else None)
        if problem:
            problem += "; request %s" % (what or self.last)
        self.record(kind, status, secs, problem)
        return status

    # ------------------------------------------------------------------ the kinds

    def k_render(self, kind="render", exr=False, headers=None, extra=()):
        params, size = valid_options(self.rng, exr)
        params += list(extra)
        token = kind != "cookie"
        h = dict(headers or {})
        if kind == "cookie":
            h["Cookie"] = "exshade-view-%d=%s" % (self.srv.port, self.srv.token)
        s, hd, b, t = self.get(self.path("/render", params, token), h)
        return self.judge(kind, s, hd, b, t, size=size, exr=exr)

    def k_bad_value(self):
        # in turn, from a different start in each thread: the 8 threads cover every entry
        opt, names = BAD_VALUES[(self.tid * 7 + self.bad_count) % len(BAD_VALUES)]
        self.bad_count += 1
        params = [("res", "64,64")] if not opt.startswith("res=") else []
        p = self.path("/render", params) + "&" + opt
        s, hd, b, t = self.get(p)
        self.judge("bad-value", s, hd, b, t, names=names)

    def k_forbidden(self):
        opt = FORBIDDEN[(self.tid + self.rng.randrange(len(FORBIDDEN))) % len(FORBIDDEN)]
        s, hd, b, t = self.get(self.path("/render", [("res", "64,64")]) + "&" + opt)
        self.judge("forbidden", s, hd, b, t, names=[opt.split("=")[0]])

    def k_unknown(self):
        opt = self.rng.choice(UNKNOWN)
        s, hd, b, t = self.get(self.path("/render", [("res", "64,64")]) + "&" + opt)
        self.judge("unknown-option", s, hd, b, t, names=[opt.split("=")[0]])

    def k_bad_stack(self):
        v = self.rng.choice(["7", "-1", "x", "1"])
        s, hd, b, t = self.get(self.path("/render", [("res", "64,64"), ("stack", v)]))
        self.judge("bad-stack", s, hd, b, t, names=["stack"])

    def k_token(self):
        which = self.rng.randrange(5)
        tok = self.srv.token
        if which == 0:
            p, h = self.path("/render", [("res", "64,64")], token=False), {}
        elif which == 1:
            p, h = self.path("/render", [("res", "64,64"), ("token", "x" * len(tok))], token=False), {}
        elif which == 2:
            p, h = self.path("/render", [("res", "64,64"), ("token", tok[:-1])], token=False), {}
        elif which == 3:
            p, h = self.path("/render", [("res", "64,64")], token=False), {"Cookie": "exshade-view-%d=%s" % (self.srv.port, tok[::-1])}
        else:  # the right token in another port's cookie
            p, h = self.path("/api/stacks", [], token=False), {"Cookie": "exshade-view-%d=%s" % (self.srv.port + 1, tok)}
        s, hd, b, t = self.get(p, h)
        self.judge("token", s, hd, b, t)

    def k_host(self):
        which = self.rng.randrange(4)
        port = self.srv.port
        host = ["evil.example:%d" % port, "%s:%d" % (self.srv.host, port ^ 1),
                "127.0.0.1.evil.example:%d" % port, "evil.example"][which]
        s, hd, b, t = self.get(self.path("/render", [("res", "64,64")]), {"Host": host})
        self.judge("host", s, hd, b, t)

    def k_host_ok(self):
        return self.k_render("host-ok", headers={"Host": "localhost:%d" % self.srv.port})

    def k_origin(self):
        o = self.rng.choice(["http://evil.example", "null", "http://%s:%d" % (self.srv.host, self.srv.port ^ 1),
                             "https://%s" % self.srv.hostport])
        s, hd, b, t = self.get(self.path("/render", [("res", "64,64")]), {"Origin": o})
        self.judge("origin", s, hd, b, t)

    def k_origin_ok(self):
        return self.k_render("origin-ok", headers={"Origin": self.srv.origin})

    def k_path(self):
        route = self.rng.choice(["/nope", "/render/x", "/api/nothing", "/api", "/viewer.jsx", "/index.html"])
        s, hd, b, t = self.get(self.path(route, []))
        self.judge("path", s, hd, b, t)

    def k_api(self):
        which = self.rng.randrange(6)

        def js(keys):
            def check(hd, b):
                try:
                    v = json.loads(b)
                except ValueError as e:
                    return "bad JSON (%s): %r" % (e, b[:200])
                missing = [k for k in keys if k not in (v if isinstance(v, dict) else {})]
                return "JSON without %s: %r" % (missing, b[:200]) if missing else None
            return check

        def text(word):
            return lambda hd, b: None if word in b.decode("utf-8", "replace") else "no %r in %r" % (word, b[:200])

        if which == 0:
            p, check = self.path("/api/options", []), js([])
        elif which == 1:
            p, check = self.path("/api/stacks", []), lambda hd, b: None if isinstance(json.loads(b), (list, dict)) else "not JSON"
        elif which == 2:
            p, check = self.path("/api/camera", [("azimuth", "%.3g" % self.rng.uniform(-90, 90))]), js(["eye", "lookat", "up"])
        elif which == 3:
            p, check = self.path("/api/command", [("exaggeration", "3"), ("res", "128,128")]), text("exshade-render")
        elif which == 4:
            p, check = self.path("/api/pick", [("res", "64,64"), ("x", "32"), ("y", "32")]), js(["hit"])
        else:
            p, check = self.path("/", []), lambda hd, b: (
                None if ("exshade-view-%d=" % self.srv.port) in hd.get("set-cookie", "")
                else "GET / sets no cookie exshade-view-%d (Set-Cookie %r)" % (self.srv.port, hd.get("set-cookie")))
        s, hd, b, t = self.get(p)

        def guarded(hd, b):
            try:
                return check(hd, b)
            except ValueError as e:
                return "bad body: %s" % e
        self.judge("api", s, hd, b, t, api=guarded)

    def k_stream(self):
        return self.k_render("stream", extra=[("stream", "shared-%d" % (self.tid % 2))])

    def raw(self, timeout=TIMEOUT):
        s = socket.create_connection((self.srv.host, self.srv.port), timeout=timeout)
        return s

    def request_bytes(self, path, headers=()):
        self.last = self.describe(path)
        lines = ["GET %s HTTP/1.1" % path, "Host: %s" % self.srv.hostport] + list(headers) + ["", ""]
        return "\r\n".join(lines).encode()

    def read_response(self, s):
        """Reads one HTTP response on raw socket s: (status, headers, body); status None if the
        server closed without one."""
        r = http.client.HTTPResponse(s, method="GET")
        try:
            r.begin()
            body = r.read()
            return r.status, {k.lower(): v for k, v in r.getheaders()}, body
        except (http.client.HTTPException, ConnectionResetError, BrokenPipeError):
            return None, {}, b""
        finally:
            r.close()

    def k_burst(self):
        """Three requests of one new stream on three connections, sent before any is read: the
        earlier ones may be replaced (409); the newest the server saw is never replaced."""
        stream = "burst-%d-%d" % (self.tid, self.rng.randrange(1 << 30))
        socks, sizes, whats = [], [], []
        t0 = time.perf_counter()
        for _ in range(3):
            params, size = valid_options(self.rng)
            params.append(("stream", stream))
            s = self.raw()
            s.sendall(self.request_bytes(self.path("/render", params)))
            socks.append(s)
            sizes.append(size)
            whats.append(self.last)
        statuses = []
        for s, size, what in zip(socks, sizes, whats):
            try:
                st, hd, b = self.read_response(s)
            except socket.timeout:
                st, hd, b = None, {}, b""
                self.record("burst", None, 0, "no answer within %.0f s (server hung?); request %s" % (TIMEOUT, what))
                continue
            finally:
                s.close()
            if st is None:
                self.record("burst", None, 0, "connection closed without an answer; request %s" % what)
                continue
            statuses.append(self.judge("burst", st, hd, b, time.perf_counter() - t0, size=size, what=what))
        if statuses and all(x == 409 for x in statuses):
            self.record("burst", None, 0, "every request of a burst answered 409: the newest must be rendered")

    def k_slow(self):
        """A valid request sent in three pieces, 0.1 s apart."""
        params, size = valid_options(self.rng)
        data = self.request_bytes(self.path("/render", params))
        s = self.raw()
        t0 = time.perf_counter()
        try:
            for a, b in ((0, 7), (7, len(data) // 2), (len(data) // 2, len(data))):
                s.sendall(data[a:b])
                time.sleep(0.1)
            st, hd, body = self.read_response(s)
        except socket.timeout:
            self.record("slow", None, 0, "no answer within %.0f s (server hung?)" % TIMEOUT)
            return
        finally:
            s.close()
        if st is None:
            self.record("slow", None, 0, "connection closed without an answer")
        else:
            self.judge("slow", st, hd, body, time.perf_counter() - t0 - 0.3, size=size)

    def k_cut(self):
        """A connection cut: mid-request, before the answer, or mid-answer. Nothing to check but
        that the server lives on (checked by every later request and at the end)."""
        which = self.rng.randrange(6)
        params, _ = valid_options(self.rng, exr=True, big=True)
        data = self.request_bytes(self.path("/render", params + [("float", "1")]))
        s = self.raw(timeout=10)
        try:
            if which == 0:    # half a request line
                s.sendall(data[:len(data.split(b"\r\n")[0]) // 2])
            elif which == 1:  # the request line and a header, no blank line
                s.sendall(data[:data.index(b"\r\n") + 2] + b"Host: " + self.srv.hostport.encode())
                time.sleep(0.05)
            elif which == 2:  # a full request, closed without reading
                s.sendall(data)
            elif which == 3:  # a full request, reset (SO_LINGER 0) right away
                s.sendall(data)
                s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
            elif which == 4:  # a few bytes of a 1 MB answer, then reset
                s.sendall(data)
                s.recv(16)
                s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
            else:             # a few bytes of the answer, then an orderly close
                s.sendall(data)
                s.recv(16)
        except (OSError, socket.timeout):
            pass
        finally:
            s.close()
        self.record("cut", None, 0)

    def k_garbage(self):
        """Not HTTP, or not a GET: a 4xx or a closed connection, and no hang."""
        which = self.rng.randrange(4)
        payload = [b"\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03" + bytes(range(32)) + b"\r\n\r\n",
                   b"POST /render?token=" + self.srv.token.encode() + b" HTTP/1.1\r\nHost: " + self.srv.hostport.encode() +
                   b"\r\nContent-Length: 4\r\n\r\nabcd",
                   b"GET /render HTTP/9.9\r\nHost: " + self.srv.hostport.encode() + b"\r\n\r\n",
                   b"HELLO\r\n\r\n"][which]
        self.last = repr(payload[:60])
        s = self.raw(timeout=10)
        t0 = time.perf_counter()
        try:
            s.sendall(payload)
            st, hd, b = self.read_response(s)
        except socket.timeout:
            self.record("garbage", None, 0, "no answer nor close within 10 s of %r" % payload[:40])
            return
        except OSError:
            st, hd, b = None, {}, b""
        finally:
            s.close()
        if st is None:
            self.record("garbage", None, 0)  # closed: fine
        else:
            self.judge("garbage", st, hd, b, time.perf_counter() - t0)

    def k_huge(self):
        """A 100 kB request line, then a 100 kB header: a 4xx or a close, no hang, no growth."""
        big = "a" * 100000
        data = self.request_bytes(self.path("/render", [("res", "64,64"), ("x", big)]) if self.rng.random() < 0.5
                                  else self.path("/render", [("res", "64,64")]), ["X-Big: " + big])
        s = self.raw(timeout=10)
        t0 = time.perf_counter()
        try:
            s.sendall(data)
            st, hd, b = self.read_response(s)
        except socket.timeout:
            self.record("huge", None, 0, "no answer nor close within 10 s of a 100 kB request")
            return
        except OSError:
            st, hd, b = None, {}, b""
        finally:
            s.close()
        if st is None:
            self.record("huge", None, 0)
        else:
            self.judge("huge", st, hd, b, time.perf_counter() - t0)

    def k_no_host(self):
        data = ("GET %s HTTP/1.1\r\n\r\n" % self.path("/render", [("res", "64,64")])).encode()
        self.last = "a request without Host"
        s = self.raw(timeout=10)
        t0 = time.perf_counter()
        try:
            s.sendall(data)
            st, hd, b = self.read_response(s)
        except socket.timeout:
            self.record("no-host", None, 0, "no answer nor close within 10 s of a request without Host")
            return
        finally:
            s.close()
        if st is None:
            self.record("no-host", None, 0)
        else:
            self.judge("no-host", st, hd, b, time.perf_counter() - t0)

    def k_traversal(self):
        route = self.rng.choice(["/../../../../etc/passwd", "/%2e%2e/%2e%2e/etc/passwd", "/viewer.js/../../etc/passwd"])
        s, hd, b, t = self.get(route + "?token=" + self.srv.token)
        self.judge("traversal", s, hd, b, t)

    def plan(self):
        kinds = (["render"] * 10 + ["exr"] * 4 + ["bad-value"] * 6 + ["forbidden"] * 2 + ["unknown"] * 2 +
                 ["bad-stack"] + ["token"] * 2 + ["cookie"] + ["host"] * 2 + ["host-ok"] + ["origin"] * 2 +
                 ["origin-ok"] + ["path"] + ["traversal"] + ["api"] * 2 + ["stream"] * 4 + ["burst"] + ["slow"] +
                 ["cut"] * 3 + (["garbage", "no-host", "huge"] if self.tid % 2 == 0 else ["garbage", "no-host", "render"]))
        assert len(kinds) == REQUESTS, len(kinds)
        self.rng.shuffle(kinds)
        return kinds

    def run(self):
        table = {
            "render": self.k_render, "exr": lambda: self.k_render("exr", exr=True), "bad-value": self.k_bad_value,
            "forbidden": self.k_forbidden, "unknown": self.k_unknown, "bad-stack": self.k_bad_stack,
            "token": self.k_token, "cookie": lambda: self.k_render("cookie"), "host": self.k_host,
            "host-ok": self.k_host_ok, "origin": self.k_origin, "origin-ok": self.k_origin_ok, "path": self.k_path,
            "traversal": self.k_traversal, "api": self.k_api, "stream": self.k_stream, "burst": self.k_burst,
            "slow": self.k_slow, "cut": self.k_cut, "garbage": self.k_garbage, "no-host": self.k_no_host,
            "huge": self.k_huge,
        }
        try:
            for kind in self.plan():
                try:
                    table[kind]()
                except Fail as e:
                    self.record(kind, None, 0, str(e))
                except (ConnectionRefusedError, OSError) as e:
                    self.record(kind, None, 0, "%s: %s" % (type(e).__name__, e))
        except Exception as e:  # a bug of this script: report it, do not hide it as a pass
            self.error = "%s: %s" % (type(e).__name__, e)
        finally:
            if self.conn:
                self.conn.close()


# ---------------------------------------------------------------------------- main

def one_render(srv, size=(128, 128), keep=False):
    """A valid render, checked; keep: the keep-alive connection is returned open, not closed."""
    c = http.client.HTTPConnection(srv.host, srv.port, timeout=TIMEOUT)
    try:
        c.request("GET", "/render?" + query([("res", "%d,%d" % size), ("token", srv.token)]))
        r = c.getresponse()
        body = r.read()
        if r.status != 200:
            raise Fail("a valid render was answered %d: %r" % (r.status, body[:300]))
        if tuple(png_size(body)) != tuple(size):
            raise Fail("a valid render is not %dx%d" % size)
    except (OSError, ValueError, http.client.HTTPException) as e:
        c.close()
        raise Fail("a valid render failed: %s: %s" % (type(e).__name__, e))
    if keep:
        return c
    c.close()


def ctrl_c_with_a_connection_open(build, stack, failures):
    """Ctrl-C while a client (a browser tab) keeps an idle keep-alive connection: must exit 0;
    within 10 s is required, more than 1 s is reported (the server waits for the connection's
    keep-alive timeout before it exits)."""
    srv = Server(build, stack)
    conn = None
    try:
        srv.wait_ready()
        conn = one_render(srv, (64, 64), keep=True)
        err = srv.stop(limit=10.0)
        if err:
            failures.append("with an idle keep-alive connection open: " + err)
        else:
            print("SIGINT with an idle keep-alive connection open: exit status 0 after %.2f s%s" % (
                srv.stop_seconds, "" if srv.stop_seconds <= 1.0 else
                "  (WARNING: Ctrl-C with a browser tab open waits this long; not failed)"))
    except Fail as e:
        failures.append("with an idle keep-alive connection open: %s" % e)
    finally:
        if conn:
            conn.close()
        srv.kill()


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: load_test.py BUILD_DIR STACK.vdb")
    build, stack = sys.argv[1], sys.argv[2]
    if not os.path.exists(stack):
        sys.exit("FAIL: no stack %s" % stack)
    t_start = time.perf_counter()
    srv = None
    failures = []
    try:
        srv = Server(build, stack)
        srv.wait_ready()
        print("server: %s" % " ".join(srv.cmd))
        print("        %s" % srv.first)
        one_render(srv)
        base = srv.rss()
        if base is None:
            raise Fail("the server died after its first render")
        sampler = Sampler(srv)
        sampler.start()

        results, lock = [], threading.Lock()
        clients = [Client(i, srv, results, lock) for i in range(THREADS)]
        t0 = time.perf_counter()
        for c in clients:
            c.start()
        deadline = t0 + CLIENT_DEADLINE
        for c in clients:
            c.join(max(0.0, deadline - time.perf_counter()))
        wall = time.perf_counter() - t0
        stuck = [c.tid for c in clients if c.is_alive()]
        if stuck:
            failures.append("client threads %s still running after %.0f s (server hung?)" % (stuck, CLIENT_DEADLINE))
        for c in clients:
            if c.error:
                failures.append("client %d: script error %s" % (c.tid, c.error))

        # the server still answers, and lives
        if srv.proc.poll() is not None:
            failures.append("the server died during the run (exit status %d)" % srv.proc.returncode)
        else:
            try:
                one_render(srv, (96, 80))
            except Fail as e:
                failures.append("after the run: %s" % e)
            if srv.proc.poll() is not None:
                failures.append("the server died after the run (exit status %d)" % srv.proc.returncode)
        sampler.halt.set()
        sampler.join()
        end = srv.rss()

        with lock:
            res = list(results)
        # the figures
        by_kind = {}
        for kind, status, secs, problem in res:
            by_kind.setdefault(kind, {}).setdefault(status, 0)
            by_kind[kind][status] += 1
        print("\n%d client threads x %d requests in %.1f s wall; %d results (a burst counts 3)" % (
            THREADS, REQUESTS, wall, len(res)))
        print("%-15s %s" % ("kind", "status: count"))
        for kind in sorted(by_kind):
            print("%-15s %s" % (kind, ", ".join("%s: %d" % ("closed" if s is None else s, n)
                                                 for s, n in sorted(by_kind[kind].items(), key=lambda x: (x[0] is None, x[0] or 0)))))
        statuses = {}
        for _, status, _, _ in res:
            statuses[status] = statuses.get(status, 0) + 1
        print("all            %s" % ", ".join("%s: %d" % ("none" if s is None else s, n)
                                               for s, n in sorted(statuses.items(), key=lambda x: (x[0] is None, x[0] or 0))))
        lat = sorted(secs for kind, status, secs, _ in res if status == 200 and kind in ("render", "exr", "cookie", "host-ok", "origin-ok", "stream"))
        if lat:
            print("latency of the 200 renders (%d, waiting included): median %.1f ms, min %.1f, max %.1f" % (
                len(lat), 1e3 * statistics.median(lat), 1e3 * lat[0], 1e3 * lat[-1]))
        print("RSS after the first render %.1f MB; peak %.1f MB over %d samples (HWM %.1f MB); at the end %.1f MB" % (
            base[0] / 2**20, sampler.peak / 2**20, sampler.samples, sampler.hwm / 2**20,
            (end[0] if end else 0) / 2**20))

        # the checks
        problems = [(k, s, p) for k, s, _, p in res if p]
        for k, s, p in problems[:30]:
            failures.append("%s (%s): %s" % (k, "no answer" if s is None else s, p))
        if len(problems) > 30:
            failures.append("... and %d more such problems" % (len(problems) - 30))
        valid = [s for k, s, _, _ in res if k in VALID_KINDS or k in ("stream", "burst")]
        busy = sum(1 for s in valid if s == 503)
        print("valid requests: %d, of them 503: %d, 409: %d" % (len(valid), busy, sum(1 for s in valid if s == 409)))
        if valid and busy * 2 > len(valid):
            failures.append("%d of %d valid requests were answered 503 (more than half)" % (busy, len(valid)))
        if not any(s == 200 for k, s, _, _ in res if k in ("render", "exr")):
            failures.append("no valid render was answered 200 during the run")
        if sampler.peak > base[0] + RSS_MARGIN:
            failures.append("peak RSS %.1f MB is more than the RSS after the first render (%.1f MB) + 300 MB" % (
                sampler.peak / 2**20, base[0] / 2**20))
    except Fail as e:
        failures.append(str(e))
    finally:
        if srv is not None:
            err = srv.stop()
            if err:
                failures.append(err)
            else:
                print("SIGINT (no connection open): exit status 0 after %.2f s" % srv.stop_seconds)
            if srv.lines:
                print("server printed %d more lines; the last: %r" % (len(srv.lines), srv.lines[-1][:200]))
            if srv.proc.returncode == 0:
                ctrl_c_with_a_connection_open(build, stack, failures)
    print("total %.1f s" % (time.perf_counter() - t_start))
    if failures:
        print("\nFAIL:")
        for f in failures:
            print("  " + f)
        if srv is not None:
            print(srv.stderr())
        sys.exit(1)
    print("PASS")


if __name__ == "__main__":
    main()
