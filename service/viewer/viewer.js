// Terrell's viewer: renders through POST v1/render while the controls move, uploads scenes,
// starts and follows batches. Plain JavaScript, relative URLs only (the page works under a
// proxy's path prefix), no inline script (the service's Content-Security-Policy forbids it).
'use strict';

const $ = (id) => document.getElementById(id);
const DEG = Math.PI / 180;
const BETA_MAX = 0.999;
const RAPIDITY_MAX = Math.atanh(BETA_MAX);
const SLIDER_STEPS = 1000;
const STAGES = [
  ['queue', 'queue'],
  ['scene_load', 'scene'],
  ['faces_render', 'faces'],
  ['faces_transfer', 'transfer'],
  ['sphere', 'sphere/lookup'],
  ['readback', 'readback'],
  ['encode', 'encode'],
];

// ---- small helpers ----

function round(x, digits = 9) {
  const f = 10 ** digits;
  const r = Math.round(x * f) / f;
  return Object.is(r, -0) ? 0 : r;
}

function num(id, fallback = 0) {
  const v = parseFloat($(id).value);
  return Number.isFinite(v) ? v : fallback;
}

function setNum(id, v, digits = 4) {
  $(id).value = String(round(v, digits));
}

function authHeaders(extra = {}) {
  const h = { ...extra };
  const token = $('token').value.trim();
  if (token) h.Authorization = 'Bearer ' + token;
  return h;
}

// A thrown error carrying a problem+json answer (or a plain message).
class ProblemError extends Error {
  constructor(status, problem) {
    super(problem.detail || problem.title || 'HTTP ' + status);
    this.status = status;
    this.problem = problem;
  }
}

async function problemOf(response) {
  let p = {};
  try {
    p = await response.json();
  } catch (_) {
    p = { title: response.statusText };
  }
  if (typeof p !== 'object' || p === null) p = {};
  if (!p.title) p.title = 'HTTP ' + response.status;
  return new ProblemError(response.status, p);
}

async function api(path, options = {}) {
  const r = await fetch(path, { ...options, headers: authHeaders(options.headers || {}) });
  if (!r.ok) throw await problemOf(r);
  return r;
}

function showError(err) {
  const box = $('error');
  if (!err) {
    box.hidden = true;
    return;
  }
  const p = err.problem || { title: 'Error', detail: err.message };
  $('error-title').textContent = p.title || 'Error';
  $('error-detail').textContent = p.detail || err.message || '';
  $('error-field').textContent = p.field ? '(' + p.field + ')' : '';
  box.hidden = false;
  if (err.status === 401) $('token').focus();
}

// Server-Timing: "name;dur=1.2, other;desc=\"a, b\"" -> {name: {dur, desc}}; commas inside
// quotes stay in the value.
function parseServerTiming(header) {
  const out = {};
  if (!header) return out;
  const parts = [];
  let cur = '';
  let quoted = false;
  for (const ch of header) {
    if (ch === '"') quoted = !quoted;
    if (ch === ',' && !quoted) {
      parts.push(cur);
      cur = '';
    } else {
      cur += ch;
    }
  }
  parts.push(cur);
  for (const part of parts) {
    const [name, ...params] = part.split(';').map((s) => s.trim());
    if (!name) continue;
    const m = {};
    for (const p of params) {
      const eq = p.indexOf('=');
      if (eq < 0) continue;
      const key = p.slice(0, eq).trim();
      let value = p.slice(eq + 1).trim();
      if (value.startsWith('"') && value.endsWith('"')) value = value.slice(1, -1);
      m[key] = key === 'dur' ? parseFloat(value) : value;
    }
    out[name] = m;
  }
  return out;
}

