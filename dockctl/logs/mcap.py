"""A writer of whole MCAP files (https://mcap.dev/spec), built for logs known in full when
they are written: every message of a channel is handed over at once, fixed-size messages as
one numpy array, and the file is assembled record by record in bulk.

The `mcap` package's Writer spends about 5 microseconds of Python on each message (records,
indexes, statistics); a case's log has some 16,000. Here a channel's message records are one
numpy structured array (fixed-size payloads) or one join (JSON), the records of all channels
are put in time order with one argsort, and the chunks, message indexes, statistics and the
summary section follow from arrays. The output is standard MCAP: chunked, zstd-compressed,
every CRC set, every index written; the official reader checks it in the tests.
"""

from __future__ import annotations

import operator
import struct
import zlib
from dataclasses import dataclass, field
from typing import BinaryIO

import lz4.frame
import numpy as np
import zstandard

MAGIC = b"\x89MCAP0\r\n"
CHUNK_BYTES = 1 << 20  # uncompressed records per chunk, as the mcap package's default
ZSTD_LEVEL = 1  # twice as fast as 3, the logs a few percent larger
OP = {
    "header": 0x01,
    "footer": 0x02,
    "schema": 0x03,
    "channel": 0x04,
    "message": 0x05,
    "chunk": 0x06,
    "message_index": 0x07,
    "chunk_index": 0x08,
    "attachment": 0x09,
    "attachment_index": 0x0A,
    "statistics": 0x0B,
    "metadata": 0x0C,
    "metadata_index": 0x0D,
    "summary_offset": 0x0E,
    "data_end": 0x0F,
}
_MESSAGE_HEAD = 2 + 4 + 8 + 8  # channel id, sequence, log time, publish time


def _str(s: str) -> bytes:
    b = s.encode("utf-8")
    return struct.pack("<I", len(b)) + b


def _map(d: dict[str, str]) -> bytes:
    body = b"".join(_str(k) + _str(v) for k, v in d.items())
    return struct.pack("<I", len(body)) + body


def _record(op: str, body: bytes) -> bytes:
    return struct.pack("<BQ", OP[op], len(body)) + body


@dataclass
class _Channel:
    id: int
    schema_id: int
    topic: str
    encoding: str
    metadata: dict[str, str] = field(default_factory=dict)
    records: list[bytes] = field(default_factory=list)  # message records, in time order
    times: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    sizes: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))


