// The web page in a real browser: camheadd --http on the emulated head, headless Chromium
// (Debian's, driven by playwright-core) loads the page and the test checks that the viewer
// shows the live panorama (non-black, varied pixels), that the charts are drawn, that a
// control changes the daemon's state, that an unauthenticated write is refused, and that
// /stream.mjpeg delivers frames. Screenshots go to --out.
//
// node page_test.mjs --camheadd PATH --scene FILE --out DIR [--chromium PATH]
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import crypto from 'node:crypto';
import { chromium } from 'playwright-core';
import { PNG } from 'pngjs';

const args = Object.fromEntries(
  process.argv.slice(2).reduce((pairs, a, i, all) => (a.startsWith('--') ? [...pairs, [a.slice(2), all[i + 1]]] : pairs), []));
for (const need of ['camheadd', 'scene', 'out'])
  if (!args[need]) { console.error(`usage: node page_test.mjs --camheadd PATH --scene FILE --out DIR (missing --${need})`); process.exit(2); }
const browserPath = args.chromium || '/usr/bin/chromium';
if (!fs.existsSync(browserPath)) { console.error(`page test: no browser at ${browserPath} (tools/camhead test installs Debian's chromium)`); process.exit(1); }
fs.mkdirSync(args.out, { recursive: true });

