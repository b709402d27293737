// camhead's page: the live panorama in a 360-degree viewer (pannellum, dynamic canvas fed from
// /stream.mjpeg), per-frame statistics from /events, controls through /api/set.
'use strict';

const state = {
  rig: null,          // /api/rig
  history: [],        // per-frame events, newest last
  maxHistory: 300,
  viewer: null,
  framesDrawn: 0,     // panorama pictures drawn into the viewer's canvas
  lastEventFrame: 0,
  viewerLoaded: false,
};
window.camhead = state; // for the browser test and the curious

const $ = (id) => document.getElementById(id);

// Camera colours: golden-angle hues, as the LUT's coverage map draws them.
function cameraColour(index) {
  const hue = (index * 137.508) % 360;
  return `hsl(${hue.toFixed(0)}, 85%, 62%)`;
}
const classColours = { long: '#5b8cff', short: '#ff9c3a', none: '#8a8f98' };

function token() { return $('token').value.trim(); }

function setTag(el, text, kind) {
  el.textContent = text;
  el.className = 'tag' + (kind ? ' ' + kind : '');
}

async function getJson(path) {
  const res = await fetch(path, { cache: 'no-store' });
  const body = await res.json().catch(() => ({ ok: false, error: `HTTP ${res.status}` }));
  return { status: res.status, body };
}

// ---- charts (own canvas code: axes with units, ticks, a legend) ----------------------

function niceTicks(lo, hi, count) {
  if (!(hi > lo)) { hi = lo + 1; }
  const raw = (hi - lo) / count;
  const mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw) || raw;
  const ticks = [];
  for (let t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) ticks.push(+t.toPrecision(12));
  return ticks;
}

function fmt(v) {
  const a = Math.abs(v);
  if (a >= 10000) return (v / 1000).toFixed(0) + 'k';
  if (a >= 100) return v.toFixed(0);
  if (a >= 1) return v.toFixed(1).replace(/\.0$/, '');
  return v.toPrecision(2);
}

