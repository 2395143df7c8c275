// Reads an MCAP file with Foxglove's own reader (@mcap/core) and decodes every message with the
// schema the file carries (@foxglove/rosmsg parses the ros2msg text, @foxglove/rosmsg2-serialization
// decodes the CDR), as Foxglove does. Prints one JSON line per message: {topic, schemaName, logTime, value},
// then {"event": "end", "messages": N}.
//
// Usage: node read_mcap.js FILE.mcap
"use strict";

const fs = require("fs");
const { McapIndexedReader } = require("@mcap/core");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");
const fzstd = require("fzstd");

function readable(path) {
  const fd = fs.openSync(path, "r");
  const size = BigInt(fs.fstatSync(fd).size);
  return {
    size: async () => size,
    read: async (offset, length) => {
      const buffer = Buffer.alloc(Number(length));
      fs.readSync(fd, buffer, 0, Number(length), Number(offset));
      return new Uint8Array(buffer.buffer, buffer.byteOffset, buffer.byteLength);
    },
  };
}

function plain(value) {
  return JSON.parse(JSON.stringify(value, (_key, v) => {
    if (typeof v === "bigint") return v.toString();
    if (ArrayBuffer.isView(v)) return Array.from(v);
    return v;
  }));
}

async function main() {
  const reader = await McapIndexedReader.Initialize({
    readable: readable(process.argv[2]),
    decompressHandlers: { zstd: (data, size) => fzstd.decompress(data, new Uint8Array(Number(size))) },
  });
  const readers = new Map();
  for (const [id, channel] of reader.channelsById) {
    const schema = reader.schemasById.get(channel.schemaId);
    if (schema.encoding !== "ros2msg") throw new Error(`schema ${schema.name}: encoding ${schema.encoding}`);
    const definition = new TextDecoder().decode(schema.data);
    readers.set(id, { schemaName: schema.name, reader: new MessageReader(parse(definition, { ros2: true })) });
  }
  let count = 0;
  for await (const message of reader.readMessages()) {
    const { schemaName, reader: decoder } = readers.get(message.channelId);
    const topic = reader.channelsById.get(message.channelId).topic;
    const value = decoder.readMessage(message.data);
    process.stdout.write(JSON.stringify({ topic, schemaName, logTime: message.logTime.toString(),
                                          value: plain(value) }) + "\n");
    count += 1;
  }
  process.stdout.write(JSON.stringify({ event: "end", messages: count }) + "\n");
}

main().catch((err) => {
  process.stderr.write(`error: ${err.stack || err}\n`);
  process.exit(1);
});
