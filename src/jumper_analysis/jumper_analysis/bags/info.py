"""``bag_info BAG [--json]`` and ``bag_info --recover BAG``: what a bag holds, and a bag
rebuilt from what a killed recorder had written.

Summary (like ``ros2 bag info``): the bag is read once and validated
(:func:`bag_io.open_bag`); prints the file, size, chunks and compression, the message
count, the sim-time range and duration, and per topic its type, count and offered QoS.

Recovery: a recorder that is SIGKILLed (or loses power) leaves an MCAP without summary
and footer and no ``metadata.yaml``; the chunks it closed are intact (the recorder's
writer flushes every closed chunk, and closes one at least every ``chunk_interval_s``).
``--recover`` reads the file up to the end of its last complete chunk
(:func:`mcap_scan.scan`, ``strict=False``), writes those messages with their channels and
offered QoS into a new, complete MCAP + ``metadata.yaml`` in place, keeps the damaged file
as ``<name>.mcap.damaged`` (nothing is deleted), and prints one line saying what was
recovered and what was lost. No rclpy on this path.
"""
from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import yaml

from jumper_analysis.bags import mcap_scan
from jumper_analysis.bags import read as bag_io
from jumper_analysis.bags import write as bag_write
from jumper_analysis.bags.read import BagError
from jumper_description.console import quiet_pipe

DAMAGED_SUFFIX = '.damaged'


def summary(path) -> dict:
    """The summary of a validated bag as a JSON-able dict."""
    bag = bag_io.open_bag(path)
    topics = []
    for name in sorted(bag.topics):
        ti = bag.topics[name]
        spec = bag_io.from_rosbags_qos(ti.qos[0]) if ti.qos else None
        topics.append({'topic': name, 'type': ti.msgtype, 'count': bag.counts.get(name, 0),
                       'qos': None if spec is None else
                       ('transient_local' if spec.transient_local else 'volatile') + ', ' +
                       ('best_effort' if spec.best_effort else 'reliable')})
    return {'bag': str(bag.path), 'file': str(bag.file), 'size_bytes': bag.size,
            'chunks': bag.chunks, 'compression': ','.join(c or 'none' for c in bag.compression)
            or 'none', 'messages': sum(bag.counts.values()),
            'start_s': bag.start_ns * 1e-9, 'end_s': bag.end_ns * 1e-9,
            'duration_s': (bag.end_ns - bag.start_ns) * 1e-9, 'topics': topics}


def format_summary(info: dict) -> str:
    lines = [f'bag:         {info["bag"]}',
             f'file:        {Path(info["file"]).name} ({info["size_bytes"] / 1e6:.3f} MB, '
             f'{info["chunks"]} chunks, compression {info["compression"]})',
             f'messages:    {info["messages"]}',
             f'sim time:    {info["start_s"]:.6f} s .. {info["end_s"]:.6f} s '
             f'(duration {info["duration_s"]:.6f} s)',
             'topics:']
    width = max((len(t['topic']) for t in info['topics']), default=5)
    twidth = max((len(t['type']) for t in info['topics']), default=4)
    lines.extend(f'  {t["topic"]:{width}s}  {t["type"]:{twidth}s}  {t["count"]:9d}  '
                 f'{t["qos"] or "-"}' for t in info['topics'])
    return '\n'.join(lines)


# ----------------------------------------------------------------------------- recovery

def _mcap_of(path: Path) -> Path:
    path = bag_io.bag_dir(path)
    if not path.is_dir():
        raise BagError(f'{path}: no such bag directory')
    files = sorted(path.glob('*.mcap'))
    if len(files) != 1:
        raise BagError(f'{path}: {len(files)} .mcap files, one expected')
    return files[0]