// series: [{name, colour, points: [[x, y], ...]}]
function drawChart(canvas, { series, xLabel, yLabel, yMin, yMax, log }) {
  const ctx = canvas.getContext('2d');
  const W = canvas.width, H = canvas.height;
  const L = 58, R = 110, T = 10, B = 40;
  ctx.fillStyle = '#101317'; ctx.fillRect(0, 0, W, H);
  const pts = series.flatMap((s) => s.points);
  ctx.font = '11px system-ui, sans-serif';
  if (pts.length === 0) {
    ctx.fillStyle = '#9aa4b1'; ctx.fillText('no data yet', L + 10, T + 20);
    return;
  }
  let x0 = Math.min(...pts.map((p) => p[0])), x1 = Math.max(...pts.map((p) => p[0]));
  if (x1 === x0) x1 = x0 + 1;
  const ys = pts.map((p) => p[1]).filter((y) => !log || y > 0);
  let y0 = yMin !== undefined ? yMin : Math.min(...ys), y1 = yMax !== undefined ? yMax : Math.max(...ys);
  if (log) { y0 = Math.log10(Math.max(y0, 1e-6)); y1 = Math.log10(Math.max(y1, 1e-6)); }
  if (y1 - y0 < 1e-9) { y0 -= log ? 0.5 : Math.max(Math.abs(y0) * 0.1, 0.5); y1 += log ? 0.5 : Math.max(Math.abs(y1) * 0.1, 0.5); }
  const px = (x) => L + ((x - x0) / (x1 - x0)) * (W - L - R);
  const py = (y) => { const v = log ? Math.log10(Math.max(y, 1e-6)) : y; return H - B - ((v - y0) / (y1 - y0)) * (H - T - B); };
  ctx.strokeStyle = '#2c333d'; ctx.fillStyle = '#9aa4b1'; ctx.lineWidth = 1;
  // Log axes: decades when the range spans two or more, else plain ticks between the ends.
  const yt = !log ? niceTicks(y0, y1, 4)
    : Math.floor(y1) - Math.ceil(y0) >= 1 ? niceTicks(Math.ceil(y0), Math.floor(y1), 4).filter((t) => Number.isInteger(t)).map((t) => Math.pow(10, t))
      : niceTicks(Math.pow(10, y0), Math.pow(10, y1), 3);
  ctx.textAlign = 'right'; ctx.textBaseline = 'middle';
  for (const t of yt) {
    const y = py(t); if (y < T - 1 || y > H - B + 1) continue;
    ctx.beginPath(); ctx.moveTo(L, y); ctx.lineTo(W - R, y); ctx.stroke();
    ctx.fillText(fmt(t), L - 4, y);
  }
  ctx.textAlign = 'center'; ctx.textBaseline = 'top';
  for (const t of niceTicks(x0, x1, 6)) {
    const x = px(t); if (x < L - 1 || x > W - R + 1) continue;
    ctx.beginPath(); ctx.moveTo(x, T); ctx.lineTo(x, H - B); ctx.stroke();
    ctx.fillText(fmt(t), x, H - B + 3);
  }
  ctx.strokeStyle = '#6b7480'; ctx.strokeRect(L, T, W - L - R, H - T - B);
  ctx.fillText(xLabel, L + (W - L - R) / 2, H - 16);
  ctx.save(); ctx.translate(12, T + (H - T - B) / 2); ctx.rotate(-Math.PI / 2); ctx.textBaseline = 'middle';
  ctx.fillText(yLabel, 0, 0); ctx.restore();
  ctx.save(); ctx.beginPath(); ctx.rect(L, T, W - L - R, H - T - B); ctx.clip();
  for (const s of series) {
    ctx.strokeStyle = s.colour; ctx.lineWidth = 1.5; ctx.beginPath();
    s.points.forEach((p, i) => (i ? ctx.lineTo(px(p[0]), py(p[1])) : ctx.moveTo(px(p[0]), py(p[1]))));
    ctx.stroke();
  }
  ctx.restore();
  ctx.textAlign = 'left'; ctx.textBaseline = 'middle';
  series.forEach((s, i) => {
    const y = T + 8 + i * 15; if (y > H - 8) return;
    ctx.fillStyle = s.colour; ctx.fillRect(W - R + 10, y - 4, 14, 8);
    ctx.fillStyle = '#c9d1db'; ctx.fillText(s.name, W - R + 28, y);
  });
}

function drawHistogram(canvas, bins) {
  const ctx = canvas.getContext('2d');
  const W = canvas.width, H = canvas.height, L = 4, B = 14;
  ctx.fillStyle = '#101317'; ctx.fillRect(0, 0, W, H);
  const total = bins.reduce((a, b) => a + b, 0) || 1;
  const peak = Math.max(...bins.map((b) => b / total), 1e-9);
  const bw = (W - 2 * L) / bins.length;
  ctx.fillStyle = '#b8c4d4';
  bins.forEach((b, i) => { const h = ((b / total) / peak) * (H - B - 4); ctx.fillRect(L + i * bw, H - B - h, Math.max(bw - 0.5, 1), h); });
  ctx.fillStyle = '#9aa4b1'; ctx.font = '9px system-ui, sans-serif'; ctx.textBaseline = 'top';
  ctx.textAlign = 'left'; ctx.fillText('0', L, H - B + 2);
  ctx.textAlign = 'center'; ctx.fillText('raw code (10-bit)', W / 2, H - B + 2);
  ctx.textAlign = 'right'; ctx.fillText('1023', W - L, H - B + 2);
}

