"""A mocart log read as a session, for every Python reader: the C++ io::SessionReader's rules (io/session_reader.hpp).

mocart-offline writes what it computed, after a LOG_SOURCE event (mocart.log_source_t) naming the input log it was
computed from, relative to the output's folder; `--with-inputs` copies the input in instead. `session_events(path)`
gives the log's events and, when it names an input, the input's too, merged in time order (LOG_SOURCE first, then
the input's events first on equal times: every channel as --with-inputs writes it), leaving out the input's
estimator channels when `replaced` is set (the output has its own). An input that is missing or has another size than when it was read raises SourceError.

    for ev in session_events(path): ev.channel, ev.timestamp, ev.data   (lcm.EventLog's events)

`events(path)` reads one log as mocart's C++ LogReader does: a log chunk (LOG_CHUNK, mocart.log_chunk_t: the
consecutive events mocart's writers pack into one, lcmtypes/README.md) is given as the events it holds, with their
own channels, timestamps, event numbers and bytes; one that does not unpack is counted in `stats` and skipped.

Needs the pinned `lcm` and `lz4` wheels and mocart's generated Python types (build/lcmtypes/gen) on PYTHONPATH.
"""
import heapq
import json
import os
import zlib

LOG_SOURCE = "LOG_SOURCE"
EVENT_HEADER_BYTES = 28  # an LCM log event's header: sync, event number, timestamp, channel and data lengths


class SourceError(Exception):
    """The log names an input that cannot be read or is not the one it was computed from."""


def estimator_channels(table=None):
    """The channel table's estimator outputs (role estimate): exact names, and the prefixes of patterns. The table is
    the build's mocart_channels.json beside the generated `mocart` package (as mocart-top reads it), or `table`."""
    import mocart
    path = table or os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(mocart.__file__))),
                                 "mocart_channels.json")
    with open(path) as f:
        rows = json.load(f)["channels"]
    exact = {r["name"] for r in rows if r["role"] == "estimate" and not r["pattern"]}
    prefixes = tuple(r["name"].split("<")[0] for r in rows if r["role"] == "estimate" and r["pattern"])
    return exact, prefixes


def log_source(path):
    """(input path resolved, the log_source_t) of the log's LOG_SOURCE, or (None, None) when it names no input."""
    import lcm
    import mocart
    log = lcm.EventLog(path, "r")
    try:
        first = log.read_next_event()
    finally:
        log.close()
    if first is None or first.channel != LOG_SOURCE:
        return None, None
    m = mocart.log_source_t.decode(first.data)
    src = m.path if os.path.isabs(m.path) else os.path.join(os.path.dirname(path), m.path)
    src = os.path.normpath(src)
    try:
        size = os.path.getsize(src)
    except OSError as e:
        raise SourceError("%s: LOG_SOURCE names its input log %r (%s), which cannot be read (%s): keep it where it "
                          "was, or run mocart-offline --with-inputs" % (path, m.path, src, e.strerror))
    if size != m.bytes:
        raise SourceError("%s: LOG_SOURCE names its input log %s of %d bytes, but it has %d now: not the log it was "
                          "computed from" % (path, src, m.bytes, size))
    return src, m


LOG_CHUNK = "LOG_CHUNK"
MAX_BODY_BYTES = 16 << 20  # chunk::kMaxBodyBytes: a larger body is damage


class Event:
    """One event of a log, as lcm.EventLog gives it (a chunk's too)."""
    __slots__ = ("eventnum", "timestamp", "channel", "data")

    def __init__(self, eventnum, timestamp, channel, data):
        self.eventnum, self.timestamp, self.channel, self.data = eventnum, timestamp, channel, data


class ChunkError(ValueError):
    """A log chunk that does not unpack."""


def _varints(b, i):
    """The unsigned LEB128 varint at b[i:], and where the next one starts."""
    v = shift = 0
    while True:
        if i >= len(b) or shift > 63:
            raise ChunkError("a log_chunk_t body that ends inside a number")
        c = b[i]
        i += 1
        v |= (c & 0x7F) << shift
        shift += 7
        if not c & 0x80:
            return v, i


def _signed(v):
    return (v >> 1) ^ -(v & 1)


