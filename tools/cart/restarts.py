"""A cart process's restarts, timed from its respawner's own record of each exit to the new process's first message
on the bus (docs/cart.md, Restarts; scripts/cart_restarts.py reads the logs).

Pure: the respawner's log lines and the bus's events in, one row per restart out. The records are mocart-respawn's
(tools/respawn/include/mocart/respawn/policy.hpp): "respawn: <what> <ISO UTC> utime=<us> key=value ... [-- words]".
"""
import bisect
import datetime
import re
import statistics

_RECORD = re.compile(r"respawn: (?P<what>[a-z][a-z-]*) (?P<iso>\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{6}Z) (?P<rest>.*)$")


class Record:
    def __init__(self, what, utime, fields):
        self.what, self.utime, self.fields = what, utime, fields

    def __repr__(self):
        return f"Record({self.what!r}, {self.utime}, {self.fields!r})"


def parse_record(line):
    """The respawner's record in a log line, or None (the process's own output)."""
    m = _RECORD.search(line.rstrip("\n"))
    if not m:
        return None
    fields = {}
    for w in m.group("rest").split(" "):
        if w == "--":
            break
        k, eq, v = w.partition("=")
        if not eq or not k:
            return None
        fields[k] = v
    try:
        utime = int(fields["utime"])
    except (KeyError, ValueError):
        return None
    iso = datetime.datetime.fromtimestamp(utime // 1000000, datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S")
    if m.group("iso") != f"{iso}.{utime % 1000000:06d}Z":
        return None
    return Record(m.group("what"), utime, fields)


def how(rec):
    """An exit record's cause in words: "SIGKILL" or "exit 2"."""
    return rec.fields.get("name") or f"exit {rec.fields.get('code', '?')}"


def restarts(records, first_message):
    """One row per respawn (an exit record followed by a spawn record) of one process's records, in order.
    first_message(pid, from_utime, until_utime): the first message on the bus from the process spawned as pid, at or
    after its spawn and before its own exit, as (utime, channel), or None. A row: dict with old_pid, new_pid, cause,
    exit_utime, spawn_us (exit record to spawn), first_us (exit record to the first message; None when the new
    process sent nothing before it exited too: killed in its start-up), channel, lived_us (of a process that sent
    nothing)."""
    rows = []
    for k in range(len(records) - 1):
        e, s = records[k], records[k + 1]
        if e.what != "exit" or s.what != "spawn":
            continue
        pid = int(s.fields["pid"])
        end = next((r.utime for r in records[k + 2:] if r.what == "exit" and r.fields.get("pid") == str(pid)), None)
        first = first_message(pid, s.utime, end)
        row = {"old_pid": int(e.fields["pid"]), "new_pid": pid, "cause": how(e), "exit_utime": e.utime,
               "spawn_us": s.utime - e.utime, "first_us": None, "channel": None, "lived_us": None}
        if first:
            row["first_us"], row["channel"] = first[0] - e.utime, first[1]
        elif end is not None:
            row["lived_us"] = end - s.utime
        rows.append(row)
    return rows


def held_back(records):
    """The hold-back record, if the respawner held the process back."""
    return next((r for r in records if r.what == "held-back"), None)


def summary(rows):
    """count, max and median ms (exit record to first message) over the rows that have one; the restarts whose new
    process sent nothing before it too was killed (start-up kills) are counted apart."""
    ms = [r["first_us"] / 1000 for r in rows if r["first_us"] is not None]
    return {"count": len(ms), "max_ms": max(ms) if ms else None, "median_ms": statistics.median(ms) if ms else None,
            "silent": sum(1 for r in rows if r["first_us"] is None)}


class BusIndex:
    """The first message of a process after a time, from a listener's events: (utime, channel, pid) with pid the
    publisher's where the message says (STATUS_<NAME>), else None; channels: the process's channels."""

    def __init__(self, events):
        self.events = sorted(events)
        self.times = [e[0] for e in self.events]

    def first(self, channels, pid, from_utime, until_utime=None):
        """The first event on `channels` at or after from_utime (and before until_utime) that is not another
        process's by its pid: (utime, channel), or None."""
        for t, ch, epid in self.events[bisect.bisect_left(self.times, from_utime):]:
            if until_utime is not None and t >= until_utime:
                return None
            if ch in channels and (epid is None or epid == pid):
                return t, ch
        return None