// A stacked bar of stage durations (ms) into `bar`, with a legend into `legend`.
function drawStages(bar, legend, durations) {
  bar.replaceChildren();
  if (legend) legend.replaceChildren();
  const sum = STAGES.reduce((s, [k]) => s + (durations[k] || 0), 0);
  for (const [key, label] of STAGES) {
    const ms = durations[key] || 0;
    if (sum > 0 && ms > 0) {
      const seg = document.createElement('span');
      seg.className = 's-' + key;
      seg.style.width = (100 * ms) / sum + '%';
      seg.title = label + ' ' + ms.toFixed(1) + ' ms';
      bar.append(seg);
    }
    if (legend) {
      const item = document.createElement('span');
      const swatch = document.createElement('i');
      swatch.className = 's-' + key;
      item.append(swatch, label + ' ' + ms.toFixed(1) + ' ms');
      legend.append(item);
    }
  }
}

// ---- the view: pose, motion and the request ----

const view = { yaw: 0, pitch: 0, home: null };

function betaFromSlider() {
  return Math.tanh((RAPIDITY_MAX * $('beta-slider').valueAsNumber) / SLIDER_STEPS);
}

function sliderFromBeta(beta) {
  const b = Math.min(Math.abs(beta), BETA_MAX);
  $('beta-slider').value = String(Math.round((SLIDER_STEPS * Math.atanh(b)) / RAPIDITY_MAX));
}

// Camera -> world: a turn about +Y by yaw after one about +X by pitch ([x, y, z, w]).
function orientation() {
  const y = (num('yaw') * DEG) / 2;
  const p = (num('pitch') * DEG) / 2;
  const [sy, cy, sp, cp] = [Math.sin(y), Math.cos(y), Math.sin(p), Math.cos(p)];
  return [cy * sp, sy * cp, -sy * sp, cy * cp].map((v) => round(v));
}

// The world direction for azimuth/elevation in degrees (azimuth 0: -Z, 90: -X; elevation up).
function direction(azDeg, elDeg) {
  const a = azDeg * DEG;
  const e = elDeg * DEG;
  return [-Math.sin(a) * Math.cos(e), Math.sin(e), -Math.cos(a) * Math.cos(e)];
}

function velocity(beta) {
  return direction(num('motion-az'), num('motion-el')).map((c) => round(beta * c));
}

function setPoseFromView(v) {
  const [px, py, pz] = v.position;
  setNum('pos-x', px);
  setNum('pos-y', py);
  setNum('pos-z', pz);
  const [x, y, z, w] = v.orientation;
  // The camera's forward (-Z) in world axes.
  const fx = -2 * (x * z + w * y);
  const fy = -2 * (y * z - w * x);
  const fz = -(1 - 2 * (x * x + y * y));
  const pitch = Math.asin(Math.max(-1, Math.min(1, fy))) / DEG;
  const yaw = Math.atan2(-fx, -fz) / DEG;
  setNum('yaw', yaw);
  setNum('pitch', pitch);
  setNum('motion-az', yaw);
  setNum('motion-el', pitch);
  if (v.fov_y && $('projection').value === 'perspective') setNum('fov', v.fov_y, 3);
}

function linearFromHex(hex) {
  const c = [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16) / 255);
  return c.map((s) => round(s <= 0.04045 ? s / 12.92 : ((s + 0.055) / 1.055) ** 2.4, 6));
}

function sceneSpec() {
  const scene = {};
  const id = $('scene').value;
  if (id) scene.id = id;
  const kind = $('background-kind').value;
  if (kind === 'color') scene.background = { color: linearFromHex($('background-color').value) };
  if (kind === 'stars') {
    scene.background = { stars: { count: Math.max(0, Math.round(num('star-count', 4000))) } };
  }
  return Object.keys(scene).length ? scene : null;
}