def recover(path) -> dict:
    """Rebuild a bag from the complete chunks of its MCAP (see the module doc); returns
    {'bag', 'messages', 'counts', 'chunks', 'end_s', 'lost_bytes', 'damaged', 'line'}.
    A bag that opens as it is: BagError saying so (nothing is changed)."""
    mcap = _mcap_of(Path(path))
    bag = mcap.parent
    if (bag / 'metadata.yaml').is_file():
        try:
            bag_io.open_bag(bag)
        except BagError:
            pass
        else:
            raise BagError(f'{bag}: the bag is complete, nothing to recover')
    if mcap.stat().st_size <= len(mcap_scan.MAGIC):
        raise BagError(f'{mcap}: cannot recover: no complete chunk (nothing was written)')
    try:
        scan = mcap_scan.scan(mcap, keep=None, strict=False)
    except (mcap_scan.ScanError, OSError) as exc:
        raise BagError(f'{mcap}: cannot recover: {exc}') from None
    if not scan.channels:
        raise BagError(f'{mcap}: cannot recover: no complete chunk (nothing was written)')
    tmp_root = bag.parent / f'.recover-{bag.name}'
    if tmp_root.exists():
        shutil.rmtree(tmp_root)
    new = tmp_root / bag.name
    w = bag_write.BagWriter(new, ballast=False,         # compressed as it was recorded
                         compression='zstd' if 'zstd' in scan.compression else 'none')
    conns = {}
    for ch in scan.channels.values():
        qos = bag_io.qos_list(yaml.safe_load(ch.metadata.get('offered_qos_profiles', '')
                                             or '[]') or [])
        conns[ch.topic] = w.add(ch.topic, ch.msgtype, qos)
    for t, topic, raw in bag_io.time_ordered(scan.kept, conns):
        w.write(conns[topic], t, raw)
    counts = w.close()
    damaged = mcap.with_name(mcap.name + DAMAGED_SUFFIX)
    mcap.rename(damaged)
    written = new / f'{bag.name}.mcap'            # the name metadata.yaml gives it
    written.rename(bag / written.name)
    (new / 'metadata.yaml').replace(bag / 'metadata.yaml')
    shutil.rmtree(tmp_root)
    lost = scan.size - scan.good_end
    n = sum(counts.values())
    end_s = (scan.end_ns or 0) * 1e-9
    line = (f'recovered {n} messages of {len(counts)} topics from {scan.chunks} complete '
            f'chunks (sim time up to {end_s:.6f} s); lost: the {lost} bytes after the last '
            f'complete chunk ({scan.stopped or "no summary"}) and the messages the '
            f'recorder still held in its unfinished chunk (never written: their number is '
            f'unknown, at most its chunk_interval_s); original kept as {damaged.name}')
    return {'bag': str(bag), 'messages': n, 'counts': counts, 'chunks': scan.chunks,
            'end_s': end_s, 'lost_bytes': lost, 'damaged': str(damaged), 'line': line}


# --------------------------------------------------------------------------------- CLI

@quiet_pipe
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog='bag_info', description='Summary of a rosbag2 MCAP bag (topics, types, counts, '
        'sim-time range, duration, size), validated in one read; --recover rebuilds a bag '
        'whose recorder was killed from its complete MCAP chunks.')
    ap.add_argument('bag', help='bag directory (or its .mcap file)')
    ap.add_argument('--json', action='store_true', help='print one JSON object')
    ap.add_argument('--recover', action='store_true',
                    help='rebuild metadata.yaml and the MCAP summary from the complete chunks '
                         '(the damaged file is kept as <name>.mcap.damaged)')
    args = ap.parse_args(argv)
    try:
        if args.recover:
            out = recover(args.bag)
            print(json.dumps(out, indent=2, sort_keys=True) if args.json
                  else f'bag_info: {out["line"]}')
            return 0
        info = summary(args.bag)
    except (BagError, OSError) as exc:
        return bag_io.refused('bag_info', exc, args.bag)
    print(json.dumps(info, indent=2, sort_keys=True) if args.json else format_summary(info))
    return 0


if __name__ == '__main__':
    sys.exit(main())
