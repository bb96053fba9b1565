#!/usr/bin/env python3
"""Independent MCAP reader: PyPI `mcap` (streaming, CRCs checked) + `mcap-protobuf-support`.

Usage: read_mcap.py FILE [--out SUMMARY.json]

Reads every record of FILE front to back, decodes every message with the schema stored in the file
(protobuf: the FileDescriptorSet; json: JSON text) and prints a summary as JSON: channels with their
schema name and encodings, message count and first/last log_time per channel, the file's first and
last log_time and duration, metadata and attachment names, and whether the file is complete (ends
with a footer). Nothing here knows this project's topics or messages, so it checks any MCAP file.

Checks, each a non-zero exit with one line naming the file, the record and what was wrong:
- every message decodes, with no field the schema does not describe (in sub-messages too);
- when the file has a Statistics record, its per-channel counts equal the messages read.

A file cut off mid-record (a crash, a power cut) is read up to the cut: the messages of the complete
chunks count, `complete` is false. tests/js/read_mcap.mjs (@mcap/core) prints the same summary.
"""
import json
import os
import sys

from mcap.exceptions import EndOfFile
from mcap.records import Attachment, Channel, Footer, Message, Metadata, Schema, Statistics
from mcap.stream_reader import StreamReader
from google.protobuf.unknown_fields import UnknownFieldSet
from mcap_protobuf.decoder import DecoderFactory


class ReadError(Exception):
    pass


def unknown_fields_in(message, path=""):
    """Field numbers in `message` (and its sub-messages) that its schema does not describe."""
    found = [f"{path}#{field.field_number}" for field in UnknownFieldSet(message)]
    for descriptor, value in message.ListFields():
        if descriptor.message_type is None:
            continue
        repeated = (
            descriptor.is_repeated  # protobuf >= 5.29
            if hasattr(descriptor, "is_repeated")
            else descriptor.label == descriptor.LABEL_REPEATED
        )
        values = value if repeated else [value]
        for i, sub in enumerate(values):
            found += unknown_fields_in(sub, f"{path}{descriptor.name}[{i}].")
    return found


def decoder_for(protobuf, schema, channel):
    """A function bytes -> None that raises on a message the schema does not describe."""
    if channel.message_encoding == "protobuf":
        decode = protobuf.decoder_for("protobuf", schema)
        if decode is None:
            raise ReadError(
                f"channel {channel.topic}: protobuf messages but schema encoding "
                f"{schema.encoding if schema else None!r}"
            )

        def check(data):
            unknown = unknown_fields_in(decode(data))
            if unknown:
                raise ReadError(f"fields outside the schema: {', '.join(unknown)}")

        return check
    if channel.message_encoding == "json":
        return lambda data: json.loads(data.decode("utf-8"))
    raise ReadError(f"channel {channel.topic}: no decoder for {channel.message_encoding!r}")


def summarise(path):
    protobuf = DecoderFactory()
    schemas, channels, decoders = {}, {}, {}
    per_channel = {}
    metadata, attachments = [], []
    statistics = None
    complete = False
    with open(path, "rb") as f:
        reader = StreamReader(f, validate_crcs=True)
        records = reader.records
        while True:
            try:
                record = next(records)
            except StopIteration:
                break
            except EndOfFile:
                break  # cut off: what was read so far stands
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
                per_channel.setdefault(
                    record.topic,
                    {
                        "schema_name": schemas[record.schema_id].name if record.schema_id else "",
                        "schema_encoding": (
                            schemas[record.schema_id].encoding if record.schema_id else ""
                        ),
                        "message_encoding": record.message_encoding,
                        "message_count": 0,
                        "first_log_time_nanos": None,
                        "last_log_time_nanos": None,
                    },
                )
            elif isinstance(record, Message):
                channel = channels.get(record.channel_id)
                if channel is None:
                    raise ReadError(f"message on unknown channel id {record.channel_id}")
                entry = per_channel[channel.topic]
                if record.channel_id not in decoders:
                    decoders[record.channel_id] = decoder_for(
                        protobuf, schemas.get(channel.schema_id), channel
                    )
                try:
                    decoders[record.channel_id](record.data)
                except Exception as e:  # the decoder's own error, whatever its type
                    raise ReadError(
                        f"channel {channel.topic} message #{entry['message_count']} "
                        f"(log_time {record.log_time}): does not decode: {e}"
                    ) from e
                entry["message_count"] += 1
                t = record.log_time
                if entry["first_log_time_nanos"] is None or t < entry["first_log_time_nanos"]:
                    entry["first_log_time_nanos"] = t
                if entry["last_log_time_nanos"] is None or t > entry["last_log_time_nanos"]:
                    entry["last_log_time_nanos"] = t
            elif isinstance(record, Metadata):
                metadata.append(record.name)
            elif isinstance(record, Attachment):
                attachments.append(record.name)
            elif isinstance(record, Statistics):
                statistics = record
            elif isinstance(record, Footer):
                complete = True
    # Channels and metadata are repeated in the summary section: count each once.
    metadata = sorted(set(metadata))
    attachments = sorted(set(attachments))
    if statistics is not None:
        for channel_id, count in statistics.channel_message_counts.items():
            topic = channels[channel_id].topic
            if per_channel[topic]["message_count"] != count:
                raise ReadError(
                    f"Statistics record says {count} messages on {topic}, "
                    f"{per_channel[topic]['message_count']} read"
                )
    firsts = [c["first_log_time_nanos"] for c in per_channel.values() if c["message_count"]]
    lasts = [c["last_log_time_nanos"] for c in per_channel.values() if c["message_count"]]
    first, last = (min(firsts), max(lasts)) if firsts else (None, None)
    return {
        "file": os.path.basename(path),
        "complete": complete,
        "channels": per_channel,
        "message_count": sum(c["message_count"] for c in per_channel.values()),
        "first_log_time_nanos": first,
        "last_log_time_nanos": last,
        "duration_nanos": (last - first) if firsts else 0,
        "metadata": metadata,
        "attachments": attachments,
    }


def main(argv):
    if len(argv) not in (2, 4) or (len(argv) == 4 and argv[2] != "--out"):
        print("usage: read_mcap.py FILE [--out SUMMARY.json]", file=sys.stderr)
        return 2
    path = argv[1]
    try:
        summary = summarise(path)
    except Exception as e:  # ReadError, or the mcap reader's own (bad magic, CRC, ...)
        print(f"read_mcap.py: {path}: {e}", file=sys.stderr)
        return 1
    text = json.dumps(summary, indent=2, sort_keys=True) + "\n"
    if len(argv) == 4:
        with open(argv[3], "w") as out:
            out.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