// Image and render settings shared by single frames and batches.
function imageSpec() {
  const size = parseInt($('size').value, 10);
  const projection = $('projection').value;
  const image = { width: size, height: size };
  if (projection !== 'perspective') image.projection = projection;
  if (projection === 'equirect') image.height = size / 2;
  if (projection !== 'equirect') image.fov_y = round(num('fov', 90), 4);
  const exposure = num('exposure');
  if (exposure !== 0) image.exposure = exposure;
  if ($('tonemap').value !== 'clamp') image.tonemap = $('tonemap').value;
  return image;
}

function renderSpec() {
  const render = { method: $('method').value };
  if (render.method !== 'plain') {
    const effects = {};
    if ($('doppler').checked) effects.doppler = true;
    if ($('searchlight').checked) effects.searchlight = true;
    if (Object.keys(effects).length) render.effects = effects;
  }
  if ($('sky-reuse').checked) render.sky_reuse = true;
  return render;
}

function position() {
  return [num('pos-x'), num('pos-y'), num('pos-z')];
}

function currentBeta() {
  const typed = parseFloat($('beta').value);
  return Number.isFinite(typed) ? typed : betaFromSlider();
}

function buildRequest() {
  const req = {};
  const scene = sceneSpec();
  if (scene) req.scene = scene;
  if (view.home) {
    req.observer = {
      position: position(),
      orientation: orientation(),
      velocity: velocity(currentBeta()),
    };
  }
  req.image = imageSpec();
  req.render = renderSpec();
  return req;
}

