// Misbehaving clients for foxglove_ws_check.mjs: protocol errors get a status error and the
// connection stays up; a flood of them or frame-level garbage closes it; rapid connects,
// client 17 and a client that never reads leave the server serving the well-behaved one.
import WebSocket from 'ws';

const PROTOCOL = 'foxglove.websocket.v1';

export async function misbehave(t) {
  const { url, port, check, waitFor, sleep, stats, rssKb, main, cdr, bulk, cdrSub, foxgloveClient } = t;

  const rawWs = () => {
    const ws = new WebSocket(url, [PROTOCOL]);
    const st = { ws, statuses: [], closed: null, opened: false };
    ws.on('open', () => { st.opened = true; });
    ws.on('message', (data, isBinary) => {
      if (isBinary) return;
      const message = JSON.parse(data.toString());
      if (message.op === 'status') st.statuses.push(message);
    });
    ws.on('close', (code, reason) => { st.closed = { code, reason: reason.toString() }; });
    ws.on('error', (error) => { st.error = error.message; });
    return st;
  };
  const clientCount = async () => (await stats()).clients.length;

  // --- protocol errors: a status error each, the connection stays up -----------------------
  {
    const bad = rawWs();
    await waitFor(() => bad.opened, 3000, 'raw ws open');
    const cases = [
      ['garbage text', () => bad.ws.send('hello{'), 'not valid JSON'],
      ['unknown op', () => bad.ws.send(JSON.stringify({ op: 'frobnicate' })), "unsupported op 'frobnicate'"],
      ['subscribe to an unknown channel', () => bad.ws.send(JSON.stringify({ op: 'subscribe', subscriptions: [{ id: 1, channelId: 9999 }] })), 'unknown channel 9999'],
      ['first subscription', () => bad.ws.send(JSON.stringify({ op: 'subscribe', subscriptions: [{ id: 5, channelId: cdr.id }] })), null],
      ['duplicate subscription id', () => bad.ws.send(JSON.stringify({ op: 'subscribe', subscriptions: [{ id: 5, channelId: bulk.id }] })), 'id already in use'],
      ['unsubscribe of an unknown id', () => bad.ws.send(JSON.stringify({ op: 'unsubscribe', subscriptionIds: [77] })), 'unknown subscription id 77'],
      ['binary garbage', () => bad.ws.send(Buffer.from([0x7f, 1, 2, 3])), 'unknown binary opcode 0x7f'],
      ['client publish without the capability', () => bad.ws.send(Buffer.from([0x01, 0, 0, 0, 0])), 'clientPublish'],
    ];
    for (const [what, send, expected] of cases) {
      const before = bad.statuses.length;
      send();
      if (expected === null) { await sleep(100); check(bad.statuses.length === before, `${what}: no error`); continue; }
      await waitFor(() => bad.statuses.length > before, 3000, 'status for ' + what);
      const status = bad.statuses.at(-1);
      check(status?.level === 2 && status.message.includes(expected), `${what} → status error "${status?.message}"`);
    }
    await sleep(100);
    check(bad.closed === null, 'the connection stays up after 7 errors');
    for (let i = 0; i < 20; ++i) bad.ws.send('garbage ' + i);
    await waitFor(() => bad.closed !== null, 3000, 'close after an error flood');
    check(bad.closed?.code === 4001 && bad.statuses.length === 16,
      `a flood of errors closes the connection with 4001 after 16 status errors (${bad.statuses.length}, ${JSON.stringify(bad.closed)} ${bad.error ?? ''})`);
  }

  // --- frame-level garbage: the server drops the connection --------------------------------
  for (const [what, bytes] of [['an unmasked client frame', Buffer.from([0x81, 0x02, 0x68, 0x69])],
                               ['a reserved opcode', Buffer.from([0x83, 0x80, 1, 2, 3, 4])],
                               ['random bytes', Buffer.from(Array.from({ length: 64 }, (_, i) => (i * 73 + 11) & 0xff))]]) {
    const raw = await t.connectRaw(port, PROTOCOL);
    let closed = false;
    raw.socket.on('close', () => { closed = true; });
    raw.socket.on('error', () => {});
    raw.socket.on('data', () => {});
    raw.socket.resume();
    raw.socket.write(bytes);
    await waitFor(() => closed, 3000, 'drop after ' + what);
    check(raw.status === 101 && closed, `${what} → connection dropped`);
  }

  // --- 50 connects in a row, then 50 dropped mid-handshake ---------------------------------
  {
    let opened = 0;
    for (let i = 0; i < 50; ++i) {
      const c = rawWs();
      await waitFor(() => c.opened || c.closed, 3000, 'connect ' + i);
      if (c.opened) opened += 1;
      if (i % 2 === 0) c.ws.close(); else c.ws.terminate();
      await waitFor(() => c.closed !== null, 3000, 'close ' + i);
    }
    check(opened === 50, `50 connects in a row all opened (${opened})`);
    for (let i = 0; i < 50; ++i) rawWs().ws.terminate();
    await sleep(500);
    let count = 0;
    for (let i = 0; i < 30 && (count = await clientCount()) !== 1; ++i) await sleep(100);
    check(count === 1, `after 100 short connections only the first client remains (${count})`);
  }

  // --- client 17 is closed with a reason ----------------------------------------------------
  {
    const extra = [];
    for (let i = 0; i < 15; ++i) extra.push(foxgloveClient());
    await waitFor(() => extra.every((c) => c.serverInfo), 5000, '15 more clients');
    const seventeenth = foxgloveClient();
    await waitFor(() => seventeenth.closed !== null, 3000, 'client 17 closed');
    check(seventeenth.closed?.code === 1013 && seventeenth.closed.reason.includes('too many clients'),
      `client 17 closed: ${JSON.stringify(seventeenth.closed)}`);
    check(extra.every((c) => c.closed === null && c.serverInfo) && (await stats()).refused_clients >= 1,
      '16 clients served, the refusal counted');
    for (const c of extra) c.client.close();
    let count = 0;
    for (let i = 0; i < 30 && (count = await clientCount()) !== 1; ++i) await sleep(100);
    check(count === 1, `the 15 closed clients are gone (${count})`);
  }

  // --- a client that never reads -------------------------------------------------------------
  {
    const rssBefore = rssKb();
    const stalled = await t.connectRaw(port, PROTOCOL);
    stalled.socket.on('error', () => {});
    stalled.socket.write(t.maskedTextFrame(JSON.stringify({ op: 'subscribe', subscriptions: [
      { id: 1, channelId: bulk.id }, { id: 2, channelId: cdr.id }] })));
    const t0 = Date.now();
    let stalledStats = null;
    for (let i = 0; i < 40; ++i) {
      await sleep(500);
      stalledStats = (await stats()).clients.find((c) => c.subscriptions === 2);
      if (stalledStats?.dropped > 100 && Date.now() - t0 > 3000) break;
    }
    const frames = main.messages.filter((m) => m.subscriptionId === cdrSub && m.receivedMs >= t0);
    let maxGapMs = 0;
    for (let i = 1; i < frames.length; ++i) maxGapMs = Math.max(maxGapMs, frames[i].receivedMs - frames[i - 1].receivedMs);
    const seconds = (Date.now() - t0) / 1000;
    check(stalledStats?.dropped > 100, `the stalled client's samples are dropped to newest: ${JSON.stringify(stalledStats)}`);
    check(frames.length > 250 * seconds && maxGapMs < 1000,
      `meanwhile the first client gets ${Math.round(frames.length / seconds)} frames/s, longest gap ${maxGapMs} ms`);
    const rssAfter = rssKb();
    check(rssAfter - rssBefore < 64 * 1024, `memory stays bounded: RSS ${rssBefore} → ${rssAfter} kB`);
    stalled.socket.destroy();
    let count = 0;
    for (let i = 0; i < 30 && (count = await clientCount()) !== 1; ++i) await sleep(100);
    check(count === 1, `the stalled client is gone once its socket closes (${count})`);
  }
}
