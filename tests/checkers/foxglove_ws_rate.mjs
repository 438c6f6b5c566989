// Throughput of palpate_view_server to one Foxglove client, by hand (not a CTest test: its
// figures depend on the machine). Spawns the fixture publishing at --rate_hz on
// /counter/cdr and /counter/json, subscribes to both with Foxglove's client for --seconds,
// and prints frames/s received, the fixture's publish() cost and the server thread's CPU.
// usage: node foxglove_ws_rate.mjs PATH/TO/palpate_view_server_fixture [--rate_hz 1000] [--seconds 5]
import wsProtocol from '@foxglove/ws-protocol';
import WebSocket from 'ws';
import { spawn } from 'node:child_process';
import fs from 'node:fs';

const { FoxgloveClient } = wsProtocol;
const args = process.argv.slice(2);
const opt = (name, fallback) => { const i = args.indexOf('--' + name); return i >= 0 ? args[i + 1] : fallback; };
const rateHz = Number(opt('rate_hz', '1000'));
const seconds = Number(opt('seconds', '5'));
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

const fixture = spawn(args[0], ['--port', '0', '--rate_hz', String(rateHz)], { stdio: ['pipe', 'pipe', 'ignore'] });
const lines = [];
fixture.stdout.on('data', (chunk) => lines.push(...String(chunk).split('\n').filter(Boolean)));
while (lines.length === 0) await sleep(10);
const port = Number(lines.shift().split(' ')[1]);

// The server thread is the fixture's thread with a positive nice value (field 19 of stat).
const threadTicks = () => {
  for (const tid of fs.readdirSync(`/proc/${fixture.pid}/task`)) {
    const fields = fs.readFileSync(`/proc/${fixture.pid}/task/${tid}/stat`, 'utf8').split(') ')[1].split(' ');
    if (Number(fields[16]) > 0) return Number(fields[11]) + Number(fields[12]);  // utime + stime
  }
  return NaN;
};

const client = new FoxgloveClient({ ws: new WebSocket(`ws://127.0.0.1:${port}`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
let received = 0;
client.on('advertise', (channels) => {
  for (const c of channels) if (c.topic.startsWith('/counter/')) client.subscribe(c.id);
});
client.on('message', () => { received += 1; });
await sleep(1000);
const ticks0 = threadTicks();
const count0 = received;
await sleep(seconds * 1000);
const framesPerSecond = (received - count0) / seconds;
const cpuPercent = (100 * (threadTicks() - ticks0)) / 100 / seconds;  // USER_HZ = 100
fixture.stdin.write('stats\n');
while (lines.length === 0) await sleep(10);
const stats = JSON.parse(lines.shift());
console.log(JSON.stringify({
  published_per_s: 2 * rateHz, received_per_s: framesPerSecond, server_thread_cpu_percent: cpuPercent,
  publish_mean_ns: stats.publish.mean_ns, publish_max_ns: stats.publish.max_ns, dropped: stats.clients[0]?.dropped,
}));
fixture.stdin.write('quit\n');
client.close();
