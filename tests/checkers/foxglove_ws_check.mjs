// palpate_view_server against independent clients: Foxglove's own @foxglove/ws-protocol
// client (over `ws`), Foxglove's .msg parser and ROS 2 CDR reader for the payloads, raw
// `ws` and raw TCP for misbehaviour and HTTP. Spawns the fixture
// (components/view/test/view_server_fixture.cpp), drives it through stdin, prints each check
// and the measured figures, exits 1 on any failed check.
// usage: node foxglove_ws_check.mjs PATH/TO/palpate_view_server_fixture
import { parse } from '@foxglove/rosmsg';
import { MessageReader } from '@foxglove/rosmsg2-serialization';
import WebSocket from 'ws';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { connectRaw, httpGet, maskedTextFrame } from './foxglove_raw.mjs';
// A CommonJS package whose named exports node cannot see statically.
import wsProtocol from '@foxglove/ws-protocol';

const { FoxgloveClient } = wsProtocol;

const EPOCH_NS = 1700000000000000000n;  // the fixture's timestamp of sample 0; sample n is + n ms
const THREE_DIR = '/usr/share/javascript/three';
const PROTOCOL = FoxgloveClient.SUPPORTED_SUBPROTOCOL;
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
let failures = 0;
const check = (ok, what) => { console.log((ok ? 'ok   ' : 'FAIL ') + what); if (!ok) failures += 1; };
async function waitFor(predicate, timeoutMs, what) {
  const end = Date.now() + timeoutMs;
  while (Date.now() < end) { if (predicate()) return true; await sleep(10); }
  check(false, 'timed out waiting for ' + what);
  return false;
}
setTimeout(() => { console.log('FAIL whole check timed out'); process.exit(1); }, 100000).unref();

// --- the fixture ------------------------------------------------------------------------
const root = fs.mkdtempSync(path.join(os.tmpdir(), 'palpate_view_check_'));
const token = 'palpate-view-index-' + process.pid;
fs.writeFileSync(path.join(root, 'index.html'), `<html><body>${token}</body></html>\n`);
const fixture = spawn(process.argv[2], ['--port', '0', '--root', root], { stdio: ['pipe', 'pipe', 'inherit'] });
let exitCode = null;
fixture.on('exit', (code) => { exitCode = code; });
const lines = [];
let partial = '';
fixture.stdout.on('data', (chunk) => {
  partial += chunk;
  const parts = partial.split('\n');
  partial = parts.pop();
  lines.push(...parts);
});
async function nextLine(timeoutMs = 5000) {
  await waitFor(() => lines.length > 0, timeoutMs, 'a fixture line');
  return lines.shift();
}
async function command(text) { fixture.stdin.write(text + '\n'); return nextLine(); }
async function stats() { return JSON.parse(await command('stats')); }
const rssKb = () => Number(/VmRSS:\s+(\d+)/.exec(fs.readFileSync(`/proc/${fixture.pid}/status`, 'utf8'))[1]);

const portLine = await nextLine();
const port = Number(/^port (\d+)$/.exec(portLine)?.[1]);
check(port > 0, `fixture listens on an ephemeral port (${portLine})`);
const url = `ws://127.0.0.1:${port}`;

// --- HTTP on the same port ---------------------------------------------------------------
{
  const index = await httpGet(port, '/');
  check(index.status === 200 && /text\/html/.test(index.headers['content-type']) && index.body.includes(token),
    `GET / → the mount's index.html (${index.status} ${index.headers['content-type']})`);
  const three = await httpGet(port, '/three/build/three.min.js');
  check(three.status === 200 && /javascript/.test(three.headers['content-type']) &&
        three.body.length === fs.statSync(path.join(THREE_DIR, 'three.min.js')).size,
    `GET /three/build/three.min.js → Debian's three.min.js (${three.status}, ${three.body.length} bytes)`);
  const orbit = await httpGet(port, '/three/examples/js/controls/OrbitControls.js');
  check(orbit.status === 200 && orbit.body.includes('OrbitControls'), 'GET /three/examples/js/controls/OrbitControls.js');
  for (const bad of ['/../etc/passwd', '/three/../../etc/passwd', '/%2e%2e/%2e%2e/etc/passwd', '/three/%2e%2e/%2e%2e/etc/passwd',
                     '/etc/passwd', '/missing.html']) {
    const reply = await httpGet(port, bad);
    check(reply.status === 404 && !reply.body.includes('root:'), `GET ${bad} → 404 (${reply.status})`);
  }
}

// --- upgrades without the subprotocol are refused ----------------------------------------
for (const protocols of [[], ['not.foxglove']]) {
  const status = await new Promise((resolve) => {
    const ws = new WebSocket(url, protocols);
    ws.on('unexpected-response', (req, res) => { resolve(res.statusCode); req.destroy(); });
    ws.on('open', () => { resolve('opened'); ws.terminate(); });
    ws.on('error', () => resolve('error'));
  });
  check(status === 400, `upgrade offering [${protocols}] refused with HTTP 400 (${status})`);
}