class McapFile:
    """Schemas, channels with all their messages, metadata and attachments; bytes() is the
    file."""

    def __init__(self, profile: str = "", library: str = ""):
        self.profile, self.library = profile, library
        self.schemas: list[bytes] = []
        self.channels: list[_Channel] = []
        self.metadata: list[tuple[str, dict[str, str]]] = []
        self.attachments: list[tuple[int, int, str, str, bytes]] = []

    def schema(self, name: str, encoding: str, data: bytes) -> int:
        sid = len(self.schemas) + 1  # 0 means "no schema"
        body = struct.pack("<H", sid) + _str(name) + _str(encoding)
        self.schemas.append(_record("schema", body + struct.pack("<I", len(data)) + data))
        return sid

    def channel(
        self, topic: str, message_encoding: str, schema_id: int, metadata: dict | None = None
    ) -> int:
        c = _Channel(len(self.channels), schema_id, topic, message_encoding, metadata or {})
        self.channels.append(c)
        return c.id

    def fixed_messages(self, channel_id: int, log_times: np.ndarray, payloads: np.ndarray) -> None:
        """Messages of one size: payloads is (N, size) uint8 (or a structured array)."""
        size = payloads.dtype.itemsize * (1 if payloads.ndim == 1 else payloads.shape[1])
        payloads = np.ascontiguousarray(payloads).view(np.uint8).reshape(len(log_times), size)
        rec = np.dtype(
            [
                ("op", "u1"),
                ("len", "<u8"),
                ("ch", "<u2"),
                ("seq", "<u4"),
                ("log", "<u8"),
                ("pub", "<u8"),
                ("data", "u1", (size,)),
            ]
        )
        a = np.zeros(len(log_times), rec)
        a["op"], a["len"], a["ch"] = OP["message"], _MESSAGE_HEAD + size, channel_id
        a["seq"] = np.arange(len(log_times))
        a["log"] = a["pub"] = log_times
        a["data"] = payloads
        raw = a.tobytes()
        step = rec.itemsize
        records = [raw[k : k + step] for k in range(0, len(raw), step)]
        self._add(channel_id, log_times, records, np.full(len(records), step))

    def messages(self, channel_id: int, log_times: np.ndarray, payloads: list[bytes]) -> None:
        """Messages of any size, one bytes object each."""
        head = struct.Struct("<BQHIQQ")
        op = OP["message"]
        records = [
            head.pack(op, _MESSAGE_HEAD + len(p), channel_id, k, t, t) + p
            for k, (t, p) in enumerate(zip(log_times.tolist(), payloads, strict=True))
        ]
        sizes = np.fromiter(map(len, records), np.int64, len(records))
        self._add(channel_id, log_times, records, sizes)

    def _add(self, channel_id: int, times, records: list[bytes], sizes: np.ndarray) -> None:
        ch = self.channels[channel_id]
        ch.records = ch.records + records
        ch.times = np.concatenate([ch.times, times])
        ch.sizes = np.concatenate([ch.sizes, sizes])

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self.metadata.append((name, data))

    def add_attachment(self, name: str, media_type: str, data: bytes, log_time: int = 0) -> None:
        self.attachments.append((log_time, log_time, name, media_type, data))

    # --- assembly ----------------------------------------------------------------------------

    def bytes(self) -> bytes:
        out = bytearray(MAGIC)
        out += _record("header", _str(self.profile) + _str(self.library))
        for s in self.schemas:
            out += s
        channel_records = [self._channel_record(c) for c in self.channels]
        for c in channel_records:
            out += c
        chunk_indexes, counts, first, last = self._chunks(out)
        attachment_indexes = [self._attachment(out, *a) for a in self.attachments]
        metadata_indexes = []
        for name, data in self.metadata:
            offset = len(out)
            out += _record("metadata", _str(name) + _map(data))
            body = struct.pack("<QQ", offset, len(out) - offset) + _str(name)
            metadata_indexes.append(_record("metadata_index", body))
        out += _record("data_end", struct.pack("<I", zlib.crc32(out)))
        summary_start = len(out)
        stats = struct.pack(
            "<QHIIIIQQ",
            sum(counts.values()),
            len(self.schemas),
            len(self.channels),
            len(self.attachments),
            len(self.metadata),
            len(chunk_indexes),
            first,
            last,
        )
        pairs = b"".join(struct.pack("<HQ", k, v) for k, v in counts.items())
        groups = [
            ("schema", self.schemas),
            ("channel", channel_records),
            ("statistics", [_record("statistics", stats + struct.pack("<I", len(pairs)) + pairs)]),
            ("chunk_index", chunk_indexes),
            ("attachment_index", attachment_indexes),
            ("metadata_index", metadata_indexes),
        ]
        offsets = []
        for op, records in groups:
            if records:
                start = len(out)
                out += b"".join(records)
                offsets.append(struct.pack("<BQQ", OP[op], start, len(out) - start))
        summary_offset_start = len(out)
        for o in offsets:
            out += _record("summary_offset", o)
        footer_head = struct.pack("<BQQQ", OP["footer"], 20, summary_start, summary_offset_start)
        crc = zlib.crc32(memoryview(out)[summary_start:])
        crc = zlib.crc32(footer_head, crc)
        out += footer_head + struct.pack("<I", crc) + MAGIC
        return bytes(out)

    def _channel_record(self, c: _Channel) -> bytes:
        body = struct.pack("<HH", c.id, c.schema_id) + _str(c.topic) + _str(c.encoding)
        return _record("channel", body + _map(c.metadata))

    def _chunks(self, out: bytearray) -> tuple[list[bytes], dict[int, int], int, int]:
        """Every message, in time order (ties in channel order), in chunks of about
        CHUNK_BYTES, each followed by its message indexes; the chunk indexes, the message
        count per channel and the first and last log time."""
        records = [r for c in self.channels for r in c.records]
        if not records:
            return [], {c.id: 0 for c in self.channels}, 0, 0
        times = np.concatenate([c.times for c in self.channels]).astype(np.int64)
        channel = np.concatenate([np.full(len(c.records), c.id) for c in self.channels])
        order = np.lexsort((np.arange(len(times)), times))
        sizes = np.concatenate([c.sizes for c in self.channels])[order]
        ends = np.cumsum(sizes)
        chunk_of = (ends - 1) // CHUNK_BYTES
        compressor = zstandard.ZstdCompressor(level=ZSTD_LEVEL)
        indexes = []
        for k in np.unique(chunk_of):
            sel = order[chunk_of == k]
            picked = operator.itemgetter(*sel.tolist())(records)
            body = b"".join(picked) if isinstance(picked, tuple) else picked
            offsets = np.concatenate([[0], np.cumsum(sizes[chunk_of == k])[:-1]])
            t, ch = times[sel], channel[sel]
            packed = compressor.compress(body)
            chunk_start = len(out)
            head = struct.pack(
                "<QQQI", int(t.min()), int(t.max()), len(body), zlib.crc32(body)
            ) + _str("zstd")
            out += _record("chunk", head + struct.pack("<Q", len(packed)) + packed)
            chunk_length = len(out) - chunk_start
            index_offsets = {}
            index_start = len(out)
            for c in np.unique(ch):
                mine = ch == c
                pairs = np.empty((int(mine.sum()), 2), "<u8")
                pairs[:, 0], pairs[:, 1] = t[mine], offsets[mine]
                index_offsets[int(c)] = len(out)
                body_i = struct.pack("<HI", int(c), pairs.nbytes) + pairs.tobytes()
                out += _record("message_index", body_i)
            offsets_map = b"".join(struct.pack("<HQ", c, o) for c, o in index_offsets.items())
            indexes.append(
                _record(
                    "chunk_index",
                    struct.pack("<QQQQ", int(t.min()), int(t.max()), chunk_start, chunk_length)
                    + struct.pack("<I", len(offsets_map))
                    + offsets_map
                    + struct.pack("<Q", len(out) - index_start)
                    + _str("zstd")
                    + struct.pack("<QQ", len(packed), len(body)),
                )
            )
        counts = {c.id: len(c.records) for c in self.channels}
        return indexes, counts, int(times.min()), int(times.max())

    def _attachment(self, out: bytearray, log_time, create_time, name, media_type, data) -> bytes:
        offset = len(out)
        body = struct.pack("<QQ", log_time, create_time) + _str(name) + _str(media_type)
        body += struct.pack("<Q", len(data)) + data
        out += _record("attachment", body + struct.pack("<I", zlib.crc32(body)))
        idx = struct.pack("<QQQQQ", offset, len(out) - offset, log_time, create_time, len(data))
        return _record("attachment_index", idx + _str(name) + _str(media_type))


