"""One sequential pass over a bag's MCAP file (no rclpy, no rosbags Reader).

:func:`scan` reads the file once (into memory) and walks every record: the header, each
chunk (decompressed, its CRC checked where the writer stored one) with the schemas,
channels and messages inside it, the message-index records after it, the summary section
and the footer. It is written from the MCAP specification (https://mcap.dev/spec), not from
rosbags' reader, so it is a second implementation beside the rosbags writer. Checked on the
way: record structure and lengths, each chunk's message indexes against the messages it
holds, every message's CDR encapsulation header, schema texts as UTF-8, and the summary's
statistics and chunk indexes against what the data section held.

``strict=False`` (recovery) stops at the first record that is incomplete or broken instead
of raising, and reports where the last complete chunk ended (:attr:`Scan.good_end`).
"""
from __future__ import annotations

import struct
import sys
import zlib
from dataclasses import dataclass, field
from pathlib import Path

MAGIC = b'\x89MCAP0\r\n'
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 1, 2, 3, 4, 5, 6
OP_MESSAGE_INDEX, OP_CHUNK_INDEX, OP_STATISTICS, OP_DATA_END = 7, 8, 11, 15
_REC = struct.Struct('<BQ')
_MSG = struct.Struct('<HIQQ')
_CHUNK = struct.Struct('<QQQI')
_U16, _U32, _U64 = struct.Struct('<H'), struct.Struct('<I'), struct.Struct('<Q')
_STATS = struct.Struct('<QHIIIIQQ')
CDR_HEADERS = (b'\x00\x01', b'\x00\x00')     # little / big endian plain CDR


class ScanError(Exception):
    """A structural problem; str() is one line (the caller names the file)."""


@dataclass
class Channel:
    id: int
    topic: str
    msgtype: str
    metadata: dict


@dataclass
class Scan:
    """What one pass found. ``kept``: topic -> [(log time ns, raw CDR bytes)]."""
    channels: dict = field(default_factory=dict)      # id -> Channel
    counts: dict = field(default_factory=dict)        # topic -> messages
    kept: dict = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int | None = None
    chunks: int = 0
    compression: set = field(default_factory=set)
    complete: bool = False            # summary and footer read
    statistics: dict | None = None    # topic -> count of the summary's Statistics record
    good_end: int = 0                 # file offset after the last complete chunk (+ indexes)
    size: int = 0
    stopped: str | None = None        # strict=False: why the pass stopped early

    def times(self, topic):
        return [t for t, _ in self.kept.get(topic, ())]


def _str(buf, off):
    n = _U32.unpack_from(buf, off)[0]
    end = off + 4 + n
    if end > len(buf):
        raise ScanError('string runs past its record')
    return bytes(buf[off + 4:end]).decode('utf-8'), end


def _map(buf, off):
    n = _U32.unpack_from(buf, off)[0]
    off += 4
    end, out = off + n, {}
    while off < end:
        k, off = _str(buf, off)
        v, off = _str(buf, off)
        out[k] = v
    return out, end