function drawRig(canvas, rig, cameras) {
  const ctx = canvas.getContext('2d');
  const W = canvas.width, H = canvas.height, cx = W / 2, cy = H / 2 - 10, r = Math.min(W, H) * 0.32;
  ctx.fillStyle = '#101317'; ctx.fillRect(0, 0, W, H);
  ctx.strokeStyle = '#3a424d'; ctx.beginPath(); ctx.arc(cx, cy, r * 0.35, 0, 2 * Math.PI); ctx.stroke();
  ctx.fillStyle = '#9aa4b1'; ctx.font = '10px system-ui, sans-serif'; ctx.textAlign = 'center';
  ctx.fillText('+x (forward)', cx, 10);
  (rig.cameras || []).forEach((c, i) => {
    const yaw = (c.yaw_deg * Math.PI) / 180, tilt = Math.cos((c.pitch_deg * Math.PI) / 180);
    const dx = -Math.sin(yaw) * tilt, dy = -Math.cos(yaw) * tilt;
    const live = cameras && cameras[i];
    const cls = (live && live.exposure_class) || 'none';
    ctx.strokeStyle = classColours[cls] || classColours.none; ctx.lineWidth = 3;
    ctx.beginPath(); ctx.moveTo(cx + dx * r * 0.35, cy + dy * r * 0.35); ctx.lineTo(cx + dx * r, cy + dy * r); ctx.stroke();
    ctx.fillStyle = live && live.state !== 'up' ? '#e0524b' : '#e6e9ee';
    ctx.fillText(String(c.slot), cx + dx * (r + 12), cy + dy * (r + 12) + 4);
  });
  ctx.textAlign = 'left'; let x = 8;
  for (const [name, colour] of Object.entries(classColours)) {
    ctx.fillStyle = colour; ctx.fillRect(x, H - 14, 12, 8);
    ctx.fillStyle = '#c9d1db'; const label = name === 'none' ? 'no class' : name;
    ctx.fillText(label, x + 16, H - 7); x += ctx.measureText(label).width + 30;
  }
}

// ---- cameras ---------------------------------------------------------------------------

function cameraCards(cameras) {
  const root = $('cameras');
  cameras.forEach((c, i) => {
    let card = root.querySelector(`[data-slot="${c.slot}"]`);
    if (!card) {
      card = document.createElement('div');
      card.className = 'cam'; card.dataset.slot = c.slot;
      card.innerHTML = `<h3>camera ${c.slot}</h3><canvas class="thumb" width="220" height="110"></canvas>
        <dl><dt>state</dt><dd class="f-state"></dd><dt>exposure</dt><dd class="f-exp"></dd>
        <dt>gain</dt><dd class="f-gain"></dd><dt>mean</dt><dd class="f-mean"></dd>
        <dt>clipped high</dt><dd class="f-clip"></dd><dt>class</dt><dd class="f-class"></dd></dl>
        <canvas class="hist" width="220" height="70"></canvas>`;
      card.style.borderLeftColor = cameraColour(i);
      root.appendChild(card);
    }
    card.classList.toggle('down', c.state !== 'up');
    card.querySelector('.f-state').textContent = c.state;
    card.querySelector('.f-exp').textContent = `${c.exposure_us.toFixed(0)} µs`;
    card.querySelector('.f-gain').textContent = `${c.gain.toFixed(2)}×`;
    card.querySelector('.f-mean').textContent = c.mean !== undefined ? `${c.mean.toFixed(0)} / 1023` : '–';
    card.querySelector('.f-clip').textContent = c.clip_high_fraction !== undefined ? `${(c.clip_high_fraction * 100).toFixed(2)} %` : '–';
    card.querySelector('.f-class').textContent = c.exposure_class || '–';
    if (c.histogram) drawHistogram(card.querySelector('.hist'), c.histogram);
  });
}

