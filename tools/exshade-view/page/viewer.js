// exshade-view's page: every control is an option of exshade-render (from /api/options), the
// image is /render's PNG drawn 1:1 into <canvas id="image">, and "copy command" gives the
// exshade-render command line of the image shown (docs/VIEWER.md).
//
// The camera is owned by the page: /api/camera gives eye, lookat and up (world) at start, on a
// stack change, a named view and a change of the camera placement options (view, azimuth,
// elevation, distance); from then on every request sends --eye/--lookat/--up explicitly, printed
// with String(x) (the shortest form that reads back to the same double). Drag orbits the eye
// about lookat, shift-drag pans, the wheel zooms.
//
// Rendering: while an input moves, frames at a quarter of the resolution, at most two in flight;
// ~120 ms after the last input (and on mouseup, slider change), the full resolution. Every
// /render carries stream=S (one id per page load), so the server drops a waiting request of ours
// when a newer one comes (409, ignored). A response is painted only if it is newer than the one
// painted. #status's data-frame counts paints; data-rest is "1" when the image shown is the
// full-resolution frame of the current state.
//
// Controls: #opt-NAME holds option NAME's value (a <select> for choices, a checkbox for a flag, a
// text box otherwise; for a number with a range, the text box with the exact value beside a slider
// #opt-NAME-range); only values that differ from the default are sent. #opt-eye/lookat/up are
// read-only: the orbit's. Double-click a label: back to the default.
'use strict';

