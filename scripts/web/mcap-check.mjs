// Opens a run.mcap with the libraries Foxglove reads ROS 2 bags with: @mcap/core's indexed reader (the
// summary, the chunk and message indexes), @foxglove/rosmsg's parser of each channel's ros2msg schema and
// @foxglove/rosmsg2-serialization's CDR reader for every message; JSON channels are parsed as JSON.
// Usage: node mcap-check.mjs FILE.mcap. Prints one JSON object: per topic its schema, encoding, message
// count and the first message's top-level fields; exits 1 when anything fails to open or decode.
import { readFile } from "node:fs/promises";
import { McapIndexedReader } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const [file] = process.argv.slice(2);
try {
  const bytes = await readFile(file);
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
  };
  const reader = await McapIndexedReader.Initialize({ readable });
  const readers = new Map();
  const topics = {};
  for (const [id, ch] of reader.channelsById) {
    const schema = reader.schemasById.get(ch.schemaId);
    if (ch.messageEncoding === "cdr") {
      if (!schema || schema.encoding !== "ros2msg") throw new Error(`${ch.topic}: CDR without a ros2msg schema`);
      readers.set(id, new MessageReader(parse(new TextDecoder().decode(schema.data), { ros2: true })));
    }
    topics[ch.topic] = { schema: schema ? schema.name : null, encoding: ch.messageEncoding, messages: 0, fields: null };
  }
  let total = 0;
  for await (const m of reader.readMessages()) {
    const ch = reader.channelsById.get(m.channelId);
    const r = readers.get(m.channelId);
    const value = r ? r.readMessage(m.data) : JSON.parse(new TextDecoder().decode(m.data));
    const t = topics[ch.topic];
    if (t.messages++ === 0) t.fields = Object.keys(value).sort();
    total++;
  }
  const profile = reader.header.profile;
  console.log(JSON.stringify({ profile, messages: total, chunks: reader.chunkIndexes.length, topics }));
} catch (e) {
  console.error(String(e && e.stack ? e.stack : e));
  process.exitCode = 1;
}
