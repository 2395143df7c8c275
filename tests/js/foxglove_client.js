// A Foxglove WebSocket client built from Foxglove's own packages, for tests/rz_bridge.
//
//   node foxglove_client.js listen URL SECONDS TOPIC...   print every advertised channel, subscribe to
//       TOPIC..., for SECONDS from the first message of the first TOPIC and until every TOPIC has given one
//       (a slow drive's 1 Hz topics come late; at most 60 s), decode each message with
//       @foxglove/rosmsg2-serialization using the advertised schema, one JSON line per event on stdout
//   node foxglove_client.js bench URL SECONDS OUT        subscribe to every channel, count messages per topic
//       for SECONDS after a 1 s warm-up, and write to OUT (JSON) each stamped message's delay
//       (receipt minus header stamp, read from the CDR bytes) for the topics of the fl corner
//   node foxglove_client.js cycles URL N                  N times: connect, subscribe to every channel,
//       wait for one message, disconnect; prints {"cycles": N, "messages": ...}
//
// The SDK server speaks "foxglove.sdk.v1", the client library "foxglove.websocket.v1": offer both,
// as the Foxglove app does.
"use strict";
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");
const WebSocket = require("ws");

const SUBPROTOCOLS = [FoxgloveClient.SUPPORTED_SUBPROTOCOL, "foxglove.sdk.v1"];

function emit(obj) {
  process.stdout.write(JSON.stringify(obj, (_k, v) => (typeof v === "bigint" ? Number(v) : v)) + "\n");
}

function connect(url) {
  return new FoxgloveClient({ ws: new WebSocket(url, SUBPROTOCOLS) });
}

function listen(url, seconds, topics) {
  const client = connect(url);
  const readers = new Map(); // subscription id -> [topic, reader]
  const wanted = new Set(topics);
  client.on("open", () => emit({ event: "open" }));
  client.on("error", (err) => emit({ event: "error", message: String(err && err.message) }));
  const byChannel = new Map(); // channel id -> [topic, reader], to subscribe again
  client.on("advertise", (channels) => {
    for (const ch of channels) {
      emit({ event: "channel", topic: ch.topic, encoding: ch.encoding, schemaName: ch.schemaName,
             schemaEncoding: ch.schemaEncoding, schemaLength: ch.schema.length });
      if (wanted.has(ch.topic)) {
        wanted.delete(ch.topic);
        const entry = [ch.topic, new MessageReader(parse(ch.schema, { ros2: true }))];
        byChannel.set(ch.id, entry);
        readers.set(client.subscribe(ch.id), entry);
      }
    }
  });
  // The SDK's server (foxglove-sdk 0.30, ConnectedClient::advertise_channels) sends an advertisement before it
  // records the channel as advertised to this client, so a subscription that arrives in between is refused with
  // "Unknown channel ID: N" and dropped. The channel is known a moment later: subscribe again, as a user would.
  // At most 20 times a channel: one that stays unknown was withdrawn; the listen then ends at its 60 s cap.
  const retries = new Map();
  client.on("status", ({ message }) => {
    const refused = /Unknown channel ID: (\d+)/.exec(String(message));
    const id = refused ? Number(refused[1]) : undefined;
    const entry = byChannel.get(id);
    if (!entry || (retries.get(id) ?? 0) >= 20) return;
    retries.set(id, (retries.get(id) ?? 0) + 1);
    emit({ event: "resubscribe", topic: entry[0], message });
    setTimeout(() => readers.set(client.subscribe(id), entry), 100);
  });
  const finish = () => { client.close(); emit({ event: "done" }); process.exit(0); };
  client.on("close", () => { emit({ event: "close" }); process.exit(0); }); // the server went away
  let started = false;
  let due = false; // SECONDS have passed since the first message of the first topic
  const seen = new Set();
  const topicCount = new Set(topics).size;
  const finishWhenAllSeen = () => { if (due && seen.size === topicCount) finish(); };
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const entry = readers.get(subscriptionId);
    if (!entry) return;
    seen.add(entry[0]);
    if (!started && entry[0] === topics[0]) {
      started = true;
      setTimeout(() => { due = true; finishWhenAllSeen(); }, seconds * 1000);
    }
    const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    emit({ event: "message", topic: entry[0], receive_ns: Number(timestamp), wall_ns: Date.now() * 1e6,
           value: entry[1].readMessage(bytes) });
    finishWhenAllSeen();
  });
  setTimeout(finish, 60000); // no message at all: give up
}

async function cycles(url, n) {
  let messages = 0;
  for (let i = 0; i < n; i++) {
    await new Promise((resolve, reject) => {
      const client = connect(url);
      const timer = setTimeout(() => reject(new Error(`cycle ${i}: no message within 20 s`)), 20000);
      client.on("error", (err) => reject(err));
      client.on("advertise", (channels) => { for (const ch of channels) client.subscribe(ch.id); });
      let done = false;
      client.on("message", () => {
        if (done) return; // messages already on the wire when the client closes
        done = true;
        messages += 1;
        clearTimeout(timer);
        client.close();
        resolve();
      });
    });
  }
  emit({ cycles: n, messages });
}

function bench(url, seconds, out) {
  const client = connect(url);
  const topics = new Map(); // subscription id -> topic
  const counts = {};
  const delays = {};
  let t0 = null;
  const now = () => performance.timeOrigin + performance.now(); // ms since the epoch, sub-ms resolution
  client.on("advertise", (channels) => {
    for (const ch of channels) topics.set(client.subscribe(ch.id), ch.topic);
  });
  client.on("message", ({ subscriptionId, data }) => {
    const received = now();
    if (t0 === null) t0 = received;
    if (received < t0 + 1000) return;
    const topic = topics.get(subscriptionId);
    counts[topic] = (counts[topic] || 0) + 1;
    if (topic.startsWith("/fl/") && data.byteLength >= 12) { // a std_msgs/Header first: sec, nanosec after 4 bytes
      const sec = data.getInt32(4, true), nanosec = data.getUint32(8, true);
      (delays[topic] = delays[topic] || []).push(received - (sec * 1e3 + nanosec / 1e6));
    }
  });
  const finish = () => {
    require("fs").writeFileSync(out, JSON.stringify({ window_s: seconds, counts, delays_ms: delays }));
    client.close();
    process.exit(0);
  };
  client.on("error", (err) => { console.error(String(err && err.message)); process.exit(1); });
  setTimeout(() => { console.error("no message within 60 s"); process.exit(1); }, 60000 + seconds * 1000);
  const wait = setInterval(() => { if (t0 !== null) { clearInterval(wait); setTimeout(finish, 1000 + seconds * 1000); } }, 50);
}

const [mode, url, arg, ...rest] = process.argv.slice(2);
if (mode === "listen") {
  listen(url, Number(arg), rest);
} else if (mode === "bench") {
  bench(url, Number(arg), rest[0]);
} else if (mode === "cycles") {
  cycles(url, Number(arg)).then(() => process.exit(0), (err) => { console.error(String(err)); process.exit(1); });
} else {
  console.error("usage: node foxglove_client.js listen URL SECONDS TOPIC... | cycles URL N");
  process.exit(2);
}
