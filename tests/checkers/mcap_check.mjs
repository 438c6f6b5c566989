// Independent check of an MCAP file, for palpate's tests: opens it with the MCAP project's
// reader (@mcap/core), indexed (footer, summary, chunk and message indexes) and streaming
// (every record in file order, chunk CRCs validated), checks the data section CRC itself
// (@mcap/core records it but does not check it), parses every schema with @foxglove/rosmsg
// as ros2msg and decodes every message with @foxglove/rosmsg2-serialization.
//
//   node mcap_check.mjs FILE.mcap
//
// Prints one JSON object: {profile, message_count, chunk_count, compression, topics: {topic:
// {count, schema, schema_encoding, message_encoding, metadata, first, last}}}; exits 1 with
// "mcap_check: ..." on stderr on any failure (the two reads disagreeing included).
import { McapIndexedReader, McapStreamReader, TempBuffer } from "@mcap/core";
import { crc32 } from "@foxglove/crc";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import zstd from "@foxglove/wasm-zstd";
import lz4 from "@foxglove/wasm-lz4";
import { readFile } from "node:fs/promises";

function fail(message) {
  process.stderr.write(`mcap_check: ${message}\n`);
  process.exit(1);
}

// JSON cannot hold BigInt or typed arrays; long byte arrays (point clouds) keep length + head.
function plain(value) {
  if (typeof value === "bigint") return Number(value);
  if (ArrayBuffer.isView(value)) {
    const a = Array.from(value, plain);
    return a.length > 256 ? { length: a.length, head: a.slice(0, 16) } : a;
  }
  if (Array.isArray(value)) return value.length > 256 ? { length: value.length, head: value.slice(0, 16).map(plain) } : value.map(plain);
  if (value && typeof value === "object") return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, plain(v)]));
  return value;
}

async function main() {
  const path = process.argv[2];
  if (!path) fail("usage: node mcap_check.mjs FILE.mcap");
  const bytes = new Uint8Array(await readFile(path));
  await zstd.isLoaded;
  await lz4.isLoaded;
  const decompressHandlers = {
    zstd: (buffer, size) => zstd.decompress(buffer, Number(size)),
    lz4: (buffer, size) => lz4(buffer, Number(size)),
  };

  const indexed = await McapIndexedReader.Initialize({ readable: new TempBuffer(bytes), decompressHandlers });
  if (indexed.header.profile !== "ros2") fail(`profile '${indexed.header.profile}', expected ros2`);
  if (!indexed.statistics) fail("no Statistics record in the summary");

  // Data End sits just before the summary; its CRC covers every byte from the leading magic.
  const dataEnd = Number(indexed.footer.summaryStart) - 13;
  if (bytes[dataEnd] !== 0x0f) fail(`no Data End record at byte ${dataEnd}`);
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const dataCrc = view.getUint32(dataEnd + 9, true);
  if (dataCrc === 0) fail("Data End has no data section CRC");
  const actualCrc = crc32(bytes.subarray(0, dataEnd));
  if (actualCrc !== dataCrc) fail(`data section CRC ${actualCrc}, Data End says ${dataCrc}`);

  const readers = new Map();
  for (const [id, channel] of indexed.channelsById) {
    const schema = indexed.schemasById.get(channel.schemaId);
    if (!schema) fail(`channel ${channel.topic} has no schema in the summary`);
    if (schema.encoding !== "ros2msg") fail(`schema ${schema.name} encoding '${schema.encoding}'`);
    if (channel.messageEncoding !== "cdr") fail(`channel ${channel.topic} encoding '${channel.messageEncoding}'`);
    if (!channel.metadata.has("offered_qos_profiles")) fail(`channel ${channel.topic} lacks offered_qos_profiles`);
    const definition = new TextDecoder().decode(schema.data);
    readers.set(id, new MessageReader(parse(definition, { ros2: true })));
  }

  const topics = {};
  let count = 0;
  for await (const m of indexed.readMessages()) {
    const channel = indexed.channelsById.get(m.channelId);
    const schema = indexed.schemasById.get(channel.schemaId);
    let decoded;
    try {
      decoded = readers.get(m.channelId).readMessage(m.data);
    } catch (e) {
      fail(`message ${count} on ${channel.topic} does not decode as ${schema.name}: ${e.message}`);
    }
    const t = (topics[channel.topic] ??= {
      count: 0, schema: schema.name, schema_encoding: schema.encoding, message_encoding: channel.messageEncoding,
      metadata: Object.fromEntries(channel.metadata), first: plain(decoded), first_publish_time_ns: Number(m.publishTime),
      first_log_time_ns: Number(m.logTime),
    });
    t.count++;
    t.last = plain(decoded);
    t.last_log_time_ns = Number(m.logTime);
    count++;
  }
  if (BigInt(count) !== indexed.statistics.messageCount)
    fail(`indexed read gave ${count} messages, Statistics says ${indexed.statistics.messageCount}`);
  for (const [id, n] of indexed.statistics.channelMessageCounts) {
    const topic = indexed.channelsById.get(id).topic;
    if (BigInt(topics[topic]?.count ?? 0) !== n) fail(`${topic}: ${topics[topic]?.count ?? 0} messages, Statistics says ${n}`);
  }

  // Streaming read: every record in file order, CRCs validated, counts must agree.
  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  stream.append(bytes);
  const streamCounts = {};
  const streamChannels = new Map();
  let footer = false;
  let record;
  while ((record = stream.nextRecord())) {
    if (record.type === "Channel") streamChannels.set(record.id, record.topic);
    if (record.type === "Message") {
      const topic = streamChannels.get(record.channelId);
      streamCounts[topic] = (streamCounts[topic] ?? 0) + 1;
    }
    if (record.type === "Footer") footer = true;
  }
  if (!footer || !stream.done()) fail("streaming read did not reach the Footer");
  for (const [topic, t] of Object.entries(topics))
    if (streamCounts[topic] !== t.count) fail(`${topic}: indexed ${t.count}, streaming ${streamCounts[topic]}`);

  const compressions = new Set(indexed.chunkIndexes.map((c) => c.compression));
  process.stdout.write(JSON.stringify({
    profile: indexed.header.profile,
    message_count: count,
    chunk_count: indexed.chunkIndexes.length,
    compression: [...compressions].join(","),
    topics,
  }) + "\n");
}

main().catch((e) => fail(e?.stack ?? String(e)));
