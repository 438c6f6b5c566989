// A Foxglove client (Foxglove's own @foxglove/ws-protocol, over `ws`) against palpate's live
// view: waits for the channels of the topics named, subscribes to them, decodes each
// message with @foxglove/rosmsg2-serialization from the schema text the server advertised
// (ros2msg) or as JSON, and prints one JSON line: per topic the channel, the message count
// and the first and last decoded messages.
// usage: node view_live_check.mjs ws://127.0.0.1:PORT --topics /a,/b [--messages N] [--once /c,/d] [--timeout S]
//   --once: topics published rarely (the scene): one message each is enough
//        node view_live_check.mjs ws://127.0.0.1:PORT --all --duration S
//   --all --duration S: subscribe to every channel (as a Foxglove user opening every panel
//   would), decode everything for S seconds, then print the counts (for the cost bench).
//        node view_live_check.mjs ws://127.0.0.1:PORT --watch TOPIC [--timeout S]
//   --watch: print "advertised TOPIC" when its channel appears and "unadvertised TOPIC" when
//   it goes (writers coming and going), then the result line.
import wsProtocol from '@foxglove/ws-protocol';
import { parse } from '@foxglove/rosmsg';
import { MessageReader } from '@foxglove/rosmsg2-serialization';
import WebSocket from 'ws';

const { FoxgloveClient } = wsProtocol;  // a CommonJS package

const args = process.argv.slice(2);
const opt = (name, def) => { const i = args.indexOf('--' + name); return i >= 0 ? args[i + 1] : def; };
const once = opt('once', '').split(',').filter(Boolean);
const topics = [...opt('topics', '').split(',').filter(Boolean), ...once];
const wanted = Number(opt('messages', '20'));
const timeoutS = Number(opt('timeout', '30'));
const all = args.includes('--all');
const durationS = Number(opt('duration', '0'));
const watch = opt('watch', '');
const watchedIds = new Set();
const result = { server: null, channels: {}, topics: {}, statuses: [] };
let finished = false;
const done = (ok, why) => {
  if (finished) return;
  finished = true;
  // Big arrays (mesh points) are cut to their first elements: the line stays small.
  const text = JSON.stringify({ ok, why, ...result }, (k, v) => {
    if (typeof v === 'bigint') return Number(v);
    if (ArrayBuffer.isView(v)) return Array.from(v).slice(0, 64);
    if (Array.isArray(v) && v.length > 256) return v.slice(0, 16);
    return v;
  });
  // Exit only once the line is written: a pipe is asynchronous in node.
  process.stdout.write(text + '\n', () => process.exit(ok ? 0 : 1));
};
if (durationS > 0) setTimeout(() => done(true, ''), durationS * 1000).unref();
else setTimeout(() => done(false, 'timed out after ' + timeoutS + ' s'), timeoutS * 1000).unref();

const client = new FoxgloveClient({ ws: new WebSocket(args[0], [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
const readers = new Map();  // subscription id → {topic, decode}
client.on('error', (e) => done(false, 'client error: ' + e.message));
client.on('serverInfo', (info) => { result.server = info; });
client.on('status', (s) => result.statuses.push(s));
client.on('unadvertise', (ids) => {
  if (watch && ids.some((id) => watchedIds.has(id))) {
    console.log('unadvertised ' + watch);
    done(true, '');
  }
});
client.on('advertise', (channels) => {
  for (const ch of channels) {
    if (watch && ch.topic === watch) {
      watchedIds.add(ch.id);
      console.log('advertised ' + watch);
    }
    result.channels[ch.topic] = { id: ch.id, encoding: ch.encoding, schemaName: ch.schemaName, schemaEncoding: ch.schemaEncoding };
    if (!(all || topics.includes(ch.topic)) || [...readers.values()].some((r) => r.topic === ch.topic)) continue;
    let decode;
    if (ch.encoding === 'cdr') {
      if (ch.schemaEncoding !== 'ros2msg') done(false, ch.topic + ': schemaEncoding ' + ch.schemaEncoding);
      const reader = new MessageReader(parse(ch.schema, { ros2: true }));
      decode = (data) => reader.readMessage(data);
    } else if (ch.encoding === 'json') {
      decode = (data) => JSON.parse(new TextDecoder().decode(data));
    } else {
      done(false, ch.topic + ': unknown encoding ' + ch.encoding);
    }
    readers.set(client.subscribe(ch.id), { topic: ch.topic, decode });
  }
});
client.on('message', ({ subscriptionId, timestamp, data }) => {
  const r = readers.get(subscriptionId);
  if (!r) done(false, 'a message for unknown subscription ' + subscriptionId);
  let msg;
  try { msg = r.decode(data); } catch (e) { done(false, r.topic + ': does not decode: ' + e.message); }
  const t = (result.topics[r.topic] ??= { count: 0, first: msg, first_timestamp_ns: Number(timestamp) });
  t.count++;
  t.last = msg;
  if (all) { delete t.first; delete t.last; }  // counts only: keep the output small
  const enough = (name) => (result.topics[name]?.count ?? 0) >= (once.includes(name) ? 1 : wanted);
  if (!all && topics.every(enough)) done(true, '');
});