function drawThumbnails(source) {
  if (!state.rig) return;
  for (const c of state.rig.cameras || []) {
    const card = $('cameras').querySelector(`[data-slot="${c.slot}"]`);
    if (!card || !c.region) continue;
    const t = card.querySelector('.thumb'), ctx = t.getContext('2d');
    // The camera's strongest region, widened to 4:3 about its centre (its neighbours' edges
    // show at the sides), wrapping around the panorama's seam.
    const { x0, x1, y0, y1 } = c.region, W = source.width;
    const span = x1 >= x0 ? x1 - x0 + 1 : W - x0 + x1 + 1, height = y1 - y0 + 1;
    const width = Math.min(W, Math.max(span, Math.round((height * 4) / 3)));
    const left = (((x0 + span / 2 - width / 2) % W) + W) % W;
    t.height = Math.round((t.width * height) / width);
    const scale = t.width / width, first = Math.min(width, W - left);
    ctx.drawImage(source, left, y0, first, height, 0, 0, first * scale, t.height);
    if (first < width) ctx.drawImage(source, 0, y0, width - first, height, first * scale, 0, (width - first) * scale, t.height);
  }
}

// ---- statistics ------------------------------------------------------------------------

function onFrameEvent(e) {
  state.lastEventFrame = e.frame;
  state.history.push(e);
  if (state.history.length > state.maxHistory) state.history.shift();
  setTag($('frame'), `frame ${e.frame}`);
  setTag($('fps'), `${e.fps_wall.toFixed(2)} fps wall`);
  setTag($('link'), 'stats: live', 'good');
  cameraCards(e.cameras);
  const per = (key) => e.cameras.map((c, i) => ({
    name: `cam ${c.slot}`, colour: cameraColour(i),
    points: state.history.filter((h) => h.cameras[i]).map((h) => [h.frame, h.cameras[i][key]]),
  }));
  drawChart($('chart-exposure'), { series: per('exposure_us'), xLabel: 'frame', yLabel: 'exposure (µs, log)', log: true });
  drawChart($('chart-gain'), { series: per('gain'), xLabel: 'frame', yLabel: 'analogue gain (×)' });
  drawChart($('chart-mean'), { series: per('mean'), xLabel: 'frame', yLabel: 'mean raw code (0-1023)', yMin: 0, yMax: 1023 });
  if (state.rig) drawRig($('rig'), state.rig, e.cameras);
  const rows = Object.entries(e.health || {}).map(([k, v]) => `<tr><td>${k}</td><td>${v}</td></tr>`);
  rows.push(`<tr><td>coverage</td><td>${(e.coverage * 100).toFixed(2)} %</td></tr>`);
  $('health').querySelector('tbody').innerHTML = rows.join('');
}

function connectEvents() {
  const source = new EventSource('/events');
  source.addEventListener('frame', (m) => { try { onFrameEvent(JSON.parse(m.data)); } catch (err) { console.error(err); } });
  source.onerror = () => setTag($('link'), 'stats: reconnecting', 'bad');
}

async function refreshStatus() {
  const { body } = await getJson('/api/status');
  if (!body.ok) return;
  setTag($('board'), `board ${body.board}`);
  setTag($('state'), body.state, body.state === 'streaming' ? 'good' : 'warn');
}

async function loadSettings() {
  const { body } = await getJson('/api/stats');
  if (!body.ok) return;
  const s = body.stats;
  const ae = $('ae');
  if (![...ae.options].some((o) => o.value === s.ae) && s.ae && !s.ae.includes(' hdr ')) ae.add(new Option(s.ae, s.ae));
  if (s.ae) ae.value = s.ae.split(' hdr ')[0];
  if (s.blend) $('blend').value = s.blend;
  if (s.hdr === 'pairs') {
    $('hdr-row').hidden = false;
    const m = /pairs:(\S+)/.exec(s.ae || '');
    if (m && [...$('hdr-ratio').options].some((o) => o.value === m[1])) $('hdr-ratio').value = m[1];
  }
}

// ---- the panorama ----------------------------------------------------------------------