# --- checking ---------------------------------------------------------------------------------

MAX_CHUNK_INFLATED = 64 << 20  # a chunk that inflates to more is refused (ours: CHUNK_BYTES)
MAX_INFLATED = 2 << 30  # all chunks together
_FOOTER = 1 + 8 + 20  # opcode, length, summary start, summary offset start, summary CRC


def verify(f: BinaryIO) -> None:
    """Check an MCAP file before it is decoded: both magics, every record inside the file,
    the data section's and the summary's CRCs, and the size every chunk declares it inflates
    to (and its zstd frame's), within bounds. ValueError says what is wrong; the chunks' own
    CRCs are checked as they are read (mcap's validate_crcs)."""
    size = f.seek(0, 2)
    if size < 2 * len(MAGIC) + _FOOTER:
        raise ValueError("too short for an MCAP file")
    f.seek(size - len(MAGIC) - _FOOTER)
    footer = f.read(_FOOTER + len(MAGIC))
    op, length, summary_start, _, summary_crc = struct.unpack("<BQQQI", footer[:_FOOTER])
    if footer[_FOOTER:] != MAGIC or op != OP["footer"] or length != 20:
        raise ValueError("no MCAP footer at its end (a file cut short?)")
    f.seek(0)
    if f.read(len(MAGIC)) != MAGIC:
        raise ValueError("no MCAP magic at its start")
    crc = zlib.crc32(MAGIC)
    pos, inflated = len(MAGIC), 0
    while True:
        head = f.read(9)
        if len(head) < 9:
            raise ValueError(f"no data end record (records run past the end at byte {pos})")
        op, length = struct.unpack("<BQ", head)
        if pos + 9 + length > size - _FOOTER - len(MAGIC):
            raise ValueError(f"record at byte {pos} runs past the end of the file")
        if op == OP["data_end"]:
            (stored,) = struct.unpack("<I", f.read(4))
            if stored and stored != crc:
                raise ValueError("data section CRC mismatch (the file is damaged)")
            break
        crc = zlib.crc32(head, crc)
        if op == OP["chunk"]:
            crc, declared = _read_chunk(f, length, crc, pos)
            inflated += declared
            if inflated > MAX_INFLATED:
                raise ValueError(f"chunks up to byte {pos} would inflate to {inflated:,} bytes")
        else:
            crc = _read_through(f, length, crc)
        pos += 9 + length
    if summary_crc and summary_start < size:
        f.seek(summary_start)
        body = f.read(size - len(MAGIC) - 4 - summary_start)
        if zlib.crc32(body) != summary_crc:
            raise ValueError("summary CRC mismatch (the file is damaged)")


