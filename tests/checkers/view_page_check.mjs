// Loads palpate's live-view page in headless Chromium (Debian's) during a closed-loop run and
// checks it through the DevTools protocol (with the `ws` client):
//   - the page connected to its server, got view states and the scene's meshes;
//   - the WebGL canvas is not blank (enough pixels differ from the clear colour);
//   - during a press (|F| above --force N), two screenshots a second apart differ inside the
//     force arrow's screen box (the arrow moves live).
// usage: node view_page_check.mjs URL --out DIR [--force N] [--timeout S] [--meshes N]
// Prints one JSON line of findings; exits 1 with the reason on a failed check.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import zlib from 'node:zlib';
import WebSocket from 'ws';

/// Decodes the PNGs Chromium writes (8-bit RGB or RGBA, not interlaced) to {width, height,
/// channels, pixels}: enough to compare two screenshots inside a box.
function decodePng(buf) {
  if (buf.readUInt32BE(0) !== 0x89504e47) throw new Error('not a PNG');
  let pos = 8, width = 0, height = 0, channels = 0;
  const idat = [];
  while (pos < buf.length) {
    const len = buf.readUInt32BE(pos), type = buf.toString('ascii', pos + 4, pos + 8), data = buf.subarray(pos + 8, pos + 8 + len);
    if (type === 'IHDR') {
      width = data.readUInt32BE(0); height = data.readUInt32BE(4);
      const depth = data[8], color = data[9], interlace = data[12];
      if (depth !== 8 || (color !== 2 && color !== 6) || interlace) throw new Error('unsupported PNG ' + depth + '/' + color + '/' + interlace);
      channels = color === 6 ? 4 : 3;
    } else if (type === 'IDAT') idat.push(data);
    pos += 12 + len;
  }
  const raw = zlib.inflateSync(Buffer.concat(idat)), stride = width * channels;
  const px = Buffer.alloc(height * stride);
  for (let y = 0; y < height; ++y) {
    const f = raw[y * (stride + 1)], row = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; ++x) {
      const a = x >= channels ? px[y * stride + x - channels] : 0, b = y ? px[(y - 1) * stride + x] : 0;
      const c = x >= channels && y ? px[(y - 1) * stride + x - channels] : 0;
      let v = row[x];
      if (f === 1) v += a; else if (f === 2) v += b; else if (f === 3) v += (a + b) >> 1;
      else if (f === 4) { const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c); v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c; }
      px[y * stride + x] = v & 255;
    }
  }
  return { width, height, channels, pixels: px };
}

/// Pixels inside `box` (CSS px = image px at device scale 1) that differ between two images.
function differingPixels(a, b, box) {
  let n = 0;
  for (let y = Math.max(0, Math.floor(box.y)); y < Math.min(a.height, Math.ceil(box.y + box.height)); ++y)
    for (let x = Math.max(0, Math.floor(box.x)); x < Math.min(a.width, Math.ceil(box.x + box.width)); ++x) {
      const i = (y * a.width + x) * a.channels, j = (y * b.width + x) * b.channels;
      if (Math.abs(a.pixels[i] - b.pixels[j]) + Math.abs(a.pixels[i + 1] - b.pixels[j + 1]) + Math.abs(a.pixels[i + 2] - b.pixels[j + 2]) > 30) n++;
    }
  return n;
}

const args = process.argv.slice(2);
const url = args[0];
const opt = (name, def) => { const i = args.indexOf('--' + name); return i >= 0 ? args[i + 1] : def; };
const outDir = opt('out', os.tmpdir());
const forceN = Number(opt('force', '0.5'));
const timeoutS = Number(opt('timeout', '60'));
const wantMeshes = Number(opt('meshes', '1'));
const fail = (why, extra = {}) => { console.log(JSON.stringify({ ok: false, why, ...extra })); process.exit(1); };
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'palpate-chromium-'));
// The flags this machine needs (no sandbox as root, no GPU, no background network traffic).
const chrome = spawn('/usr/bin/chromium', ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic',
  '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--user-data-dir=' + profile, '--remote-debugging-port=0', '--window-size=1280,800', 'about:blank'],
  { stdio: ['ignore', 'ignore', 'pipe'], detached: true });