class _Walker:
    def __init__(self, keep, progress):
        self.s = Scan()
        self.keep = keep            # None: every topic
        self.progress = progress
        self.schemas = {}
        self.by_channel = {}          # channel id -> per-chunk message count

    def schema(self, rec):
        sid = _U16.unpack_from(rec, 0)[0]
        name, off = _str(rec, 2)
        _enc, off = _str(rec, off)
        n = _U32.unpack_from(rec, off)[0]
        bytes(rec[off + 4:off + 4 + n]).decode('utf-8')      # garbled text fails here
        self.schemas[sid] = name

    def channel(self, rec):
        cid, sid = struct.unpack_from('<HH', rec, 0)
        topic, off = _str(rec, 4)
        _enc, off = _str(rec, off)
        meta, _ = _map(rec, off)
        if sid not in self.schemas:
            raise ScanError(f'channel {topic} names unknown schema {sid}')
        old = self.s.channels.get(cid)
        ch = Channel(cid, topic, self.schemas[sid], meta)
        if old is not None and (old.topic, old.msgtype) != (ch.topic, ch.msgtype):
            raise ScanError(f'channel {cid} redefined ({old.topic} -> {topic})')
        self.s.channels[cid] = ch
        self.s.counts.setdefault(topic, 0)

    def message(self, rec, per_chunk):
        """A message record outside any chunk (unchunked files)."""
        raw = bytes(rec)
        self._messages(b'\x05' + _U64.pack(len(raw)) + raw, per_chunk)

    def _messages(self, raw: bytes, per_chunk):
        """Every record of a chunk's content: messages counted (the hot loop: plain
        bytes, no per-message objects), schemas and channels registered."""
        s, chans, keep = self.s, self.s.channels, self.keep
        kept_ids = {cid for cid, ch in chans.items() if keep is None or ch.topic in keep}
        rec_u, msg_u = _REC.unpack_from, _MSG.unpack_from
        t_min, t_max = s.start_ns, s.end_ns
        off, end = 0, len(raw)
        while off < end:
            if off + 9 > end:
                raise ScanError(f'record header cut at byte {off} of a chunk')
            op, n = rec_u(raw, off)
            stop = off + 9 + n
            if stop > end:
                raise ScanError(f'record 0x{op:02x} runs past its chunk')
            if op == OP_MESSAGE:
                cid, _seq, t, _pub = msg_u(raw, off + 9)
                if cid not in chans:
                    raise ScanError(f'message on unknown channel {cid}')
                if raw[off + 31:off + 33] not in CDR_HEADERS:
                    raise ScanError(f'{chans[cid].topic}: message at {t} ns is not CDR')
                per_chunk[cid] = per_chunk.get(cid, 0) + 1
                if t_min is None or t < t_min:
                    t_min = t
                if t_max is None or t > t_max:
                    t_max = t
                if cid in kept_ids:
                    s.kept.setdefault(chans[cid].topic, []).append((t, raw[off + 31:stop]))
            elif op == OP_SCHEMA:
                self.schema(memoryview(raw)[off + 9:stop])
            elif op == OP_CHANNEL:
                self.channel(memoryview(raw)[off + 9:stop])
                kept_ids = {c for c, ch in chans.items()
                            if keep is None or ch.topic in keep}
            off = stop
        s.start_ns, s.end_ns = t_min, t_max
        for cid, c in per_chunk.items():
            s.counts[chans[cid].topic] += c

    def records(self, buf, start, end, inner):
        """(opcode, content memoryview, record end) of the records in buf[start:end]."""
        off = start
        while off < end:
            if off + 9 > end:
                raise ScanError(f'record header cut at byte {off}')
            op, n = _REC.unpack_from(buf, off)
            stop = off + 9 + n
            if stop > end:
                raise ScanError(f'record 0x{op:02x} at byte {off} runs past '
                                f'{"its chunk" if inner else "the end of the file"}')
            yield op, buf[off + 9:stop], stop
            off = stop

    def chunk(self, rec):
        _t0, _t1, usize, crc = _CHUNK.unpack_from(rec, 0)
        comp, off = _str(rec, _CHUNK.size)
        n = _U64.unpack_from(rec, off)[0]
        if off + 8 + n > len(rec):
            raise ScanError('chunk data runs past its record')
        raw = _decompress(bytes(rec[off + 8:off + 8 + n]), comp, usize, crc,
                          self.s.chunks + 1)
        self.s.compression.add(comp)
        per_chunk = {}
        self._messages(raw, per_chunk)
        return per_chunk


def _decompress(data: bytes, compression: str, size: int, crc: int, k: int) -> bytes:
    """A chunk's records ('' / 'zstd' / 'lz4', the compressions MCAP writers use), its
    size and, where the writer stored one (crc != 0), its CRC-32 checked. Not rosbags'
    own helper: importing rosbags.rosbag2 costs more than the whole scan of a demo bag."""
    try:
        if compression == '':
            raw = data
        elif compression == 'zstd':
            if sys.version_info >= (3, 14):
                from compression import zstd
            else:
                from backports import zstd
            raw = zstd.decompress(data)
        elif compression == 'lz4':
            from lz4.frame import decompress
            raw = decompress(data)
        else:
            raise ScanError(f'chunk {k}: unsupported compression {compression!r}')
    except ScanError:
        raise
    except Exception as exc:  # noqa: BLE001 (any decompression failure = bad chunk)
        raise ScanError(f'chunk {k}: cannot decompress: {exc}') from None
    if len(raw) != size:
        raise ScanError(f'chunk {k}: {len(raw)} bytes, its header says {size}')
    if crc and zlib.crc32(raw) != crc:
        raise ScanError(f'chunk {k}: CRC mismatch')
    return raw