const failures = [];
const check = (ok, what) => { console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`); if (!ok) failures.push(what); };

// --- the daemon -----------------------------------------------------------------------
const token = crypto.randomBytes(24).toString('hex');
const tokenFile = path.join(args.out, 'token');
fs.writeFileSync(tokenFile, token + '\n', { mode: 0o600 });
fs.chmodSync(tokenFile, 0o600);
const daemonArgs = ['--board', 'emu-ring8', '--scene', args.scene, '--frames', 'inf', '--size', '1024x512',
  '--ae', 'on', '--http', '127.0.0.1:0', '--http-token-file', tokenFile, '--no-lut-cache'];
const prefix = (process.env.CAMHEAD_RUN_PREFIX || '').split(' ').filter(Boolean);
const daemon = spawn(prefix[0] || args.camheadd, [...prefix.slice(1), ...(prefix.length ? [args.camheadd] : []), ...daemonArgs],
  { stdio: ['ignore', 'pipe', 'pipe'] });
let daemonLog = '';
let daemonExit = null;
daemon.stdout.on('data', (d) => { daemonLog += d; });
daemon.stderr.on('data', (d) => { daemonLog += d; });
const exited = new Promise((resolve) => daemon.on('exit', (code, signal) => { daemonExit = { code, signal }; resolve(); }));

async function until(what, predicate, ms) {
  const end = Date.now() + ms;
  for (;;) {
    const v = await predicate();
    if (v) return v;
    if (Date.now() > end || daemonExit) throw new Error(`timed out after ${ms} ms waiting for ${what}` + (daemonExit ? ` (camheadd exited ${JSON.stringify(daemonExit)})` : ''));
    await new Promise((r) => setTimeout(r, 200));
  }
}

// Fraction of pixels brighter than black, and the spread of their values.
function pixelsOf(png) {
  const img = PNG.sync.read(png);
  let lit = 0, sum = 0, sum2 = 0;
  const n = img.width * img.height;
  for (let i = 0; i < n; ++i) {
    const r = img.data[4 * i], g = img.data[4 * i + 1], b = img.data[4 * i + 2];
    const y = 0.299 * r + 0.587 * g + 0.114 * b;
    if (Math.max(r, g, b) > 40) lit += 1;
    sum += y; sum2 += y * y;
  }
  const mean = sum / n;
  return { lit: lit / n, stddev: Math.sqrt(Math.max(sum2 / n - mean * mean, 0)), width: img.width, height: img.height, img };
}

// Pixels of a chart canvas that are neither its background nor grey (axes, text): the series.
function colouredPixels(png) {
  const img = PNG.sync.read(png);
  let n = 0;
  for (let i = 0; i < img.width * img.height; ++i) {
    const r = img.data[4 * i], g = img.data[4 * i + 1], b = img.data[4 * i + 2];
    if (Math.max(r, g, b) - Math.min(r, g, b) > 60) n += 1;
  }
  return n;
}

let browser, page;
const consoleErrors = [];
let code = 0;
try {
  const url = await until('camheadd to serve', () => (daemonLog.match(/serving (http:\/\/127\.0\.0\.1:\d+\/)/) || [])[1], 120000);
  console.log(`camheadd serves ${url}`);

  browser = await chromium.launch({
    executablePath: browserPath,
    args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
      '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run',
      '--disable-quic'],
  });
  page = await browser.newPage({ viewport: { width: 1400, height: 1500 } });
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  page.on('response', (r) => { if (r.status() >= 400) consoleErrors.push(`HTTP ${r.status()} for ${r.url()}`); });
  await page.goto(url + '#token=' + token);
  await until('the viewer to show frames', () => page.evaluate(() => window.camhead.viewerLoaded && window.camhead.framesDrawn >= 5 && window.camhead.lastEventFrame >= 5), 300000); // ASan builds stream at about 0.2 fps
  await page.waitForTimeout(1500); // a few more frames into the charts
  await page.screenshot({ path: path.join(args.out, 'page.png'), fullPage: true });
  const viewer = pixelsOf(await page.locator('#viewer').screenshot({ path: path.join(args.out, 'viewer.png') }));
  check(viewer.lit > 0.6, `viewer shows the panorama: ${(viewer.lit * 100).toFixed(1)} % of ${viewer.width}x${viewer.height} px lit (> 60 %)`);
  check(viewer.stddev > 15, `viewer picture varies: luma stddev ${viewer.stddev.toFixed(1)} (> 15)`);
  for (const id of ['chart-exposure', 'chart-gain', 'chart-mean']) {
    const n = colouredPixels(await page.locator('#' + id).screenshot({ path: path.join(args.out, id + '.png') }));
    check(n > 200, `${id} draws its series: ${n} coloured px (> 200)`);
  }
  const thumbs = await page.locator('.cam').count();
  check(thumbs === 8, `one camera card per camera: ${thumbs} of 8`);
  // 503 is the head's answer while its frame loop is busy (building the LUT under a slow build).
  const noErrors = consoleErrors.filter((e) => !/\b503\b/.test(e));
  check(noErrors.length === 0, `no errors in the page's console${noErrors.length ? ': ' + noErrors.join(' | ') : ''}`);

  // A control changes the daemon's state (with the token the page was given).
  const before = await (await fetch(url + 'api/stats')).json();
  const blend = before.stats.blend === 'feather' ? 'nearest' : 'feather';
  await page.selectOption('#blend', blend);
  await page.selectOption('#ae', 'global');
  await page.click('#apply');
  await until('the set reply', () => page.evaluate(() => document.getElementById('control-result').dataset.status), 30000);
  const status = await page.evaluate(() => document.getElementById('control-result').dataset.status);
  const after = await (await fetch(url + 'api/stats')).json();
  check(status === '200' && after.stats.blend === blend && after.stats.ae === 'global',
    `Apply sets blend ${blend} and ae global: HTTP ${status}, daemon now blend ${after.stats.blend}, ae ${after.stats.ae}`);

  // Without the token the same write is refused and changes nothing.
  await page.fill('#token', '');
  await page.selectOption('#blend', 'gaussian');
  await page.evaluate(() => { delete document.getElementById('control-result').dataset.status; });
  await page.click('#apply');
  await until('the refusal', () => page.evaluate(() => document.getElementById('control-result').dataset.status), 30000);
  const refused = await page.evaluate(() => document.getElementById('control-result').dataset.status);
  const unchanged = await (await fetch(url + 'api/stats')).json();
  check(refused === '401' && unchanged.stats.blend === blend, `unauthenticated Apply refused: HTTP ${refused}, blend still ${unchanged.stats.blend}`);
  const wrong = await fetch(url + 'api/set', { method: 'POST', headers: { Authorization: 'Bearer ' + 'x'.repeat(32) }, body: '{"blend":"gaussian"}' });
  check(wrong.status === 403, `a wrong token is refused: HTTP ${wrong.status}`);
  await page.screenshot({ path: path.join(args.out, 'page-after-controls.png'), fullPage: true });

  // /stream.mjpeg delivers frames (multipart JPEG parts).
  const controller = new AbortController();
  const res = await fetch(url + 'stream.mjpeg', { signal: controller.signal });
  check(res.headers.get('content-type').startsWith('multipart/x-mixed-replace'), `stream type ${res.headers.get('content-type')}`);
  let parts = 0, jpegs = 0, buffered = Buffer.alloc(0);
  const reader = res.body.getReader();
  const streamEnd = Date.now() + 60000;
  while (parts < 3 && Date.now() < streamEnd) {
    const { value, done } = await reader.read();
    if (done) break;
    buffered = Buffer.concat([buffered, Buffer.from(value)]);
    for (let at; (at = buffered.indexOf('--camheadframe\r\n')) >= 0;) {
      const headEnd = buffered.indexOf('\r\n\r\n', at);
      if (headEnd < 0) break;
      const length = Number((buffered.subarray(at, headEnd).toString().match(/Content-Length: (\d+)/) || [])[1]);
      if (buffered.length < headEnd + 4 + length) break;
      const body = buffered.subarray(headEnd + 4, headEnd + 4 + length);
      parts += 1;
      if (body[0] === 0xff && body[1] === 0xd8 && body[length - 2] === 0xff && body[length - 1] === 0xd9) jpegs += 1;
      buffered = buffered.subarray(headEnd + 4 + length);
    }
  }
  controller.abort();
  check(parts >= 3 && jpegs === parts, `/stream.mjpeg: ${parts} parts, ${jpegs} whole JPEGs (>= 3)`);
} catch (e) {
  console.error(`page test: ${e.message}`);
  failures.push(e.message);
  if (page) {
    await page.screenshot({ path: path.join(args.out, 'failure.png'), fullPage: true }).catch(() => {});
    const seen = await page.evaluate(() => JSON.stringify({ ...window.camhead, history: undefined, rig: undefined, viewer: !!window.camhead.viewer })).catch((err) => String(err));
    console.error(`page state: ${seen}; console errors: ${consoleErrors.join(' | ') || 'none'}`);
  }
} finally {
  if (browser) await browser.close();
  if (!daemonExit) { daemon.kill('SIGTERM'); await Promise.race([exited, new Promise((r) => setTimeout(r, 20000))]); }
  fs.writeFileSync(path.join(args.out, 'camheadd.log'), daemonLog);
  check(daemonExit && daemonExit.code === 4, `camheadd stops on SIGTERM with exit 4 (got ${JSON.stringify(daemonExit)})`);
  code = failures.length ? 1 : 0;
  console.log(`page test: ${failures.length ? failures.length + ' failed' : 'all passed'}; screenshots in ${args.out}`);
}
process.exit(code);
