"""A mocart log read as a session, for every Python reader: the C++ io::SessionReader's rules (io/session_reader.hpp).

mocart-offline writes what it computed, after a LOG_SOURCE event (mocart.log_source_t) naming the input log it was
computed from, relative to the output's folder; `--with-inputs` copies the input in instead. `session_events(path)`
gives the log's events and, when it names an input, the input's too, merged in time order (LOG_SOURCE first, then
the input's events first on equal times: every channel as --with-inputs writes it), leaving out the input's
estimator channels when `replaced` is set (the output has its own). An input that is missing or has another size than when it was read raises SourceError.

    for ev in session_events(path): ev.channel, ev.timestamp, ev.data   (lcm.EventLog's events)

Needs the pinned `lcm` wheel and mocart's generated Python types (build/lcmtypes/gen) on PYTHONPATH.
"""
import heapq
import json
import os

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


def _events(log):
    """The log's events from where it is (iterating an lcm.EventLog seeks back to its start each time)."""
    while True:
        ev = log.read_next_event()
        if ev is None:
            log.close()
            return
        yield ev


def session_events(path, table=None, left_out=None):
    """The events of the log at path and of the input it names (if any), merged in time order. left_out, a dict if
    given, gets the input's events left out (replaced estimator channels): "events" and "bytes" (as in the file)."""
    import lcm
    src, m = log_source(path)
    if src is None:
        yield from lcm.EventLog(path, "r")
        return
    exact, prefixes = estimator_channels(table) if m.replaced else (set(), ())

    def inputs():
        for ev in _events(lcm.EventLog(src, "r")):
            if ev.channel in exact or (prefixes and ev.channel.startswith(prefixes)):
                if left_out is not None:
                    left_out["events"] = left_out.get("events", 0) + 1
                    left_out["bytes"] = left_out.get("bytes", 0) + EVENT_HEADER_BYTES + len(ev.channel) + len(ev.data)
                continue
            yield ev

    log = _events(lcm.EventLog(path, "r"))
    yield next(log)  # LOG_SOURCE first
    # heapq.merge is stable: on equal keys the first iterable's (the input's) event comes first.
    yield from heapq.merge(inputs(), log, key=lambda ev: ev.timestamp)
