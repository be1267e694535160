"""A lean MCAP writer for the log's hot path (MCAP format version 0, https://mcap.dev/spec).

It writes the records the log uses, in the order and with the bytes of the `mcap` package's
`Writer` (1.6, defaults: chunked, every index, repeated schemas and channels, statistics,
summary offsets, summary CRC; the data-section CRC with `data_crc`, mcap's
`enable_data_crcs`), so that the same calls give the same
file (tests/test_mcap_writer.py compares them byte for byte); `mcap` stays the reader.

Data section: Header; Schema and Channel records go into the open chunk; a Message is
packed straight into the chunk's buffer (`Writer.fixed_messages`: one precompiled `struct`
for the record and its fixed-size CDR data); a chunk is closed when its uncompressed records
exceed `chunk_size`: Chunk (zstd, `zstandard.compress` as mcap calls it, CRC32 of the
uncompressed records) and one MessageIndex per channel in it, handed to the stream in one
write; Attachment and Metadata records go between chunks. Finish: the last chunk,
DataEnd, the summary (Schema, Channel, Statistics, ChunkIndex, AttachmentIndex,
MetadataIndex groups, then SummaryOffset records), Footer, magic.
The per-message bookkeeping (message indexes, statistics, chunk times) is one list entry
per message, summed up when its chunk is closed.
"""
from __future__ import annotations

import struct
import zlib

import zstandard

MAGIC = b"\x89MCAP0\r\n"
# record opcodes (spec: Records)
HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE, CHUNK, MESSAGE_INDEX, CHUNK_INDEX = range(1, 9)
ATTACHMENT, ATTACHMENT_INDEX, STATISTICS, METADATA, METADATA_INDEX = range(9, 14)
SUMMARY_OFFSET, DATA_END = 0x0E, 0x0F

OPENING = struct.Struct("<BQ")                # opcode, record length
MESSAGE_HEAD = "<BQHIQQ"                      # + channel id, sequence, log and publish time
MESSAGE_HEAD_SIZE = struct.calcsize(MESSAGE_HEAD)
U16, U32, U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")
CHANNEL_OFFSET = struct.Struct("<HQ")         # a ChunkIndex offset, a Statistics count
CHUNK_HEAD = struct.Struct("<QQQI")           # start, end, uncompressed size and CRC
STATISTICS_HEAD = struct.Struct("<QHIIIIQQ")
FOOTER_HEAD = struct.Struct("<BQQQ")


def text(value: str) -> bytes:
    """A length-prefixed UTF-8 string."""
    data = value.encode()
    return U32.pack(len(data)) + data


def string_map(items: dict) -> bytes:
    """A map<string, string>: its byte length, then key, value, key, value ..."""
    data = b"".join(text(key) + text(value) for key, value in items.items())
    return U32.pack(len(data)) + data


def record(opcode: int, body: bytes) -> bytes:
    return OPENING.pack(opcode, len(body)) + body