def _read_chunk(f: BinaryIO, length: int, crc: int, pos: int) -> tuple[int, int]:
    """A chunk record's body read through the running CRC; the size it declares it inflates
    to, within bounds and checked against its compressed data's own: a zstd frame's content
    size, or an lz4 frame inflated at most one byte past it."""
    head = f.read(min(length, 32))  # start, end, uncompressed size and CRC, compression's length
    if len(head) < 32:
        raise ValueError(f"chunk at byte {pos} too short")
    declared = struct.unpack("<Q", head[16:24])[0]
    (n,) = struct.unpack("<I", head[28:32])
    if declared > MAX_CHUNK_INFLATED:
        raise ValueError(f"chunk at byte {pos} would inflate to {declared:,} bytes")
    if 32 + n + 8 > length:
        raise ValueError(f"chunk at byte {pos} has a compression name past its end")
    name = f.read(n + 8)
    crc = zlib.crc32(name, zlib.crc32(head, crc))
    compression, rest = name[:n], length - 32 - n - 8
    if compression == b"lz4":
        data = f.read(rest)
        if len(data) < rest:
            raise ValueError("file cut short")
        out = lz4.frame.LZ4FrameDecompressor().decompress(data, max_length=declared + 1)
        if len(out) > declared:
            raise ValueError(f"a chunk's lz4 frame holds more than {declared:,} bytes")
        return zlib.crc32(data, crc), declared
    if compression == b"zstd" and rest >= 18:
        start = f.read(18)
        frame = zstandard.frame_content_size(start)
        if frame > declared:
            raise ValueError(f"a chunk's zstd frame holds {frame:,} bytes, not {declared:,}")
        crc, rest = zlib.crc32(start, crc), rest - 18
    return _read_through(f, rest, crc), declared


def _read_through(f: BinaryIO, length: int, crc: int) -> int:
    """The running CRC over the next length bytes of f."""
    while length > 0:
        block = f.read(min(length, 1 << 20))
        if not block:
            raise ValueError("file cut short")
        crc = zlib.crc32(block, crc)
        length -= len(block)
    return crc