def unpack_chunk(data):
    """The events a log_chunk_t message holds (lcmtypes/README.md, log chunks); ChunkError if it does not unpack."""
    import mocart
    try:
        m = mocart.log_chunk_t.decode(data)
    except Exception as e:
        raise ChunkError("not a log_chunk_t (%s)" % e)
    if zlib.crc32(bytes(m.data)) != (m.data_crc32 & 0xFFFFFFFF):
        raise ChunkError("a log_chunk_t that fails its CRC")
    if not (1 <= m.num_events <= m.body_bytes // 4 and m.body_bytes <= MAX_BODY_BYTES):  # as files/log_chunk.hpp
        raise ChunkError("a log_chunk_t with %d events in a body of %d bytes" % (m.num_events, m.body_bytes))
    if m.codec == mocart.log_chunk_t.CODEC_LZ4:
        import lz4.block
        try:
            body = lz4.block.decompress(bytes(m.data), uncompressed_size=m.body_bytes)
        except Exception as e:
            raise ChunkError("a log_chunk_t whose LZ4 block does not unpack to its body (%s)" % e)
    elif m.codec == mocart.log_chunk_t.CODEC_NONE:
        body = bytes(m.data)
    else:
        raise ChunkError("a log_chunk_t of unknown codec %d" % m.codec)
    if len(body) != m.body_bytes:
        raise ChunkError("a log_chunk_t whose body is not of its size")
    nch, i = _varints(body, 0)
    names = []
    for _ in range(nch):
        n, i = _varints(body, i)
        names.append(body[i:i + n].decode("utf-8", "replace"))
        i += n
    table, ts, num = [], m.utime, m.first_event - 1
    for _ in range(m.num_events):
        c, i = _varints(body, i)
        d, i = _varints(body, i)
        e, i = _varints(body, i)
        size, i = _varints(body, i)
        if c >= nch:
            raise ChunkError("a log_chunk_t body with a bad event table")
        ts += _signed(d)
        num += _signed(e) + 1
        table.append((c, ts, num, size))
    payload = [None] * len(table)
    for c in range(nch):
        mine = [k for k, t in enumerate(table) if t[0] == c]
        form = body[i]
        i += 1
        if form == 0:
            for k in mine:
                payload[k] = body[i:i + table[k][3]]
                i += table[k][3]
            continue
        n, size = len(mine), table[mine[0]][3]
        cols = body[i:i + n * size]
        i += n * size
        prev = 0
        for r, k in enumerate(mine):  # row r is column bytes r, r + n, ...: XORed with the row before it
            prev ^= int.from_bytes(cols[r::n], "big")
            payload[k] = prev.to_bytes(size, "big")
    if i != len(body):
        raise ChunkError("a log_chunk_t body with bytes after its last payload")
    return [Event(num, ts, names[c], payload[k]) for k, (c, ts, num, _) in enumerate(table)]


def events(path, stats=None):
    """The events of the log at path, each log chunk's as the events it holds. stats, a dict if given, counts
    "file_bytes" (the file's own events, a chunk as it is in the file: what was not junk), "chunks" and "bad_chunks"
    (skipped: their events are lost; "first_bad_chunk" says why and where)."""
    import lcm
    log = lcm.EventLog(path, "r")
    try:
        while True:
            ev = log.read_next_event()
            if ev is None:
                return
            if stats is not None:
                stats["file_bytes"] = stats.get("file_bytes", 0) + EVENT_HEADER_BYTES + len(ev.channel) + len(ev.data)
            if ev.channel != LOG_CHUNK:
                yield ev
                continue
            try:
                inner = unpack_chunk(ev.data)
            except ChunkError as e:
                if stats is not None:
                    stats["bad_chunks"] = stats.get("bad_chunks", 0) + 1
                    stats.setdefault("first_bad_chunk", "%s (event %d)" % (e, ev.eventnum))
                continue
            if stats is not None:
                stats["chunks"] = stats.get("chunks", 0) + 1
            yield from inner
    finally:
        log.close()


def session_events(path, table=None, stats=None):
    """The events of the log at path and of the input it names (if any), merged in time order. stats, a dict if
    given, is events()'s over both files (the input's replaced estimator channels, left out, are in its file_bytes)."""
    src, m = log_source(path)
    if src is None:
        yield from events(path, stats)
        return
    exact, prefixes = estimator_channels(table) if m.replaced else (set(), ())

    def inputs():
        for ev in events(src, stats):
            if ev.channel in exact or (prefixes and ev.channel.startswith(prefixes)):
                continue
            yield ev

    log = events(path, stats)
    yield next(log)  # LOG_SOURCE first
    # heapq.merge is stable: on equal keys the first iterable's (the input's) event comes first.
    yield from heapq.merge(inputs(), log, key=lambda ev: ev.timestamp)