// --- a well-behaved Foxglove client ------------------------------------------------------
function foxgloveClient() {
  const ws = new WebSocket(url, [PROTOCOL]);
  const client = new FoxgloveClient({ ws });
  const state = { ws, client, serverInfo: null, channels: new Map(), unadvertised: [], statuses: [], messages: [], closed: null };
  client.on('serverInfo', (info) => { state.serverInfo = info; });
  client.on('advertise', (channels) => { for (const c of channels) state.channels.set(c.id, c); });
  client.on('unadvertise', (ids) => { state.unadvertised.push(...ids); for (const id of ids) state.channels.delete(id); });
  client.on('status', (status) => state.statuses.push(status));
  client.on('message', (message) => state.messages.push({ ...message, receivedMs: Date.now() }));
  client.on('close', (event) => { state.closed = { code: event.code, reason: String(event.reason) }; });
  return state;
}
const main = foxgloveClient();
await waitFor(() => main.serverInfo && main.channels.size >= 4, 5000, 'serverInfo and advertise');
check(main.ws.protocol === PROTOCOL, `server selected ${PROTOCOL} (${main.ws.protocol})`);
const info = main.serverInfo ?? {};
check(info.name === 'palpate-view-fixture' && Array.isArray(info.capabilities) && typeof info.sessionId === 'string' &&
      ['cdr', 'json'].every((e) => info.supportedEncodings?.includes(e)) && info.metadata?.fixture === 'palpate_view_server_fixture',
  'serverInfo: name, capabilities, supportedEncodings cdr+json, metadata, sessionId');
const byTopic = (state, topic) => [...state.channels.values()].find((c) => c.topic === topic);
const cdr = byTopic(main, '/counter/cdr'), json = byTopic(main, '/counter/json'), bulk = byTopic(main, '/bulk');
check(cdr?.encoding === 'cdr' && cdr.schemaName === 'palpate_test/msg/Point2' && cdr.schema === 'float64 x\nfloat64 y\n' &&
      cdr.schemaEncoding === 'ros2msg' && Number.isInteger(cdr.id), 'advertise /counter/cdr: id, encoding, schemaName, ros2msg schema');
check(json?.encoding === 'json' && json.schemaEncoding === 'jsonschema' && JSON.parse(json.schema).type === 'object',
  'advertise /counter/json: json with a jsonschema');
check(bulk !== undefined, 'advertise /bulk');

const reader = new MessageReader(parse(cdr.schema, { ros2: true }));
const cdrSub = main.client.subscribe(cdr.id);
const jsonSub = main.client.subscribe(json.id);
await sleep(1000);
const countSince = (state, sub, ms) => state.messages.filter((m) => m.subscriptionId === sub && m.receivedMs >= ms).length;
{
  const t0 = Date.now();
  await sleep(1000);
  const perSecond = countSince(main, cdrSub, t0);
  // Published at 1 kHz; on a loaded machine the niced server thread drops to newest.
  check(perSecond > 250, `one client gets /counter/cdr published at 1 kHz: ${perSecond} frames in 1 s`);
  const cdrFrames = main.messages.filter((m) => m.subscriptionId === cdrSub);
  let decodedOk = cdrFrames.length > 100, stampsOk = true, inOrder = true, previous = -1;
  for (const m of cdrFrames) {
    const bytes = new Uint8Array(m.data.buffer, m.data.byteOffset, m.data.byteLength);
    const point = reader.readMessage(bytes);
    decodedOk &&= bytes.length === 20 && Number.isInteger(point.x) && point.y === point.x / 2;
    stampsOk &&= m.timestamp === EPOCH_NS + BigInt(point.x) * 1000000n;
    inOrder &&= point.x > previous;
    previous = point.x;
  }
  check(inOrder, 'cdr samples arrive in publish order, none twice (dropping keeps the newest)');
  check(decodedOk, `${cdrFrames.length} cdr frames decode (Foxglove's CDR reader) to what was published: x = n, y = n/2`);
  check(stampsOk, 'cdr frames carry the published u64 timestamp (above 2^53)');
  const jsonFrames = main.messages.filter((m) => m.subscriptionId === jsonSub);
  const jsonOk = jsonFrames.length > 100 && jsonFrames.every((m) => {
    const n = JSON.parse(new TextDecoder().decode(m.data)).n;
    return m.timestamp === EPOCH_NS + BigInt(n) * 1000000n;
  });
  check(jsonOk, `${jsonFrames.length} json frames carry {"n": n} with its timestamp`);
  check(main.messages.every((m) => m.subscriptionId === cdrSub || m.subscriptionId === jsonSub), 'frames only for our subscriptions');
}
let s = await stats();
check(s.first_subscriber.includes(cdr.id) && s.first_subscriber.includes(json.id) && s.has_subscribers.cdr,
  `on_first_subscriber called for both channels (${JSON.stringify(s.first_subscriber)})`);

