"""rosbags' rosbag2 writer with the two things a crash-safe recorder needs that rosbags'
public API does not offer, pinned to rosbags :data:`ROSBAGS_VERSION`.

rosbags keeps the MCAP chunk being filled in memory and writes it to the (buffered) file
only when it is full (1 MiB) or at ``close``. A recorder that can be SIGKILLed, or can
fill its disk, needs:

* :meth:`ChunkedWriter.flush_chunk`: close the pending chunk now and flush the file, so a
  kill loses at most the messages since (the recorder calls it every ``chunk_interval_s``;
  ``bag_info --recover`` reads back every complete chunk);
* :meth:`ChunkedWriter.rollback`: after an I/O error, cut the file back to the end of the
  last complete chunk and the counters back to what it held, so that ``close`` writes a
  consistent, readable bag of it.

Both need the storage plugin's state (its file object, chunk index, statistics), which
rosbags keeps to itself: they live in :class:`ChunkedMcapStorage`, a subclass of rosbags'
MCAP storage writer, plugged in through the writer's ``STORAGE_PLUGINS`` table. Nothing of
rosbags is patched: the subclasses add methods and one override (``close_chunk``: rosbags'
own, then a flush and a new rollback point). They are written against the internals of
rosbags :data:`ROSBAGS_VERSION` (requirements.txt pins it; ``test_bag_tools`` fails when the
installed version differs, so a new rosbags is read before it is used).
"""
from __future__ import annotations

import contextlib
import os
from collections import defaultdict
from dataclasses import dataclass
from io import BytesIO
from typing import ClassVar

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.storage_mcap import McapWriter, PendingChunk

#: the rosbags release whose MCAP storage writer the subclass below was written against
ROSBAGS_VERSION = '0.11.9'


@dataclass(frozen=True)
class Mark:
    """The end of the last complete chunk: file offset, chunks, per-channel counts and
    message time range (ns) then."""

    offset: int
    chunks: int
    counts: dict
    start: int
    end: int


class ChunkedMcapStorage(McapWriter):
    """rosbags' MCAP storage writer that flushes every closed chunk and keeps a rollback
    point (:attr:`mark`) at its end."""

    def __init__(self, path, compression):
        super().__init__(path, compression)
        self.mark = self._mark()

    def _mark(self) -> Mark:
        # the storage's counters already include the message whose write closed the chunk
        return Mark(self.bio.tell(), len(self.chunks), dict(self.channel_stats),
                    self.message_start_time, self.message_end_time)

    def close_chunk(self) -> None:
        """Close the pending chunk (rosbags: at 1 MiB and at close; here also on
        :meth:`ChunkedWriter.flush_chunk`), flush the file, move the rollback point."""
        super().close_chunk()
        self.bio.flush()
        self.mark = self._mark()

    def rollback(self) -> None:
        """Back to :attr:`mark`: the file truncated there (the unflushed buffer of a failed
        write is dropped, never written), the pending chunk and the counters since gone."""
        m, old = self.mark, self.bio
        fd = None
        with contextlib.suppress(Exception):
            fd = os.dup(old.fileno())
        with contextlib.suppress(Exception):
            os.close(old.fileno())       # closing the file object below cannot flush then
        with contextlib.suppress(Exception):
            old.close()
        if fd is None:
            raise OSError(f'{self.path}: lost the bag file handle')
        os.ftruncate(fd, m.offset)
        self.bio = os.fdopen(fd, 'r+b')
        self.bio.seek(m.offset)
        del self.chunks[m.chunks:]
        self.chunk = PendingChunk(2**63 - 1, 0, BytesIO(), defaultdict(list))
        self.channel_stats = {cid: m.counts.get(cid, 0) for cid in self.channel_stats}
        self.message_start_time, self.message_end_time = m.start, m.end


class ChunkedWriter(Writer):
    """A rosbag2 version 9 MCAP writer (rosbags' :class:`Writer`, its public API) on
    :class:`ChunkedMcapStorage`."""

    STORAGE_PLUGINS: ClassVar[dict] = {StoragePlugin.MCAP: ChunkedMcapStorage}

    def __init__(self, path):
        super().__init__(path, version=9, storage_plugin=StoragePlugin.MCAP)

    def flush_chunk(self) -> None:
        """Close the pending chunk now and flush it to the file."""
        self.storage.close_chunk()

    def rollback(self) -> None:
        """After an I/O error: the file and every counter back to the last complete
        chunk; ``close`` then writes the summary and metadata.yaml of what it held."""
        self.storage.rollback()
        m = self.storage.mark
        self.counts = {cid: m.counts.get(cid, 0) for cid in self.counts}
        self.min_timestamp, self.max_timestamp = m.start, m.end
