#!/usr/bin/env node
// Independent MCAP reader: @mcap/core's streaming reader (the one Foxglove itself uses; chunk CRCs
// checked, zstd/lz4 through @mcap/support) and protobufjs built from the FileDescriptorSet stored
// in the file.
//
// Usage: node tests/js/read_mcap.mjs FILE
//
// Prints the same JSON summary as tests/py/read_mcap.py (channels with schema name and encodings,
// message count and first/last log_time per channel, first/last log_time and duration of the file,
// metadata and attachment names, complete = ends with a footer), so the two readers can be compared
// with each other and with a golden summary. Nothing here knows this project's topics or messages.
//
// Checks, each a non-zero exit with one line naming the file, the record and what was wrong: every
// message decodes and holds no field its schema does not describe (sub-messages too); a Statistics
// record's per-channel counts equal the messages read. A file cut off mid-record is read up to the
// cut (the messages of its complete chunks), complete = false.

import { readFile } from "node:fs/promises";
import { basename } from "node:path";

import { McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers, protobufFromBinaryDescriptor } from "@mcap/support";
import protobuf from "protobufjs";

class ReadError extends Error {}

// Field numbers in `bytes` (a message of `type`, recursively) that `type` does not describe.
// protobufjs skips unknown fields silently, so walk the wire format ourselves.
function unknownFields(type, bytes, path = "") {
  const found = [];
  const reader = protobuf.Reader.create(bytes);
  while (reader.pos < reader.len) {
    const tag = reader.uint32();
    const id = tag >>> 3;
    const wireType = tag & 7;
    const field = type.fieldsById[id];
    if (field === undefined) {
      found.push(`${path}#${id}`);
      reader.skipType(wireType);
      continue;
    }
    field.resolve();
    if (field.resolvedType instanceof protobuf.Type && wireType === 2) {
      const sub = reader.bytes();
      found.push(...unknownFields(field.resolvedType, sub, `${path}${field.name}.`));
    } else {
      reader.skipType(wireType);
    }
  }
  return found;
}

function decoderFor(schema, channel) {
  if (channel.messageEncoding === "protobuf") {
    if (schema?.encoding !== "protobuf") {
      throw new ReadError(
        `channel ${channel.topic}: protobuf messages but schema encoding ${schema?.encoding}`,
      );
    }
    const type = protobufFromBinaryDescriptor(schema.data).lookupType(schema.name);
    return (data) => {
      type.decode(data);
      const unknown = unknownFields(type, data);
      if (unknown.length > 0) {
        throw new ReadError(`fields outside the schema: ${unknown.join(", ")}`);
      }
    };
  }
  if (channel.messageEncoding === "json") {
    const text = new TextDecoder("utf-8", { fatal: true });
    return (data) => JSON.parse(text.decode(data));
  }
  throw new ReadError(`channel ${channel.topic}: no decoder for "${channel.messageEncoding}"`);
}

async function summarise(path) {
  const bytes = new Uint8Array(await readFile(path));
  const reader = new McapStreamReader({
    decompressHandlers: await loadDecompressHandlers(),
    validateCrcs: true,
  });
  reader.append(bytes);
  const schemas = new Map();
  const channels = new Map();
  const decoders = new Map();
  const perChannel = {};
  const metadata = new Set();
  const attachments = new Set();
  let statistics;
  let complete = false;
  for (let record; (record = reader.nextRecord()); ) {
    switch (record.type) {
      case "Schema":
        schemas.set(record.id, record);
        break;
      case "Channel": {
        channels.set(record.id, record);
        const schema = schemas.get(record.schemaId);
        perChannel[record.topic] ??= {
          schema_name: schema?.name ?? "",
          schema_encoding: schema?.encoding ?? "",
          message_encoding: record.messageEncoding,
          message_count: 0,
          first_log_time_nanos: null,
          last_log_time_nanos: null,
        };
        break;
      }
      case "Message": {
        const channel = channels.get(record.channelId);
        if (channel === undefined) {
          throw new ReadError(`message on unknown channel id ${record.channelId}`);
        }
        const entry = perChannel[channel.topic];
        if (!decoders.has(record.channelId)) {
          decoders.set(record.channelId, decoderFor(schemas.get(channel.schemaId), channel));
        }
        try {
          decoders.get(record.channelId)(record.data);
        } catch (e) {
          throw new ReadError(
            `channel ${channel.topic} message #${entry.message_count} (log_time ${record.logTime}): does not decode: ${e.message}`,
          );
        }
        entry.message_count += 1;
        const t = record.logTime;
        if (entry.first_log_time_nanos === null || t < entry.first_log_time_nanos) {
          entry.first_log_time_nanos = t;
        }
        if (entry.last_log_time_nanos === null || t > entry.last_log_time_nanos) {
          entry.last_log_time_nanos = t;
        }
        break;
      }
      case "Metadata":
        metadata.add(record.name);
        break;
      case "Attachment":
        attachments.add(record.name);
        break;
      case "Statistics":
        statistics = record;
        break;
      case "Footer":
        complete = true;
        break;
      default:
        break;
    }
  }
  // Not done = the stream stopped inside a record: a cut-off file, read up to the cut.
  if (statistics !== undefined) {
    for (const [channelId, count] of statistics.channelMessageCounts) {
      const topic = channels.get(channelId).topic;
      if (BigInt(perChannel[topic].message_count) !== count) {
        throw new ReadError(
          `Statistics record says ${count} messages on ${topic}, ${perChannel[topic].message_count} read`,
        );
      }
    }
  }
  const read = Object.values(perChannel).filter((c) => c.message_count > 0);
  const first = read.length ? read.map((c) => c.first_log_time_nanos).reduce((a, b) => (b < a ? b : a)) : null;
  const last = read.length ? read.map((c) => c.last_log_time_nanos).reduce((a, b) => (b > a ? b : a)) : null;
  return {
    file: basename(path),
    complete,
    channels: perChannel,
    message_count: read.reduce((n, c) => n + c.message_count, 0),
    first_log_time_nanos: first,
    last_log_time_nanos: last,
    duration_nanos: read.length ? last - first : 0,
    metadata: [...metadata].sort(),
    attachments: [...attachments].sort(),
  };
}

// JSON with sorted keys, 2-space indent and 64-bit times as plain integers (as Python's json).
function toJson(value) {
  const sorted = (v) =>
    v !== null && typeof v === "object" && !Array.isArray(v)
      ? Object.fromEntries(Object.keys(v).sort().map((k) => [k, sorted(v[k])]))
      : Array.isArray(v)
        ? v.map(sorted)
        : v;
  const text = JSON.stringify(sorted(value), (_, v) => (typeof v === "bigint" ? `__bigint__${v}` : v), 2);
  return text.replace(/"__bigint__(-?\d+)"/g, "$1");
}

const args = process.argv.slice(2);
if (args.length !== 1) {
  console.error("usage: node read_mcap.mjs FILE");
  process.exit(2);
}
try {
  process.stdout.write(toJson(await summarise(args[0])) + "\n");
} catch (e) {
  console.error(`read_mcap.mjs: ${args[0]}: ${e.message}`);
  process.exit(1);
}