function startViewer() {
  const pano = state.rig.panorama;
  const canvas = document.createElement('canvas');
  canvas.width = pano.width; canvas.height = pano.height;
  const ctx = canvas.getContext('2d');
  const img = $('mjpeg');
  img.src = '/stream.mjpeg';
  const spherical = pano.projection === 'equirectangular'; // pannellum's only full-sphere mapping of ours
  const draw = () => {
    if (img.complete && img.naturalWidth > 0) {
      ctx.drawImage(img, 0, 0, canvas.width, canvas.height);
      state.framesDrawn += 1;
      drawThumbnails(canvas);
      if (state.viewer && !state.viewer.flat) state.viewerLoaded = state.viewer.isLoaded();
      if (!state.viewer && spherical) {
        state.viewer = pannellum.viewer('viewer', {
          type: 'equirectangular', panorama: canvas, dynamic: true, dynamicUpdate: true, autoLoad: true,
          haov: pano.haov, vaov: pano.vaov, vOffset: pano.vOffset, showControls: true, compass: false, hfov: 100,
        });
        state.viewer.setUpdate(true);
        if (!state.rig.emulated || state.rig.scene) $('view-caption').textContent = `Live ${pano.projection} panorama ${pano.width}×${pano.height} px ` +
          `(${pano.haov}° × ${pano.vaov.toFixed(0)}°): drag to look around, scroll to zoom.`;
      } else if (!spherical && !state.viewer) {
        canvas.style.width = '100%';
        $('viewer').replaceChildren(canvas);
        state.viewer = { flat: true }; state.viewerLoaded = true;
        $('view-caption').textContent = `Live ${pano.projection} panorama ${pano.width}×${pano.height} px (flat: not a sphere).`;
      }
    }
  };
  setInterval(draw, 100);
}

// ---- controls --------------------------------------------------------------------------

async function applyControls(event) {
  event.preventDefault();
  const headers = { 'Content-Type': 'application/json' };
  if (token()) headers.Authorization = `Bearer ${token()}`;
  const request = { ae: $('ae').value, blend: $('blend').value };
  if (!$('hdr-row').hidden) request.hdr_ratio = $('hdr-ratio').value;
  const res = await fetch('/api/set', { method: 'POST', headers, body: JSON.stringify(request) });
  const body = await res.json().catch(() => ({ ok: false, error: `HTTP ${res.status}` }));
  const out = $('control-result');
  out.textContent = body.ok ? `applied: ae ${body.ae}, blend ${body.blend}` + (body.hdr_ratio !== undefined ? `, HDR ratio ${body.hdr_ratio}` : '')
    : `refused (HTTP ${res.status}): ${body.error}`;
  out.dataset.status = String(res.status);
  refreshStatus();
}

async function main() {
  const fragment = new URLSearchParams(location.hash.slice(1));
  if (fragment.get('token')) { sessionStorage.setItem('camhead-token', fragment.get('token')); history.replaceState(null, '', location.pathname); }
  $('token').value = sessionStorage.getItem('camhead-token') || '';
  $('token').addEventListener('change', () => sessionStorage.setItem('camhead-token', token()));
  $('controls').addEventListener('submit', applyControls);
  refreshStatus(); loadSettings();
  setInterval(refreshStatus, 5000);
  // /api/rig is there once the LUT is (camheadd serves from before it is built or loaded).
  for (;;) {
    const rig = await getJson('/api/rig').catch(() => ({ body: {} }));
    if (rig.body && rig.body.panorama) { state.rig = rig.body; break; }
    $('view-caption').textContent = 'Waiting for the head to build or load its LUT …';
    await new Promise((r) => setTimeout(r, 1000));
  }
  for (const name of state.rig.pictures || []) $(`map-${name}`) && ($(`map-${name}`).src = `/lut/${name}.png`);
  drawRig($('rig'), state.rig, null);
  if (state.rig.emulated && !state.rig.scene)
    $('view-caption').textContent = 'The emulated sensors view a black scene: start camheadd with --scene FILE (an equirectangular photo) to see one.';
  connectEvents();
  startViewer();
}

main();