class Writer:
    """Writes an MCAP file to `stream` (needs write and tell); `compression` "zstd" or "";
    `data_crc`: the CRC of the data section in its DataEnd record (else 0, none)."""

    def __init__(self, stream, chunk_size: int = 1024 * 1024, compression: str = "zstd",
                 data_crc: bool = False):
        if compression not in ("zstd", ""):
            raise ValueError(f"compression: 'zstd' or '', got {compression!r}")
        self.stream = stream
        self.chunk_size = chunk_size
        self.compression = compression
        # the open chunk's records, uncompressed, and (channel id, log time, offset) of its
        # messages: emptied, never replaced (`fixed_messages` holds them)
        self.chunk, self.entries = bytearray(), []
        self.schemas, self.channels = [], []            # their records, for the summary
        self.chunk_indexes, self.attachment_indexes, self.metadata_indexes = [], [], []
        self.message_counts = {}      # channel id -> messages, in order of first message
        self.message_count = self.chunk_count = 0
        self.attachment_count = self.metadata_count = 0
        self.start_time = self.end_time = 0
        self.data_crc = 0 if data_crc else None    # of what the data section has so far

    def write(self, data: bytes) -> None:
        """Data-section bytes to the stream."""
        if self.data_crc is not None:
            self.data_crc = zlib.crc32(data, self.data_crc)
        self.stream.write(data)

    # ----- data section ----------------------------------------------------------------------
    def start(self, profile: str = "", library: str = "") -> None:
        self.write(MAGIC)
        self.write(record(HEADER, text(profile) + text(library)))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        schema_id = len(self.schemas) + 1
        self.schemas.append(record(SCHEMA, U16.pack(schema_id) + text(name) + text(encoding)
                                   + U32.pack(len(data)) + data))
        self.add_to_chunk(self.schemas[-1])
        return schema_id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: dict | None = None) -> int:
        channel_id = len(self.channels) + 1
        self.channels.append(record(CHANNEL, U16.pack(channel_id) + U16.pack(schema_id)
                                    + text(topic) + text(message_encoding)
                                    + string_map(metadata or {})))
        self.add_to_chunk(self.channels[-1])
        return channel_id

    def fixed_messages(self, channel_id: int, data_format: str, prefix: bytes = b""):
        """The fast path of a channel whose data is a fixed-size `struct` (the CDR of an
        FMI-variable message without strings): add(log_time, values) packs the Message
        record (publish time = log time, sequence 0) and its data, the constant `prefix`
        (the CDR encapsulation header) then `values` by `data_format` (little-endian, no
        byte-order character), in one call into the open chunk."""
        packer = struct.Struct(f"{MESSAGE_HEAD}{len(prefix)}s{data_format}")
        pack, length = packer.pack, packer.size - OPENING.size
        chunk, note, limit = self.chunk, self.entries.append, self.chunk_size

        def add(log_time: int, values) -> None:
            note((channel_id, log_time, len(chunk)))
            chunk.extend(pack(MESSAGE, length, channel_id, 0, log_time, log_time, prefix,
                              *values))
            if len(chunk) > limit:
                self.close_chunk()
        return add

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int,
                    sequence: int = 0) -> None:
        chunk = self.chunk
        self.entries.append((channel_id, log_time, len(chunk)))
        chunk += struct.pack(MESSAGE_HEAD, MESSAGE, MESSAGE_HEAD_SIZE - OPENING.size
                             + len(data), channel_id, sequence, log_time, publish_time)
        chunk += data
        if len(chunk) > self.chunk_size:
            self.close_chunk()

    def add_to_chunk(self, data: bytes) -> None:
        self.chunk += data
        if len(self.chunk) > self.chunk_size:
            self.close_chunk()

    def add_attachment(self, create_time: int, log_time: int, name: str, media_type: str,
                       data: bytes) -> None:
        offset = self.stream.tell()
        body = (U64.pack(log_time) + U64.pack(create_time) + text(name) + text(media_type)
                + U64.pack(len(data)) + data)
        body += U32.pack(zlib.crc32(body))
        self.write(record(ATTACHMENT, body))
        self.attachment_count += 1
        self.attachment_indexes.append(record(ATTACHMENT_INDEX, struct.pack(
            "<QQQQQ", offset, OPENING.size + len(body), log_time, create_time, len(data))
            + text(name) + text(media_type)))

    def add_metadata(self, name: str, data: dict) -> None:
        offset = self.stream.tell()
        metadata = record(METADATA, text(name) + string_map(data))
        self.write(metadata)
        self.metadata_count += 1
        self.metadata_indexes.append(record(METADATA_INDEX, U64.pack(offset)
                                            + U64.pack(len(metadata)) + text(name)))

    def close_chunk(self) -> None:
        """Write the open chunk and its message indexes (nothing if it has no message)."""
        entries = self.entries
        if not entries:
            return
        times = {}                    # channel id -> its (log time, offset) pairs
        for channel_id, log_time, offset in entries:
            pairs = times.get(channel_id)
            if pairs is None:
                pairs = times[channel_id] = []
            pairs += (log_time, offset)
        start = min(entry[1] for entry in entries)
        end = max(0, max(entry[1] for entry in entries))
        data = bytes(self.chunk)
        compressed = zstandard.compress(data) if self.compression == "zstd" else data
        chunk = record(CHUNK, CHUNK_HEAD.pack(start, end, len(data), zlib.crc32(data))
                       + text(self.compression) + U64.pack(len(compressed)) + compressed)
        chunk_offset = self.stream.tell()
        indexes, index_offsets = bytearray(), bytearray()
        for channel_id, pairs in times.items():
            index_offsets += CHANNEL_OFFSET.pack(channel_id,
                                                 chunk_offset + len(chunk) + len(indexes))
            indexes += record(MESSAGE_INDEX, U16.pack(channel_id) + U32.pack(8 * len(pairs))
                              + struct.pack(f"<{len(pairs)}Q", *pairs))
            self.message_counts[channel_id] = (self.message_counts.get(channel_id, 0)
                                               + len(pairs) // 2)
        self.write(chunk + indexes)
        self.chunk_indexes.append(record(CHUNK_INDEX, struct.pack(
            "<QQQQ", start, end, chunk_offset, len(chunk)) + U32.pack(len(index_offsets))
            + index_offsets + U64.pack(len(indexes)) + text(self.compression)
            + U64.pack(len(compressed)) + U64.pack(len(data))))
        self.start_time = start if self.message_count == 0 else min(start, self.start_time)
        self.end_time = max(end, self.end_time)
        self.message_count += len(entries)
        self.chunk_count += 1
        self.chunk.clear()
        entries.clear()

    # ----- summary ---------------------------------------------------------------------------
    def statistics(self) -> bytes:
        counts = b"".join(CHANNEL_OFFSET.pack(channel_id, count)
                          for channel_id, count in self.message_counts.items())
        return record(STATISTICS, STATISTICS_HEAD.pack(
            self.message_count, len(self.schemas), len(self.channels), self.attachment_count,
            self.metadata_count, self.chunk_count, self.start_time, self.end_time)
            + U32.pack(len(counts)) + counts)

    def finish(self) -> None:
        """Close the last chunk, write the summary and the footer (the stream stays open)."""
        self.close_chunk()
        self.write(record(DATA_END, U32.pack(self.data_crc or 0)))
        summary_start = self.stream.tell()
        summary, offsets = bytearray(), bytearray()
        for opcode, group in ((SCHEMA, self.schemas), (CHANNEL, self.channels),
                              (STATISTICS, [self.statistics()]),
                              (CHUNK_INDEX, self.chunk_indexes),
                              (ATTACHMENT_INDEX, self.attachment_indexes),
                              (METADATA_INDEX, self.metadata_indexes)):
            group_start = len(summary)
            summary += b"".join(group)
            offsets += record(SUMMARY_OFFSET, struct.pack(
                "<BQQ", opcode, summary_start + group_start, len(summary) - group_start))
        offsets_start = summary_start + len(summary)
        summary += offsets
        footer_head = FOOTER_HEAD.pack(FOOTER, 20, summary_start, offsets_start)
        self.stream.write(bytes(summary))
        self.stream.write(footer_head + U32.pack(zlib.crc32(footer_head, zlib.crc32(summary)))
                          + MAGIC)