def scan(path, keep=(), *, strict=True, progress=None) -> Scan:
    """One pass over the MCAP file ``path``; the raw messages of the topics in ``keep``
    (None: all) are collected. ``progress(done_bytes, total_bytes)`` is called per chunk."""
    path = Path(path)
    w = _Walker(None if keep is None else set(keep), progress)
    s = w.s
    with open(path, 'rb') as fh:
        data = fh.read()            # the one read of the file
    size = s.size = len(data)
    if size < len(MAGIC):
        raise ScanError('shorter than the MCAP magic')
    _walk(w, memoryview(data), size, strict)
    return s


def _walk(w, buf, size, strict):  # noqa: PLR0912  (one branch per MCAP record opcode)
    s = w.s
    if bytes(buf[:8]) != MAGIC:
        raise ScanError('no MCAP magic at the start')
    s.good_end = 8
    pending, in_summary, stats_rec, chunk_indexes = None, False, None, 0
    try:
        for op, rec, stop in w.records(buf, 8, size - 8 if size >= 16 else size, False):
            if op == OP_CHUNK:
                if in_summary:
                    raise ScanError('chunk after the data section')
                pending = w.chunk(rec)
                s.chunks += 1
                s.good_end = stop
                if w.progress:
                    w.progress(stop, size)
            elif op == OP_MESSAGE_INDEX:
                cid = _U16.unpack_from(rec, 0)[0]
                n = _U32.unpack_from(rec, 2)[0] // 16
                held = 0 if pending is None else pending.get(cid, 0)
                if held != n:
                    raise ScanError(f'message index of channel {cid} lists {n} messages, '
                                    f'its chunk holds {held}')
                s.good_end = stop
            elif op == OP_SCHEMA:
                w.schema(rec)
            elif op == OP_CHANNEL:
                w.channel(rec)
            elif op == OP_MESSAGE:
                w.message(rec, {})
                s.good_end = stop
            elif op == OP_DATA_END:
                in_summary = True
            elif op == OP_CHUNK_INDEX:
                chunk_indexes += 1
            elif op == OP_STATISTICS:
                stats_rec = bytes(rec)
            elif op == OP_FOOTER:
                if stop != size - 8 or bytes(buf[size - 8:size]) != MAGIC:
                    raise ScanError('footer is not followed by the closing magic')
                s.complete = True
    except (ScanError, struct.error, UnicodeDecodeError) as exc:
        if strict:
            raise ScanError(str(exc) if isinstance(exc, ScanError)
                            else f'garbled record: {exc}') from None
        s.stopped = str(exc)
        return
    if not s.complete:
        if strict:
            raise ScanError('no footer: the file was not closed (truncated?)')
        s.stopped = 'no summary or footer (the writer did not close the file)'
        return
    if stats_rec is not None:
        _check_statistics(s, stats_rec)
    if chunk_indexes and chunk_indexes != s.chunks:     # (chunk indexes are optional)
        raise ScanError(f'summary indexes {chunk_indexes} chunks, the file holds {s.chunks}')


def _check_statistics(s: Scan, rec: bytes):
    total, _ns, _nc, _na, _nm, nchunks, _t0, _t1 = _STATS.unpack_from(rec, 0)
    counts, off = {}, _STATS.size
    n = _U32.unpack_from(rec, off)[0]
    off += 4
    for _ in range(n // 10):
        cid, c = struct.unpack_from('<HQ', rec, off)
        off += 10
        ch = s.channels.get(cid)
        if ch is None:
            raise ScanError(f'summary statistics name unknown channel {cid}')
        counts[ch.topic] = counts.get(ch.topic, 0) + c
    s.statistics = counts
    found = sum(s.counts.values())
    if total != found or nchunks != s.chunks or any(
            counts.get(t, 0) != c for t, c in s.counts.items()):
        raise ScanError(f'summary statistics ({total} messages, {nchunks} chunks) disagree '
                        f'with the data ({found} messages, {s.chunks} chunks)')