// --- channels that come and go ------------------------------------------------------------
{
  const dynamicId = Number((await command('add')).split(' ')[1]);
  await waitFor(() => main.channels.get(dynamicId)?.topic === '/dynamic', 3000, 'advertise of /dynamic');
  check(main.channels.get(dynamicId)?.topic === '/dynamic', `advertise of the added channel /dynamic (id ${dynamicId})`);
  main.client.subscribe(dynamicId);
  await sleep(100);
  await command('remove');
  await waitFor(() => main.unadvertised.includes(dynamicId), 3000, 'unadvertise of /dynamic');
  check(main.unadvertised.includes(dynamicId), 'unadvertise of the removed channel');
  const before = main.statuses.length;
  main.client.subscribe(dynamicId);
  await waitFor(() => main.statuses.length > before, 3000, 'status for a removed channel');
  check(main.statuses.at(-1)?.level === 2 && main.statuses.at(-1).message.includes(`unknown channel ${dynamicId}`),
    `subscribing to the removed channel → status error (${main.statuses.at(-1)?.message})`);
}

// --- unsubscribe stops frames -------------------------------------------------------------
{
  main.client.unsubscribe(jsonSub);
  await sleep(300);
  const t0 = Date.now();
  await sleep(500);
  check(countSince(main, jsonSub, t0) === 0 && countSince(main, cdrSub, t0) > 100,
    `after unsubscribe no json frames (${countSince(main, jsonSub, t0)}), cdr still flows (${countSince(main, cdrSub, t0)})`);
  s = await stats();
  check(s.last_unsubscriber.includes(json.id) && !s.has_subscribers.json, 'on_last_unsubscriber called for /counter/json');
}

const { misbehave } = await import('./foxglove_ws_misbehave.mjs');
await misbehave({ url, port, check, waitFor, sleep, stats, rssKb, main, cdr, bulk, cdrSub, foxgloveClient,
                  connectRaw, maskedTextFrame });

// --- still serving, then a clean shutdown --------------------------------------------------
{
  const t0 = Date.now();
  await sleep(500);
  check(countSince(main, cdrSub, t0) > 100 && main.closed === null,
    `after all the misbehaviour the first client still gets data (${countSince(main, cdrSub, t0)} frames in 0.5 s)`);
  const fresh = foxgloveClient();
  await waitFor(() => fresh.serverInfo && fresh.channels.size === 4, 3000, 'a fresh client');
  check(fresh.channels.size === 4, 'a fresh client gets serverInfo and the 4 channels');
  // A latched channel's one sample, published before either client existed, reaches each.
  const latched = byTopic(fresh, '/latched');
  const latchedSub = fresh.client.subscribe(latched.id);
  await waitFor(() => fresh.messages.some((m) => m.subscriptionId === latchedSub), 3000, 'the latched sample');
  await sleep(200);
  const got = fresh.messages.filter((m) => m.subscriptionId === latchedSub);
  check(got.length === 1 && new TextDecoder().decode(got[0].data) === '{"once":true}' && got[0].timestamp === EPOCH_NS,
    `a late subscriber to a latched channel gets its one sample once (${got.length} frame(s))`);
  s = await stats();
  const p = s.publish;
  console.log(`figures: publish() mean ${p.mean_ns} ns, max ${p.max_ns} ns (wall, preemption included) over ` +
              `${p.calls} calls; fixture RSS ${rssKb()} kB; clients now ${s.clients.length}`);
  // Sleeping inside publish() is only allowed behind the owner's own add/remove_channel (2
  // of each here: they take the channel map's lock for writing).
  check(p.slept <= 2, `publish() never slept on a client: ${p.slept} of ${p.rounds} publish rounds slept`);
  check(p.max_ns < 1e9, `no publish() took a second (a stalled client would stall it for good): max ${p.max_ns} ns`);
  const t1 = Date.now();
  fixture.stdin.write('quit\n');
  await waitFor(() => exitCode !== null && main.closed && fresh.closed, 4000, 'fixture exit');
  check(exitCode === 0 && Date.now() - t1 < 3000, `quit: fixture exits 0 in ${Date.now() - t1} ms`);
  check(main.closed?.code === 1001, `clients closed with 1001 going away (${JSON.stringify(main.closed)})`);
}
fs.rmSync(root, { recursive: true, force: true });
if (exitCode === null) fixture.kill('SIGKILL');
console.log(failures === 0 ? 'all checks passed' : `${failures} check(s) failed`);
process.exit(failures === 0 ? 0 : 1);