(() => {
  const $ = (id) => document.getElementById(id);
  const canvas = $('image');
  const ctx = canvas.getContext('2d', { colorSpace: 'srgb' }) || canvas.getContext('2d');
  const statusEl = $('status');
  const errorEl = $('error');

  const REST_DELAY_MS = 120;      // input resting this long: the full-resolution frame
  const MAX_IN_FLIGHT = 2;        // preview requests at once
  const CLICK_SLOP_PX = 3;        // a mouse down/up moving less: a click (pick)
  const CAMERA_OWNED = new Set(['eye', 'lookat', 'up']);
  const PLACEMENT = new Set(['view', 'azimuth', 'elevation', 'distance']); // only /api/camera takes them
  const CAMERA_FRAMING = new Set(['fov', 'ortho', 'res']); // sent to /api/camera too
  // the sliders' span where the option's own is too wide to steer by (the text box takes the
  // option's whole range), and sliders for angles the table gives no range
  const SLIDER_SPAN = { azimuth: [-180, 180], elevation: [-90, 90] };

  const stream = (() => {
    const b = new Uint8Array(12);
    (window.crypto || window.msCrypto).getRandomValues(b);
    return 'p' + Array.from(b, (x) => x.toString(16).padStart(2, '0')).join('');
  })();

  const state = {
    options: [],         // the controls, in the table's order
    byName: new Map(),
    stacks: [],
    stack: 0,
    cam: null,           // {eye, lookat, up}: arrays of 3 numbers (world)
    orbitUp: null,       // the axis horizontal drags turn about
    ready: false,
  };

  // ------------------------------------------------------------------ small helpers

  const enc = (s) => encodeURIComponent(s).replace(/%2C/gi, ',');
  const num = (x) => String(x); // shortest round-trip form of a double
  const vecText = (v) => v.map(num).join(',');
  const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const len = (a) => Math.sqrt(dot(a, a));
  const unit = (a) => { const l = len(a); return l > 0 ? scale(a, 1 / l) : a.slice(); };
  // Rodrigues: v turned by angle (radians) about unit axis k
  const rotate = (v, k, angle) => {
    const c = Math.cos(angle), s = Math.sin(angle);
    return add(add(scale(v, c), scale(cross(k, v), s)), scale(k, dot(k, v) * (1 - c)));
  };
  const parseVec = (v) => {
    if (Array.isArray(v)) return v.map(Number);
    if (v && typeof v === 'object') return [Number(v.x), Number(v.y), Number(v.z)];
    if (typeof v === 'string') return v.split(',').map(Number);
    return null;
  };
  const round3 = (x) => { // three significant digits, for slider values
    if (x === 0 || !isFinite(x)) return x;
    const p = Math.pow(10, Math.floor(Math.log10(Math.abs(x))) - 2);
    return Number((Math.round(x / p) * p).toPrecision(3));
  };

  function showError(msg) {
    errorEl.textContent = msg;
    errorEl.hidden = !msg;
  }

  async function api(path) {
    const r = await fetch(path, { cache: 'no-store', credentials: 'same-origin' });
    if (!r.ok) throw new Error(await responseMessage(r));
    return r;
  }

  async function responseMessage(r) {
    let text = '';
    try { text = (await r.text()).trim(); } catch (e) { /* no body */ }
    if (r.status === 403 && !text) text = 'forbidden: open the address exshade-view printed (with ?token=...)';
    return text ? text.split('\n')[0] : `HTTP ${r.status}`;
  }

  // ------------------------------------------------------------------ the option controls

  function normalizeSections(json) {
    let secs = json && (json.sections || json.options) || json;
    if (Array.isArray(secs) && secs.length && !Array.isArray(secs[0].options) && secs[0].name !== undefined && !secs[0].section) {
      // a flat list of options
      return [{ name: '', options: secs }];
    }
    if (Array.isArray(secs)) {
      if (secs.length && secs[0].section !== undefined && !Array.isArray(secs[0].options)) {
        const by = new Map();
        for (const o of secs) {
          if (!by.has(o.section)) by.set(o.section, []);
          by.get(o.section).push(o);
        }
        return Array.from(by, ([name, options]) => ({ name, options }));
      }
      return secs.map((s) => ({ name: s.name || s.section || s.title || '', options: s.options || [] }));
    }
    if (secs && typeof secs === 'object')
      return Object.entries(secs).map(([name, v]) => ({ name, options: Array.isArray(v) ? v : (v.options || []) }));
    return [];
  }

  function defaultText(d) {
    if (d === undefined || d === null) return '';
    if (typeof d === 'boolean') return d ? '1' : '';
    return String(d);
  }

  function choicesOf(o) {
    let c = o.choices;
    if (typeof c === 'string') c = c ? c.split('|') : [];
    return Array.isArray(c) ? c.map(String) : [];
  }

  function buildControls(json) {
    const host = $('controls');
    host.textContent = '';
    state.options = [];
    state.byName.clear();
    for (const sec of normalizeSections(json)) {
      const opts = sec.options.filter((o) => o && o.name);
      if (!opts.length) continue;
      const det = document.createElement('details');
      det.className = 'section';
      det.open = true;
      const sum = document.createElement('summary');
      sum.textContent = sec.name || 'options';
      det.appendChild(sum);
      for (const raw of opts) {
        const o = makeControl(raw);
        det.appendChild(o.row);
        state.options.push(o);
        state.byName.set(o.name, o);
      }
      host.appendChild(det);
    }
    const light = state.byName.get('light');
    if (light) light.row.appendChild(makeLightWidget());
  }

  function makeControl(raw) {
    const name = String(raw.name).replace(/^-+/, '');
    const def = defaultText(raw.default);
    const help = raw.help ? String(raw.help) : '';
    const choices = choicesOf(raw);
    const valueName = raw.value === undefined || raw.value === null ? 'V' : String(raw.value);
    const isFlag = valueName === '';
    const hasRange = (typeof raw.min === 'number' && typeof raw.max === 'number' && isFinite(raw.min) && isFinite(raw.max)) ||
      (SLIDER_SPAN[name] !== undefined && !choices.length && !isFlag);
    const o = { name, def, help, choices, valueName, integer: !!raw.integer, min: raw.min, max: raw.max };

    const row = document.createElement('div');
    row.className = 'opt';
    row.title = `--${name}${isFlag ? '' : ' ' + valueName}: ${help}${def ? ` (default: ${def})` : ''}`;
    const label = document.createElement('label');
    label.htmlFor = 'opt-' + name;
    label.textContent = name;
    label.title = 'double-click: back to the default';
    row.appendChild(label);
    const box = document.createElement('div');
    box.className = 'value';
    row.appendChild(box);
    o.row = row;

    if (CAMERA_OWNED.has(name)) {
      // the orbit owns the camera: shown read-only, at full precision
      o.kind = 'camera';
      row.classList.add('owned');
      const el = textInput(name);
      el.readOnly = true;
      el.placeholder = 'set by the orbit';
      box.appendChild(el);
      o.el = el;
      o.get = () => null;
    } else if (choices.length) {
      o.kind = 'choice';
      const el = document.createElement('select');
      el.id = 'opt-' + name;
      if (!choices.includes(def)) {
        const d = document.createElement('option');
        d.value = '';
        d.textContent = def ? `(default: ${def})` : '(default)';
        el.appendChild(d);
      }
      for (const c of choices) {
        const op = document.createElement('option');
        op.value = c;
        op.textContent = c;
        el.appendChild(op);
      }
      el.value = choices.includes(def) ? def : '';
      box.appendChild(el);
      o.el = el;
      o.get = () => (el.value === '' || el.value === def ? null : el.value);
      o.reset = () => { el.value = choices.includes(def) ? def : ''; };
      el.addEventListener('change', () => changed(o, 'rest'));
    } else if (isFlag) {
      o.kind = 'flag';
      const on = def === '1' || def === 'true' || def === 'on';
      const el = document.createElement('input');
      el.type = 'checkbox';
      el.id = 'opt-' + name;
      el.checked = on;
      box.appendChild(el);
      o.el = el;
      o.get = () => (el.checked === on ? null : el.checked ? '1' : '0');
      o.reset = () => { el.checked = on; };
      el.addEventListener('change', () => changed(o, 'rest'));
    } else if (hasRange) {
      o.kind = 'number';
      makeNumber(o, box);
    } else {
      o.kind = 'text';
      const el = textInput(name);
      // a default that is a value (numbers, a word) is shown as the value; one said in words is
      // the placeholder ("none", "frames the volume", "-1,1,1: upper left")
      const isValue = name === 'res' || /^[-+0-9.eE]+(,[-+0-9.eE]+)*$/.test(def);
      if (isValue) el.value = def;
      el.placeholder = def;
      box.appendChild(el);
      o.el = el;
      o.reset = () => { el.value = isValue ? def : ''; };
      o.get = () => {
        const v = el.value.trim();
        return v === '' || v === def ? null : v;
      };
      let timer = 0;
      el.addEventListener('input', () => { clearTimeout(timer); timer = setTimeout(() => changed(o, 'rest'), 500); });
      el.addEventListener('change', () => { clearTimeout(timer); changed(o, 'rest'); });
      el.addEventListener('keydown', (e) => { if (e.key === 'Enter') { clearTimeout(timer); changed(o, 'rest'); } });
    }

    label.addEventListener('dblclick', (e) => {
      e.preventDefault();
      if (!o.reset || o.get() === null) return;
      o.reset();
      changed(o, 'rest');
    });

    if (help) {
      const h = document.createElement('div');
      h.className = 'help';
      h.textContent = help + (def && o.kind !== 'choice' ? ` (default: ${def})` : '');
      row.appendChild(h);
    }
    return o;
  }

  function textInput(name) {
    const el = document.createElement('input');
    el.type = 'text';
    el.id = 'opt-' + name;
    el.spellcheck = false;
    el.autocomplete = 'off';
    return el;
  }

  // A number in [min, max]: a slider and a text box with the exact value (id opt-NAME; the slider
  // is opt-NAME-range). The slider is log-scaled over wide positive ranges (max/min > 100), and
  // over [0, max] with max >= 1000 it is 0 then log-scaled from max/1e9 (detail: 0..1e6).
  function makeNumber(o, box) {
    const span = SLIDER_SPAN[o.name];
    const lo = span ? span[0] : Number(o.min), hi = span ? span[1] : Number(o.max);
    const log = lo > 0 && hi / lo > 100;
    const zeroLog = !log && lo === 0 && hi >= 1000 && !o.integer;
    const eps = hi * 1e-9;
    const steps = o.integer && hi - lo <= 1000 ? hi - lo : 1000;
    const range = document.createElement('input');
    range.type = 'range';
    range.id = `opt-${o.name}-range`;
    range.min = '0';
    range.max = String(steps);
    range.step = '1';
    const text = document.createElement('input');
    text.type = 'text';
    text.className = 'num';
    text.id = 'opt-' + o.name;
    text.inputMode = 'decimal';
    text.spellcheck = false;
    text.autocomplete = 'off';
    text.value = o.def;
    box.appendChild(range);
    box.appendChild(text);
    o.el = text;
    o.range = range;

    const toValue = (pos) => {
      const t = pos / steps;
      if (zeroLog) return pos <= 0 ? 0 : round3(Math.min(hi, eps * Math.pow(hi / eps, (pos - 1) / (steps - 1))));
      let v = log ? lo * Math.pow(hi / lo, t) : lo + (hi - lo) * t;
      if (o.integer) v = Math.round(v);
      else v = round3(v);
      return Math.min(hi, Math.max(lo, v));
    };
    const toPos = (v) => {
      if (!isFinite(v)) return 0;
      v = Math.min(hi, Math.max(lo, v));
      if (zeroLog) return v <= 0 ? 0 : Math.max(1, Math.round(1 + (steps - 1) * Math.log(Math.max(v, eps) / eps) / Math.log(hi / eps)));
      const t = log ? Math.log(v / lo) / Math.log(hi / lo) : (hi === lo ? 0 : (v - lo) / (hi - lo));
      return Math.round(t * steps);
    };
    o.syncRange = () => { const v = Number(text.value); if (text.value.trim() !== '' && isFinite(v)) range.value = String(toPos(v)); };
    o.syncRange();
    o.reset = () => { text.value = o.def; o.syncRange(); };
    o.get = () => {
      const v = text.value.trim();
      if (v === '' || v === o.def) return null;
      if (isFinite(Number(v)) && o.def !== '' && Number(v) === Number(o.def)) return null;
      return v;
    };
    range.addEventListener('input', () => { text.value = num(toValue(Number(range.value))); changed(o, 'preview'); });
    range.addEventListener('change', () => { text.value = num(toValue(Number(range.value))); changed(o, 'rest'); });
    range.addEventListener('pointerup', () => settleSoon());
    text.addEventListener('input', () => {
      const v = text.value.trim();
      if (v !== '' && isFinite(Number(v))) { o.syncRange(); changed(o, 'preview'); }
    });
    text.addEventListener('change', () => { o.syncRange(); changed(o, 'rest'); });
    text.addEventListener('keydown', (e) => { if (e.key === 'Enter') { o.syncRange(); changed(o, 'rest'); } });
  }

  function markChanged() {
    for (const o of state.options) if (o.kind !== 'camera') o.row.classList.toggle('changed', o.get() !== null);
  }

  // A control moved: camera placement options re-place the camera, the others re-render.
  function changed(o, mode) {
    markChanged();
    if (o.name === 'light') drawLight();
    if (PLACEMENT.has(o.name)) { fetchCamera(mode); return; }
    touch(mode);
  }

  // ------------------------------------------------------------------ queries

  function value(name) {
    const o = state.byName.get(name);
    return o ? o.get() : null;
  }

  function fullRes() {
    const o = state.byName.get('res');
    const v = (o && o.el.value.trim()) || (o && o.def) || '512,512';
    const m = /^\s*(\d+)\s*,\s*(\d+)\s*$/.exec(v);
    return m ? [Number(m[1]), Number(m[2])] : [512, 512];
  }

  function previewRes() {
    const [w, h] = fullRes();
    const q = (x) => Math.min(x, Math.max(16, Math.round(x / 4)));
    return [q(w), q(h)];
  }

  /// The options of the current state, as a query (no stream): what /render, /api/pick and
  /// /api/command take. `res`: an image size to ask for instead of the state's.
  function optionsQuery(res) {
    const p = [['stack', String(state.stack)]];
    for (const o of state.options) {
      if (PLACEMENT.has(o.name)) continue;
      if (o.kind === 'camera') {
        if (state.cam && state.cam[o.name]) p.push([o.name, vecText(state.cam[o.name])]);
        continue;
      }
      if (o.name === 'res' && res) { p.push(['res', res.join(',')]); continue; }
      const v = o.get();
      if (v !== null) p.push([o.name, v]);
    }
    if (!state.byName.has('res') && res) p.push(['res', res.join(',')]);
    return p.map(([k, v]) => enc(k) + '=' + enc(v)).join('&');
  }

  function cameraQuery(view) {
    const p = [['stack', String(state.stack)]];
    for (const o of state.options) {
      if (o.name === 'view' && view) { p.push(['view', view]); continue; }
      if (!PLACEMENT.has(o.name) && !CAMERA_FRAMING.has(o.name)) continue;
      const v = o.get();
      if (v !== null) p.push([o.name, v]);
    }
    if (view && !state.byName.has('view')) p.push(['view', view]);
    return p.map(([k, v]) => enc(k) + '=' + enc(v)).join('&');
  }

  // ------------------------------------------------------------------ rendering

  const r = {
    seq: 0,            // requests sent
    painted: 0,        // seq of the image painted
    frames: 0,         // paints
    inFlight: 0,
    lastSent: '',      // query of the last request sent
    pendingPreview: false, // a preview is due when a request in flight comes back
    previewQueued: false,  // a preview is due at the end of this task
    restTimer: 0,
    interacting: false,
    restQuery: '',     // options (no stream) of the full-resolution image painted last
    shownRest: '',     // the options of the image shown when it is a full-resolution one, else ''
    errorSeq: 0,
  };

  /// The state changed: 'preview' (an input is moving: a quarter-resolution frame now, the full
  /// one once it rests) or 'rest' (the full resolution now).
  function touch(mode) {
    if (!state.ready) return;
    updateRestFlag();
    if (mode === 'preview') {
      r.interacting = true;
      requestPreview();
      settleSoon();
    } else {
      settle();
    }
  }

  /// data-rest: "1" while the image shown is the full-resolution frame of the current state.
  function updateRestFlag() {
    statusEl.dataset.rest = r.shownRest !== '' && r.shownRest === optionsQuery(null) ? '1' : '0';
  }

  function settleSoon() {
    clearTimeout(r.restTimer);
    r.restTimer = setTimeout(settle, REST_DELAY_MS);
  }

  function settle() {
    clearTimeout(r.restTimer);
    r.restTimer = 0;
    if (!state.ready || !state.cam) return;
    r.interacting = false;
    r.pendingPreview = false;
    r.previewQueued = false;
    send(optionsQuery(null), true);
  }

  // The preview is sent once the current task's events are handled: an input followed at once by
  // its change (a value set from a script, a typed value confirmed) renders only the full frame.
  function requestPreview() {
    if (r.previewQueued) return;
    r.previewQueued = true;
    queueMicrotask(() => {
      if (!r.previewQueued) return; // settled meanwhile
      r.previewQueued = false;
      if (!r.interacting) return;
      if (r.inFlight >= MAX_IN_FLIGHT) { r.pendingPreview = true; return; }
      r.pendingPreview = false;
      send(optionsQuery(previewRes()), false);
    });
  }

  async function send(options, rest) {
    const query = options + '&stream=' + enc(stream);
    if (query === r.lastSent) return; // that image is on its way (or shown)
    r.lastSent = query;
    const id = ++r.seq;
    const t0 = performance.now();
    r.inFlight++;
    try {
      const resp = await fetch('render?' + query, { cache: 'no-store', credentials: 'same-origin' });
      if (resp.status === 409) return; // superseded by a newer request of ours
      if (!resp.ok) {
        const msg = await responseMessage(resp);
        if (id > r.painted && id >= r.errorSeq) { r.errorSeq = id; showError(msg); }
        if (r.lastSent === query) r.lastSent = ''; // the same state may be asked again
        return;
      }
      const seconds = resp.headers.get('X-Render-Seconds');
      const sceneSeconds = resp.headers.get('X-Scene-Seconds');
      const blob = await resp.blob();
      const bmp = await createImageBitmap(blob, { colorSpaceConversion: 'none', premultiplyAlpha: 'none' });
      if (id <= r.painted) { if (bmp.close) bmp.close(); return; }
      paint(bmp, { id, options, query, rest, ms: performance.now() - t0, seconds, sceneSeconds });
    } catch (e) {
      if (id > r.painted) showError('request failed: ' + (e && e.message ? e.message : e));
      if (r.lastSent === query) r.lastSent = '';
    } finally {
      r.inFlight--;
      if (r.pendingPreview && r.interacting) requestPreview();
    }
  }

  function paint(bmp, f) {
    r.painted = f.id;
    if (canvas.width !== bmp.width) canvas.width = bmp.width;
    if (canvas.height !== bmp.height) canvas.height = bmp.height;
    ctx.globalCompositeOperation = 'copy';
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(bmp, 0, 0);
    const bw = bmp.width, bh = bmp.height;
    if (bmp.close) bmp.close();
    const [W, H] = fullRes();
    canvas.style.width = W + 'px';
    canvas.style.aspectRatio = `${W} / ${H}`;
    if (f.id >= r.errorSeq) showError('');

    r.shownRest = f.rest ? f.options : '';
    if (f.rest) {
      r.restQuery = f.options;
      $('save-png').href = 'render?' + f.options;
      $('save-exr').href = 'render?' + f.options + '&format=exr';
    }
    r.frames++;
    const ms = Math.round(f.ms);
    statusEl.dataset.frame = String(r.frames);
    updateRestFlag();
    statusEl.dataset.query = f.query;
    statusEl.dataset.ms = String(ms);
    const header = (x) => (x !== null && x !== undefined && x !== '' && isFinite(Number(x)) ? Number(x) : null);
    const time = (t) => (t < 0.1 ? (t * 1000).toFixed(1) + ' ms' : t.toFixed(3) + ' s');
    const secs = header(f.seconds), scene = header(f.sceneSeconds);
    statusEl.textContent = `${bw}×${bh}${f.rest ? '' : ' (preview)'}` +
      (scene !== null && scene > 0 ? ` · scene ${time(scene)}` : '') +
      (secs !== null ? ` · render ${time(secs)}` : '') +
      ` · ${ms} ms to paint`;
  }

  // ------------------------------------------------------------------ the camera

  function setCamera(c) {
    const eye = parseVec(c.eye), lookat = parseVec(c.lookat), up = parseVec(c.up);
    if (!eye || !lookat || !up || [...eye, ...lookat, ...up].some((x) => !isFinite(x))) throw new Error('/api/camera: no eye, lookat and up');
    state.cam = { eye, lookat, up };
    state.orbitUp = unit(up);
    showCamera();
  }

  function showCamera() {
    for (const n of CAMERA_OWNED) {
      const o = state.byName.get(n);
      if (o && state.cam) o.el.value = vecText(state.cam[n]);
    }
  }

  let cameraSeq = 0;
  async function fetchCamera(mode, view) {
    const id = ++cameraSeq;
    try {
      const c = await (await api('api/camera?' + cameraQuery(view))).json();
      if (id !== cameraSeq) return;
      setCamera(c);
      const o = state.byName.get('view');
      if (view && o && o.kind === 'choice' && o.choices.includes(view)) { o.el.value = view; markChanged(); }
      touch(mode || 'rest');
    } catch (e) {
      if (id === cameraSeq) showError(e.message);
    }
  }

  // Orbit: horizontal drags turn the eye about the orbit's up axis, vertical ones about the
  // camera's right axis, short of the poles; the up sent is the orbit axis made orthogonal to
  // the viewing direction.
  function orbit(dx, dy) {
    const c = state.cam;
    const h = canvas.clientHeight || 512;
    const k = Math.PI / h; // a drag over the image's height: half a turn
    let off = sub(c.eye, c.lookat);
    const dist = len(off);
    const axis = state.orbitUp;
    off = rotate(off, axis, -dx * k);
    const fwd = unit(scale(off, -1));
    let right = cross(fwd, axis);
    if (len(right) < 1e-9) right = cross(fwd, unit(c.up));
    right = unit(right);
    // the angle from the axis, kept within [1, 179] degrees
    const polar = Math.acos(Math.max(-1, Math.min(1, dot(unit(off), axis))));
    const minP = Math.PI / 180, maxP = Math.PI - minP;
    // a turn about right by +t moves the eye away from the axis (the polar angle grows by t):
    // a drag down lifts the eye
    const target = Math.max(minP, Math.min(maxP, polar - dy * k));
    off = rotate(off, right, target - polar);
    off = scale(unit(off), dist);
    const f2 = unit(scale(off, -1));
    let up = sub(axis, scale(f2, dot(axis, f2)));
    if (len(up) < 1e-9) up = c.up;
    c.eye = add(c.lookat, off);
    c.up = unit(up);
    showCamera();
  }

  function pan(dx, dy) {
    const c = state.cam;
    const off = sub(c.eye, c.lookat);
    const dist = len(off);
    const fwd = unit(scale(off, -1));
    const right = unit(cross(fwd, c.up));
    const up = unit(cross(right, fwd));
    const fov = Number(value('fov') || (state.byName.get('fov') || {}).def || 30);
    const h = canvas.clientHeight || 512;
    const perPx = (2 * dist * Math.tan((fov * Math.PI) / 360)) / h;
    const move = add(scale(right, -dx * perPx), scale(up, dy * perPx));
    c.eye = add(c.eye, move);
    c.lookat = add(c.lookat, move);
    showCamera();
  }

  function zoom(factor) {
    const c = state.cam;
    c.eye = add(c.lookat, scale(sub(c.eye, c.lookat), factor));
    showCamera();
  }

  // ------------------------------------------------------------------ mouse on the image

  const drag = { active: false, moved: false, x0: 0, y0: 0, x: 0, y: 0, pan: false, id: null };

  canvas.addEventListener('pointerdown', (e) => {
    if (e.button !== 0 || !state.cam) return;
    drag.active = true;
    drag.moved = false;
    drag.x0 = drag.x = e.clientX;
    drag.y0 = drag.y = e.clientY;
    drag.pan = e.shiftKey;
    drag.id = e.pointerId;
    try { canvas.setPointerCapture(e.pointerId); } catch (err) { /* not capturable */ }
    e.preventDefault();
  });

  canvas.addEventListener('pointermove', (e) => {
    if (!drag.active || e.pointerId !== drag.id) return;
    if (!drag.moved && Math.hypot(e.clientX - drag.x0, e.clientY - drag.y0) <= CLICK_SLOP_PX) return;
    if (!drag.moved) {
      drag.moved = true;
      canvas.classList.add(drag.pan ? 'panning' : 'dragging');
    }
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX;
    drag.y = e.clientY;
    if (!dx && !dy) return;
    if (drag.pan || e.shiftKey) pan(dx, dy); else orbit(dx, dy);
    touch('preview');
  });

  function endDrag(e, cancelled) {
    if (!drag.active || e.pointerId !== drag.id) return;
    drag.active = false;
    canvas.classList.remove('dragging', 'panning');
    try { canvas.releasePointerCapture(e.pointerId); } catch (err) { /* released */ }
    if (drag.moved) { settle(); return; }
    if (!cancelled) pick(e);
  }
  canvas.addEventListener('pointerup', (e) => endDrag(e, false));
  canvas.addEventListener('pointercancel', (e) => endDrag(e, true));

  canvas.addEventListener('wheel', (e) => {
    if (!state.cam) return;
    e.preventDefault();
    let d = e.deltaY;
    if (e.deltaMode === 1) d *= 33; else if (e.deltaMode === 2) d *= 400;
    zoom(Math.exp(Math.max(-500, Math.min(500, d)) * 0.0015));
    touch('preview');
  }, { passive: false });

  // Click: the point of interest where the ray's opacity crosses one half.
  async function pick(e) {
    const [W, H] = fullRes();
    const rect = canvas.getBoundingClientRect();
    const cw = canvas.clientWidth || rect.width, ch = canvas.clientHeight || rect.height;
    const ox = e.clientX - rect.left - canvas.clientLeft, oy = e.clientY - rect.top - canvas.clientTop;
    const px = Math.round((ox * W) / cw * 100) / 100, py = Math.round((oy * H) / ch * 100) / 100;
    if (px < 0 || py < 0 || px > W || py > H) return;
    try {
      const j = await (await api(`api/pick?${optionsQuery(null)}&x=${num(px)}&y=${num(py)}`)).json();
      if (!j.hit) {
        showError('');
        statusEl.textContent = `no surface at (${px}, ${py}): focus unchanged`;
        return;
      }
      const o = state.byName.get('focus');
      if (o) {
        o.el.value = vecText(parseVec(j.point));
        changed(o, 'rest');
      }
    } catch (err) {
      showError(err.message);
    }
  }

  // ------------------------------------------------------------------ the light sphere

  const lightState = { canvas: null, ctx: null, size: 110, drag: false };

  function lightVector() {
    const o = state.byName.get('light');
    let v = o ? parseVec(o.el.value.trim() || '') : null;
    if (!v || v.length !== 3 || v.some((x) => !isFinite(x))) v = parseVec((o && o.def.split(':')[0]) || '-1,1,1');
    if (!v || v.length !== 3 || v.some((x) => !isFinite(x)) || len(v) === 0) v = [-1, 1, 1];
    return unit(v);
  }

  function makeLightWidget() {
    const wrap = document.createElement('div');
    wrap.className = 'light-widget';
    const c = document.createElement('canvas');
    c.id = 'light';
    const dpr = Math.max(1, Math.min(3, window.devicePixelRatio || 1));
    c.width = c.height = Math.round(lightState.size * dpr);
    c.title = 'drag: the direction to the light (camera space: x right, y up, toward the viewer)';
    wrap.appendChild(c);
    const note = document.createElement('span');
    note.textContent = 'drag the dot: where the light comes from, as seen from the eye';
    wrap.appendChild(note);
    lightState.canvas = c;
    lightState.ctx = c.getContext('2d');
    const at = (e) => {
      const rc = c.getBoundingClientRect();
      let x = ((e.clientX - rc.left) / rc.width) * 2 - 1;
      let y = -(((e.clientY - rc.top) / rc.height) * 2 - 1);
      const l = Math.hypot(x, y);
      if (l > 1) { x /= l; y /= l; }
      const z = Math.sqrt(Math.max(0, 1 - x * x - y * y));
      const o = state.byName.get('light');
      const f = (t) => num(Number(t.toFixed(4)) + 0); // + 0: no "-0"
      if (o) o.el.value = `${f(x)},${f(y)},${f(z)}`;
    };
    c.addEventListener('pointerdown', (e) => {
      if (e.button !== 0) return;
      lightState.drag = true;
      try { c.setPointerCapture(e.pointerId); } catch (err) { /* not capturable */ }
      at(e);
      lightMoved('preview');
      e.preventDefault();
    });
    c.addEventListener('pointermove', (e) => { if (lightState.drag) { at(e); lightMoved('preview'); } });
    const up = (e) => {
      if (!lightState.drag) return;
      lightState.drag = false;
      try { c.releasePointerCapture(e.pointerId); } catch (err) { /* released */ }
      lightMoved('rest');
    };
    c.addEventListener('pointerup', up);
    c.addEventListener('pointercancel', up);
    return wrap;
  }

  function lightMoved(mode) {
    const o = state.byName.get('light');
    if (o) changed(o, mode);
    else drawLight();
  }

  function drawLight() {
    const c = lightState.canvas;
    if (!c) return;
    const g = lightState.ctx;
    const n = c.width, rad = n / 2 - 2;
    const l = lightVector();
    const img = g.createImageData(n, n);
    const d = img.data;
    for (let j = 0; j < n; ++j) {
      for (let i = 0; i < n; ++i) {
        const x = (i + 0.5 - n / 2) / rad, y = -(j + 0.5 - n / 2) / rad;
        const rr = x * x + y * y;
        const k = (j * n + i) * 4;
        if (rr > 1) { d[k + 3] = 0; continue; }
        const z = Math.sqrt(1 - rr);
        const s = 0.12 + 0.88 * Math.max(0, x * l[0] + y * l[1] + z * l[2]);
        const v = Math.round(255 * Math.pow(s, 1 / 2.2));
        d[k] = v; d[k + 1] = v; d[k + 2] = Math.min(255, v + 6);
        d[k + 3] = rr > 0.985 ? Math.round(255 * (1 - rr) / 0.015) : 255;
      }
    }
    g.putImageData(img, 0, 0);
    const cx = n / 2 + l[0] * rad, cy = n / 2 - l[1] * rad;
    g.beginPath();
    g.arc(cx, cy, Math.max(4, n / 22), 0, 2 * Math.PI);
    g.lineWidth = Math.max(1.5, n / 70);
    g.strokeStyle = '#ffcf4a';
    if (l[2] >= 0) { g.fillStyle = '#ffcf4a'; g.fill(); }
    g.stroke();
  }

  // ------------------------------------------------------------------ stacks, views, buttons

  function stacksOf(json) {
    const list = Array.isArray(json) ? json : (json && json.stacks) || [];
    return list.map((s, i) => ({ ...s, index: s.index !== undefined ? Number(s.index) : i }));
  }

  function buildStacks() {
    const sel = $('stack');
    sel.textContent = '';
    for (const s of state.stacks) {
      const op = document.createElement('option');
      op.value = String(s.index);
      op.textContent = s.name || `stack ${s.index}`;
      sel.appendChild(op);
    }
    sel.value = String(state.stack);
    $('stack-row').hidden = state.stacks.length <= 1;
  }

  function buildViews() {
    const host = $('views');
    host.textContent = '';
    const s = state.stacks.find((x) => x.index === state.stack);
    const views = (s && Array.isArray(s.views)) ? s.views : [];
    for (const v of views) {
      const b = document.createElement('button');
      b.type = 'button';
      b.id = 'view-' + v;
      b.textContent = v;
      b.title = `look from the ${v} side (--view ${v})`;
      b.addEventListener('click', () => {
        fetchCamera('rest', v); // the view control shows v once the camera is there
      });
      host.appendChild(b);
    }
  }

  $('stack').addEventListener('change', () => {
    state.stack = Number($('stack').value);
    buildViews();
    const o = state.byName.get('view');
    if (o && o.kind === 'choice') { o.el.value = o.choices.includes(o.def) ? o.def : ''; markChanged(); }
    fetchCamera('rest');
  });

  $('reset-camera').addEventListener('click', () => fetchCamera('rest'));

  $('copy-command').addEventListener('click', async () => {
    const options = r.restQuery || optionsQuery(null);
    try {
      const text = (await (await api('api/command?' + options)).text()).trim();
      const ta = $('command');
      ta.value = text;
      ta.dataset.query = options;
      try { if (navigator.clipboard && navigator.clipboard.writeText) await navigator.clipboard.writeText(text); }
      catch (err) { /* no clipboard here: the text is in the box */ }
    } catch (err) {
      showError(err.message);
    }
  });

  // ------------------------------------------------------------------ start

  async function start() {
    const url = new URL(location.href);
    if (url.searchParams.has('token')) { // the server has set the cookie: keep the token out of sight
      url.searchParams.delete('token');
      history.replaceState(null, '', url.pathname + (url.searchParams.toString() ? '?' + url.searchParams : '') + url.hash);
    }
    try {
      const [opts, stacks] = await Promise.all([
        api('api/options').then((x) => x.json()),
        api('api/stacks').then((x) => x.json()),
      ]);
      buildControls(opts);
      state.stacks = stacksOf(stacks);
      if (state.stacks.length && !state.stacks.some((s) => s.index === state.stack)) state.stack = state.stacks[0].index;
      buildStacks();
      buildViews();
      drawLight();
      markChanged();
      const [W, H] = fullRes();
      canvas.width = W;
      canvas.height = H;
      canvas.style.width = W + 'px';
      canvas.style.aspectRatio = `${W} / ${H}`;
      statusEl.textContent = 'rendering…';
      state.ready = true;
      await fetchCamera('rest');
    } catch (e) {
      showError(e.message);
      statusEl.textContent = 'not started';
    }
  }

  start();
})();