function shellQuote(s) {
  return "'" + s.replace(/'/g, "'\\''") + "'";
}

function showRequest(req) {
  const text = JSON.stringify(req, null, 2);
  $('request-json').textContent = text;
  const base = new URL('v1/render', document.baseURI).href;
  const auth = $('token').value.trim() ? ' -H "Authorization: Bearer $TERRELL_TOKEN"' : '';
  $('curl-command').textContent =
    'curl -X POST ' + shellQuote(base) + auth + " -H 'Content-Type: application/json' -d " +
    shellQuote(JSON.stringify(req)) + ' -o frame.png';
}

// ---- rendering: the newest request wins ----
// One request is in flight at a time. A change while it runs replaces the waiting request (only
// the newest is kept); when the running one answers, the waiting one goes. A running request is
// aborted when the scene changes or a newer one has waited longer than kSupersedeMs; an answer
// that is no longer the newest is shown only while nothing newer has been shown. Aborting a
// fetch does not stop the server's render, so aborting every superseded request would only pile
// up work there.

const kSupersedeMs = 1500;
const renderer = {
  running: null, waiting: null, shownSeq: 0, seq: 0, url: null, blob: null, timer: null,
};

function requestRender(options = {}) {
  const req = buildRequest();
  showRequest(req);
  const job = { req, seq: ++renderer.seq, asJson: !view.home };
  if (renderer.running && (options.abort || renderer.running.asJson)) {
    renderer.running.controller.abort();
    renderer.running = null;
  }
  if (renderer.running) {
    renderer.waiting = job;
    clearTimeout(renderer.timer);
    renderer.timer = setTimeout(() => {
      if (renderer.running && renderer.waiting) {
        renderer.running.controller.abort();
        renderer.running = null;
        startNext();
      }
    }, kSupersedeMs);
    return;
  }
  startJob(job);
}

function startNext() {
  const next = renderer.waiting;
  renderer.waiting = null;
  if (next) startJob(next);
}

function showFrame(blob, job, timing, started) {
  if (job.seq < renderer.shownSeq) return;
  renderer.shownSeq = job.seq;
  const url = URL.createObjectURL(blob);
  renderer.blob = blob;
  const img = $('frame');
  img.src = url;
  img.dataset.seq = String(job.seq);
  img.dataset.request = JSON.stringify(job.req);
  if (renderer.url) URL.revokeObjectURL(renderer.url);
  renderer.url = url;
  $('image-wrap').classList.toggle('wide', job.req.image.projection === 'equirect');
  const t = parseServerTiming(timing);
  const durations = {};
  for (const [k] of STAGES) durations[k] = t[k] ? t[k].dur || 0 : 0;
  drawStages($('timing-bar'), $('timing-legend'), durations);
  const total = t.total ? t.total.dur : 0;
  const tiles = t.tiles && t.tiles.desc ? '; tiles: ' + t.tiles.desc : '';
  $('timing-total').textContent =
    'server ' + total.toFixed(1) + ' ms, round trip ' + (performance.now() - started).toFixed(0) +
    ' ms' + tiles;
  showError(null);
  document.body.dataset.frames = String((parseInt(document.body.dataset.frames || '0', 10) || 0) + 1);
}

// POST v1/render. A scene id the service no longer holds (evicted, or another replica behind a
// load balancer) is uploaded again from the files this page sent, once, and the frame retried.
async function renderOnce(job, signal) {
  const post = () => api('v1/render', {
    method: 'POST',
    headers: {
      'Content-Type': 'application/json',
      Accept: job.asJson ? 'application/json' : 'image/png',
    },
    body: JSON.stringify(job.req),
    signal,
  });
  try {
    return await post();
  } catch (err) {
    const id = job.req.scene && job.req.scene.id;
    const files = id && uploadedFiles.get(id);
    if (!(err instanceof ProblemError) || err.status !== 404 || !files) throw err;
    await api('v1/scenes', { method: 'POST', body: formOf(files), signal });
    return post();
  }
}

async function startJob(job) {
  const controller = new AbortController();
  renderer.running = { ...job, controller };
  $('busy').hidden = false;
  const started = performance.now();
  try {
    const r = await renderOnce(job, controller.signal);
    const timing = r.headers.get('Server-Timing');
    let blob;
    if (job.asJson) {
      const answer = await r.json();
      const bytes = Uint8Array.from(atob(answer.image_base64), (c) => c.charCodeAt(0));
      blob = new Blob([bytes], { type: answer.content_type });
      // The service's default pose: from now on the requests name it (the one shown stays
      // the request that gave this frame).
      view.home = answer.view;
      setPoseFromView(answer.view);
    } else {
      blob = await r.blob();
    }
    showFrame(blob, job, timing, started);
  } catch (err) {
    if (err.name === 'AbortError') return;
    if (job.seq >= renderer.shownSeq) {
      renderer.shownSeq = job.seq;
      showError(err);
      document.body.dataset.errors = String((parseInt(document.body.dataset.errors || '0', 10) || 0) + 1);
    }
  } finally {
    if (renderer.running && renderer.running.seq === job.seq) {
      renderer.running = null;
      $('busy').hidden = true;
      clearTimeout(renderer.timer);
      startNext();
    }
  }
}

// Input events arrive faster than frames: at most one request per animation frame.
let scheduled = false;
function scheduleRender() {
  if (scheduled) return;
  scheduled = true;
  requestAnimationFrame(() => {
    scheduled = false;
    requestRender();
  });
}

function resetView() {
  view.home = null;
  requestRender({ abort: true });
}

// ---- controls ----

function wireControls() {
  $('beta-slider').addEventListener('input', () => {
    setNum('beta', betaFromSlider(), 6);
    scheduleRender();
  });
  $('beta').addEventListener('change', () => {
    sliderFromBeta(num('beta'));
    scheduleRender();
  });
  for (const id of ['motion-az', 'motion-el', 'pos-x', 'pos-y', 'pos-z', 'yaw', 'pitch', 'fov',
    'exposure', 'star-count']) {
    $(id).addEventListener('change', scheduleRender);
  }
  for (const id of ['method', 'size', 'sky-reuse', 'doppler', 'searchlight', 'tonemap',
    'background-kind', 'background-color']) {
    $(id).addEventListener('change', scheduleRender);
  }
  $('projection').addEventListener('change', () => {
    const p = $('projection').value;
    if (p === 'fisheye' && num('fov') < 120) setNum('fov', 180);
    if (p === 'perspective' && num('fov') >= 179) setNum('fov', view.home ? view.home.fov_y : 90);
    scheduleRender();
  });
  $('scene').addEventListener('change', resetView);
  $('reset-view').addEventListener('click', resetView);
  $('motion-along-view').addEventListener('click', () => {
    setNum('motion-az', num('yaw'));
    setNum('motion-el', num('pitch'));
    scheduleRender();
  });
  $('token').value = sessionStorage.getItem('terrell-token') || '';
  $('token').addEventListener('change', () => {
    sessionStorage.setItem('terrell-token', $('token').value.trim());
    refreshScenes();
    resetView();
  });
  $('copy-json').addEventListener('click', () => copyText($('request-json').textContent));
  $('copy-curl').addEventListener('click', () => copyText($('curl-command').textContent));
  $('controls').addEventListener('submit', (e) => e.preventDefault());
}

async function copyText(text) {
  try {
    await navigator.clipboard.writeText(text);
  } catch (_) {
    // Not a secure context (plain http off localhost): leave the text selected for Ctrl+C.
    const sel = window.getSelection();
    const range = document.createRange();
    range.selectNodeContents($('request-box'));
    sel.removeAllRanges();
    sel.addRange(range);
  }
}

function turn(dyaw, dpitch) {
  setNum('yaw', (((num('yaw') + dyaw + 540) % 360) - 180));
  setNum('pitch', Math.max(-89.9, Math.min(89.9, num('pitch') + dpitch)));
  scheduleRender();
}

function wireDragAndKeys() {
  const wrap = $('image-wrap');
  let drag = null;
  wrap.addEventListener('pointerdown', (e) => {
    drag = { x: e.clientX, y: e.clientY };
    wrap.setPointerCapture(e.pointerId);
  });
  wrap.addEventListener('pointermove', (e) => {
    if (!drag) return;
    // Grab the world: the image follows the pointer, so the camera turns the other way.
    const degPerPx = num('fov', 90) / Math.max(1, wrap.clientHeight);
    turn((e.clientX - drag.x) * degPerPx, (e.clientY - drag.y) * degPerPx);
    drag = { x: e.clientX, y: e.clientY };
  });
  const end = () => {
    drag = null;
  };
  wrap.addEventListener('pointerup', end);
  wrap.addEventListener('pointercancel', end);
  wrap.addEventListener('wheel', (e) => {
    e.preventDefault();
    const max = $('projection').value === 'fisheye' ? 360 : 170;
    setNum('fov', Math.max(5, Math.min(max, num('fov', 90) * Math.exp(e.deltaY * 0.001))), 3);
    scheduleRender();
  }, { passive: false });
  document.addEventListener('keydown', (e) => {
    const t = e.target;
    const typing = t instanceof HTMLInputElement || t instanceof HTMLSelectElement ||
      t instanceof HTMLTextAreaElement;
    if (typing || $('render-view').hidden || e.ctrlKey || e.metaKey || e.altKey) return;
    const steps = { ArrowLeft: [5, 0], ArrowRight: [-5, 0], ArrowUp: [0, 5], ArrowDown: [0, -5] };
    if (steps[e.key]) {
      e.preventDefault();
      turn(...steps[e.key]);
    } else if (e.key === '+' || e.key === '=' || e.key === '-' || e.key === '_') {
      e.preventDefault();
      const up = e.key === '+' || e.key === '=';
      const s = $('beta-slider');
      s.value = String(Math.max(0, Math.min(SLIDER_STEPS, s.valueAsNumber + (up ? 25 : -25))));
      setNum('beta', betaFromSlider(), 6);
      scheduleRender();
    }
  });
}

// ---- scenes ----

async function refreshScenes(select) {
  try {
    const r = await api('v1/scenes');
    const { scenes } = await r.json();
    const sel = $('scene');
    const keep = select || sel.value;
    sel.replaceChildren(new Option('box room (built in)', ''));
    for (const s of scenes) {
      const label = s.id.slice(0, 19) + '… (' + s.triangles + ' triangles, ' +
        Math.round(s.bytes / 1024) + ' KiB)';
      sel.append(new Option(label, s.id));
    }
    sel.value = [...sel.options].some((o) => o.value === keep) ? keep : '';
  } catch (err) {
    if (err.status !== 401) $('upload-status').textContent = 'scenes: ' + err.message;
  }
}

// The files of each scene this page uploaded, by id, to send again when the service has lost it.
const uploadedFiles = new Map();

function formOf(files) {
  const form = new FormData();
  for (const f of files) form.append(f.name, f, f.name);
  return form;
}

async function uploadFiles(files) {
  files = [...files];
  if (!files.length) return;
  const status = $('upload-status');
  status.textContent = 'uploading ' + files.map((f) => f.name).join(', ') + '…';
  try {
    const r = await api('v1/scenes', { method: 'POST', body: formOf(files) });
    const s = await r.json();
    uploadedFiles.set(s.id, files);
    status.textContent = 'stored ' + s.id + ' (' + s.triangles + ' triangles)';
    await refreshScenes(s.id);
    resetView();
  } catch (err) {
    status.textContent = '';
    showError(err);
  }
}

function wireDrop() {
  const zone = $('drop');
  zone.addEventListener('dragover', (e) => {
    e.preventDefault();
    zone.classList.add('over');
  });
  zone.addEventListener('dragleave', () => zone.classList.remove('over'));
  zone.addEventListener('drop', (e) => {
    e.preventDefault();
    zone.classList.remove('over');
    uploadFiles(e.dataTransfer.files);
  });
  $('scene-file').addEventListener('change', (e) => uploadFiles(e.target.files));
}

// ---- batches ----

const batches = { timer: null, thumbs: new Map(), cards: new Map() };

function batchBody() {
  const frames = Math.max(1, Math.round(num('batch-frames', 6)));
  const orient = orientation();
  const pos = position();
  let keyframes;
  if ($('batch-kind').value === 'sweep') {
    keyframes = [
      { position: pos, orientation: orient, velocity: velocity(num('batch-beta0')) },
      { position: pos, orientation: orient, velocity: velocity(num('batch-beta1')) },
    ];
  } else {
    const d = num('batch-distance', 2);
    const f = direction(num('yaw'), num('pitch'));
    const end = pos.map((p, i) => round(p + d * f[i], 6));
    const v = velocity(currentBeta());
    keyframes = [
      { position: pos, orientation: orient, velocity: v },
      { position: end, orientation: orient, velocity: v },
    ];
  }
  const body = { image: imageSpec(), render: renderSpec(), path: { keyframes, frames } };
  const scene = sceneSpec();
  if (scene) body.scene = scene;
  return body;
}

async function startBatch(e) {
  e.preventDefault();
  const status = $('batch-status');
  try {
    const r = await api('v1/batches', {
      method: 'POST',
      headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify(batchBody()),
    });
    const b = await r.json();
    status.textContent = 'started ' + b.id + ' (' + b.frames_total + ' frames)';
    refreshBatches();
  } catch (err) {
    status.textContent = (err.problem && err.problem.title ? err.problem.title + ': ' : '') +
      err.message;
  }
}

async function thumb(id, n) {
  const key = id + '/' + n;
  if (!batches.thumbs.has(key)) {
    const p = api('v1/batches/' + id + '/frames/' + n)
      .then((r) => r.blob())
      .then((b) => URL.createObjectURL(b));
    batches.thumbs.set(key, p);
    p.catch(() => batches.thumbs.delete(key));
  }
  return batches.thumbs.get(key);
}

function el(tag, cls, text) {
  const e = document.createElement(tag);
  if (cls) e.className = cls;
  if (text !== undefined) e.textContent = text;
  return e;
}

function batchCard(b) {
  let card = batches.cards.get(b.id);
  if (!card) {
    card = el('div', 'batch');
    card.dataset.id = b.id;
    const head = el('div', 'batch-head');
    const actions = el('span', 'actions');
    const archive = el('button', 'archive', 'Download archive');
    archive.type = 'button';
    archive.addEventListener('click', () => downloadArchive(b.id));
    const remove = el('button', 'remove', 'Cancel');
    remove.type = 'button';
    remove.addEventListener('click', () => deleteBatch(b.id));
    actions.append(archive, remove);
    head.append(el('code', 'id', b.id), el('span', 'state'), el('span', 'count'), actions);
    const bar = el('div', 'bar totals');
    card.append(head, el('progress'), el('div', 'strip'), bar, el('div', 'legend'),
      el('div', 'error'));
    batches.cards.set(b.id, card);
  }
  const done = b.state === 'done' || b.state === 'failed' || b.state === 'cancelled';
  card.dataset.state = b.state;
  card.querySelector('.state').textContent = b.state;
  card.querySelector('.count').textContent = b.frames_done + ' / ' + b.frames_total + ' frames';
  const progress = card.querySelector('progress');
  progress.max = b.frames_total;
  progress.value = b.frames_done;
  card.querySelector('.remove').textContent = done ? 'Delete' : 'Cancel';
  card.querySelector('.archive').disabled = b.frames_done === 0;
  card.querySelector('.error').textContent = b.error || '';
  drawStages(card.querySelector('.totals'), card.querySelector('.legend'), b.timings || {});
  const strip = card.querySelector('.strip');
  const shown = Math.min(b.frames_total, 16);
  for (let n = strip.children.length; n < shown && n < b.frames_done; ++n) {
    const img = el('img');
    img.alt = 'frame ' + n;
    strip.append(img);
    thumb(b.id, n).then((url) => {
      img.src = url;
    }).catch(() => {});
  }
  return card;
}

async function refreshBatches() {
  clearTimeout(batches.timer);
  if ($('batches-view').hidden) return;
  try {
    const r = await api('v1/batches');
    const { batches: list } = await r.json();
    const container = $('batch-list');
    const cards = list.map(batchCard);
    container.replaceChildren(...cards);
    for (const id of [...batches.cards.keys()]) {
      if (!list.some((b) => b.id === id)) batches.cards.delete(id);
    }
    if (!list.length) container.append(el('p', 'note', 'No batches yet.'));
  } catch (err) {
    $('batch-status').textContent = err.message;
  }
  batches.timer = setTimeout(refreshBatches, 1000);
}

async function deleteBatch(id) {
  try {
    await api('v1/batches/' + id, { method: 'DELETE' });
  } catch (err) {
    $('batch-status').textContent = err.message;
  }
  refreshBatches();
}

async function downloadArchive(id) {
  try {
    const r = await api('v1/batches/' + id + '/archive');
    const url = URL.createObjectURL(await r.blob());
    const a = el('a');
    a.href = url;
    a.download = id + '.tar';
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10000);
  } catch (err) {
    $('batch-status').textContent = err.message;
  }
}

// ---- tabs ----

function showTab(name) {
  const batchesShown = name === 'batches';
  $('render-view').hidden = batchesShown;
  $('batches-view').hidden = !batchesShown;
  $('tab-render').setAttribute('aria-pressed', String(!batchesShown));
  $('tab-batches').setAttribute('aria-pressed', String(batchesShown));
  if (batchesShown) refreshBatches();
}

function main() {
  wireControls();
  wireDragAndKeys();
  wireDrop();
  $('tab-render').addEventListener('click', () => showTab('render'));
  $('tab-batches').addEventListener('click', () => showTab('batches'));
  $('batch-form').addEventListener('submit', startBatch);
  refreshScenes();
  requestRender();
}

main();