// Chromium's renderer, GPU and utility processes outlive a killed parent: kill its whole
// process group (detached: it leads one of its own).
const cleanup = () => { try { process.kill(-chrome.pid, 'SIGKILL'); } catch {} fs.rmSync(profile, { recursive: true, force: true }); };
process.on('exit', cleanup);
let lastProbe = null;
setTimeout(() => fail('timed out after ' + timeoutS + ' s' + (lastProbe && lastProbe.lit_fraction < 0.05 ? ': the canvas stayed blank' : ''),
                      { last: lastProbe }), timeoutS * 1000).unref();

const browserWs = await new Promise((resolve, reject) => {
  let text = '';
  chrome.stderr.on('data', (d) => {
    text += d;
    const m = text.match(/DevTools listening on (ws:\/\/\S+)/);
    if (m) resolve(m[1]);
  });
  chrome.on('exit', (code) => reject(new Error('chromium exited ' + code + ': ' + text.slice(-400))));
}).catch((e) => fail(String(e)));
const port = new URL(browserWs).port;
let pageWs = null;
for (let i = 0; i < 50 && !pageWs; ++i) {
  const list = await (await fetch(`http://127.0.0.1:${port}/json/list`)).json();
  const page = list.find((t) => t.type === 'page');
  if (page) pageWs = page.webSocketDebuggerUrl; else await sleep(100);
}
if (!pageWs) fail('no page target in chromium');

const cdp = new WebSocket(pageWs);
await new Promise((r, j) => { cdp.once('open', r); cdp.once('error', j); });
let nextId = 1;
const pending = new Map();
cdp.on('message', (m) => {
  const msg = JSON.parse(m);
  if (msg.id && pending.has(msg.id)) { pending.get(msg.id)(msg); pending.delete(msg.id); }
});
const call = (method, params = {}) => new Promise((resolve) => {
  const id = nextId++;
  pending.set(id, resolve);
  cdp.send(JSON.stringify({ id, method, params }));
}).then((msg) => { if (msg.error) fail(method + ': ' + msg.error.message); return msg.result; });
const probe = async () => {
  const r = await call('Runtime.evaluate', { expression: 'window.palpateView ? JSON.stringify(window.palpateView.probe()) : "null"', returnByValue: true });
  return JSON.parse(r.result.value);
};

await call('Page.enable');
await call('Page.navigate', { url });
// Wait until connected, the scene is in and drawn (the canvas not blank: the timeout says so
// if it stays blank), and a press is on.
let p = null;
for (;;) {
  await sleep(200);
  p = lastProbe = await probe();
  if (p && p.connected && p.states > 0 && p.meshes >= wantMeshes && p.lit_fraction >= 0.05 && p.force_N > forceN && p.arrow) break;
}
const first = p;
// The arrow's box now (a margin for its head), in CSS pixels = screenshot pixels at device
// scale 1: inside it, the screenshot now and the one a second later must differ (the arrow
// moved, grew, shrank or went).
const xs = first.arrow.map((q) => q[0]), ys = first.arrow.map((q) => q[1]);
const box = { x: Math.max(0, Math.min(...xs) - 12), y: Math.max(0, Math.min(...ys) - 12) };
box.width = Math.max(...xs) + 12 - box.x;
box.height = Math.max(...ys) + 12 - box.y;
const shotA = await call('Page.captureScreenshot', { format: 'png' });
await sleep(1000);
const shotB = await call('Page.captureScreenshot', { format: 'png' });
const second = await probe();
fs.writeFileSync(path.join(outDir, 'view_a.png'), Buffer.from(shotA.data, 'base64'));
fs.writeFileSync(path.join(outDir, 'view_b.png'), Buffer.from(shotB.data, 'base64'));
const imgA = decodePng(Buffer.from(shotA.data, 'base64')), imgB = decodePng(Buffer.from(shotB.data, 'base64'));
const boxPixels = differingPixels(imgA, imgB, box);
await sleep(300);
const third = await probe();
const findings = { first, second, third, arrow_box: box, full_shots_differ: shotA.data !== shotB.data,
  arrow_box_differing_pixels: boxPixels, arrow_box_differs: boxPixels >= 20 };
if (first.lit_fraction < 0.05) fail('the canvas is blank (' + (100 * first.lit_fraction).toFixed(1) + ' % lit)', findings);
if (shotA.data === shotB.data) fail('two screenshots a second apart during a press are identical', findings);
if (boxPixels < 20) fail('the force arrow\'s box did not change in a second (' + boxPixels + ' pixels differ)', findings);
if (third.states <= first.states) fail('the page stopped receiving states', findings);
console.log(JSON.stringify({ ok: true, ...findings }));
cdp.close();
process.exit(0);
