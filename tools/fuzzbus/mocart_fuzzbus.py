"""mocart-fuzzbus: mutated copies of a session's messages, on the bus or into a log (docs/tools.md, mocart-fuzzbus).

Reads a session log (mocart-simlog's, or a recording) and sends copies of its messages, each changed in one of the ways
a broken cable, a bad device or a hostile peer would change it:

  bitflip    1 to 8 random bits flipped anywhere, the type's fingerprint included
  truncate   cut at a random length (an empty message included)
  extreme    one field set to an extreme of its type: an integer to 0, -1 or its minimum or maximum, a float to NaN,
             +-inf, +-1e300 or 0, a string to empty or 10 kB, a boolean flipped
  count      an array's count field set to a negative, huge or off-by-some value with the array left as it was
  swap       the message sent on another of the log's channels (another type: fails its fingerprint)
  replay     sent unchanged, out of its time (a stale copy)

Only the channels the channel table marks as a numbered input or output are used (the sensors, the poses, the markers;
not STATUS, the recorder's own channels or LOG_METADATA), unless --channels says otherwise. The mutations are seeded
(--seed): the same arguments give the same messages.

  mocart-fuzzbus LOG --rate 10000 --seconds 150     publish on the bus (LCM_DEFAULT_URL, or --url)
  mocart-fuzzbus LOG --count 100000 -o JUNK.lcmlog  write a log: the input's events with mutated copies between them
                                                   (--only-mutated: the copies alone)

Prints the number of messages sent per mutation and channel when it ends. Exit 0, 2 on bad usage, 3 if the log cannot
be read or holds no usable message.
"""
import argparse
import json
import math
import os
import random
import re
import struct
import sys
import time

EXIT_OK, EXIT_USAGE, EXIT_INPUT = 0, 2, 3
KINDS = ("bitflip", "truncate", "extreme", "count", "swap", "replay")
CHANNEL_TABLE = "mocart_channels.json"

_SIZES = {"int8_t": 1, "byte": 1, "boolean": 1, "int16_t": 2, "int32_t": 4, "int64_t": 8, "float": 4, "double": 8}
_FORMATS = {"int8_t": ">b", "byte": ">B", "boolean": ">b", "int16_t": ">h", "int32_t": ">i", "int64_t": ">q",
            "float": ">f", "double": ">d"}


def log(msg):
    print(f"[fuzzbus] {msg}", file=sys.stderr, flush=True)


def load_table():
    """Channel name -> row of the channel table the build writes beside the generated types."""
    import mocart
    path = os.path.join(os.path.dirname(mocart.__file__), "..", CHANNEL_TABLE)
    with open(path) as f:
        return {r["name"]: r for r in json.load(f)["channels"]}


def type_class(type_name):
    """'mocart.gyro_t' -> the generated class."""
    import importlib
    pkg, _, name = type_name.rpartition(".")
    return getattr(importlib.import_module(f"{pkg}.{name}"), name)


def _log_events(path):
    """The log's events as mocart's readers give them: tools/pylib/mocart_log.py, beside this tool's folder."""
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "pylib"))
    import mocart_log
    return mocart_log.events(path)


def default_channels(table):
    return sorted(n for n, r in table.items() if r.get("numbered") and not r.get("pattern"))


def read_messages(path, wanted):
    """(utime, channel, bytes) of every event of the log on a wanted channel (its log chunks unpacked)."""
    return [(ev.timestamp, ev.channel, bytes(ev.data)) for ev in _log_events(path) if wanted(ev.channel)]


class Mutator:
    """Makes the mutated copies. `cls_of(channel)` is the generated class of a channel, or None if not known."""

    def __init__(self, rng, cls_of, channels, kinds=KINDS):
        self.rng = rng
        self.cls_of = cls_of
        self.channels = channels
        self.kinds = list(kinds)

    def mutate(self, channel, data):
        """(kind, channel to send on, bytes). A kind not possible for this message (a type with no array has no count
        to change) falls back to a truncation, which always is."""
        kind = self.rng.choice(self.kinds)
        out = getattr(self, "_" + kind)(channel, data)
        if out is None:
            kind, out = "truncate", self._truncate(channel, data)
        return (kind,) + out

    def _bitflip(self, channel, data):
        b = bytearray(data)
        for _ in range(self.rng.randint(1, 8)):
            if b:
                b[self.rng.randrange(len(b))] ^= 1 << self.rng.randrange(8)
        return channel, bytes(b)

    def _truncate(self, channel, data):
        return channel, data[:self.rng.randrange(len(data))] if data else b""

    def _replay(self, channel, data):
        return channel, data

    def _swap(self, channel, data):
        others = [c for c in self.channels if c != channel]
        return (self.rng.choice(others), data) if others else None

    def _extreme(self, channel, data):
        cls = self.cls_of(channel)
        if cls is None:
            return None
        try:
            msg = cls.decode(data)
        except Exception:
            return None
        # A field of the message, or of one of its nested messages (a marker of a frame); not an array's count (the
        # `count` kind changes those).
        counts = {d[0] for d in cls.__dimensions__ if d and isinstance(d[0], str)}
        fields = [(msg, s, t) for s, t, d in zip(cls.__slots__, cls.__typenames__, cls.__dimensions__)
                  if d is None and s not in counts]
        for s, t, d in zip(cls.__slots__, cls.__typenames__, cls.__dimensions__):
            items = getattr(msg, s)
            if d is not None and t not in _SIZES and t != "string" and items:
                item = self.rng.choice(items)
                sub = type(item)
                fields += [(item, a, b) for a, b, c in zip(sub.__slots__, sub.__typenames__, sub.__dimensions__)
                           if c is None]
        fields = [f for f in fields if f[2] in _SIZES or f[2] == "string"]
        if not fields:
            return None
        target, name, t = self.rng.choice(fields)
        setattr(target, name, self._extreme_value(t, getattr(target, name)))
        try:
            return channel, msg.encode()
        except Exception:  # a value the generated encoder refuses
            return None

    def _extreme_value(self, t, old):
        r = self.rng
        if t in ("float", "double"):
            return r.choice([math.nan, math.inf, -math.inf, 1e300 if t == "double" else 3e38,
                             -1e300 if t == "double" else -3e38, 0.0])
        if t == "boolean":
            return not old
        if t == "string":
            return r.choice(["", "x" * 10000])
        bits = 8 * _SIZES[t]
        lo, hi = -(1 << (bits - 1)), (1 << (bits - 1)) - 1
        if t == "byte":
            lo, hi = 0, 255
        return r.choice([0, -1 if lo < 0 else 1, lo, hi, hi // 2])

    def _count(self, channel, data):
        """An array's count field (a field named in another's dimensions) rewritten in place in the bytes."""
        cls = self.cls_of(channel)
        if cls is None:
            return None
        counts = {d[0] for d in cls.__dimensions__ if d and isinstance(d[0], str)}
        offset = 8  # the fingerprint
        try:
            msg = cls.decode(data)
        except Exception:
            return None
        for s, t, d in zip(cls.__slots__, cls.__typenames__, cls.__dimensions__):
            if d is not None:
                return None  # the count comes before its array; a count after an array is not handled
            if s in counts and t in ("int8_t", "int16_t", "int32_t", "int64_t"):
                old = getattr(msg, s)
                bits = 8 * _SIZES[t]
                new = self.rng.choice([-1, -(1 << (bits - 1)), (1 << (bits - 1)) - 1, old + self.rng.randint(1, 5),
                                       max(0, old - self.rng.randint(1, 5))])
                b = bytearray(data)
                b[offset:offset + _SIZES[t]] = struct.pack(_FORMATS[t], new)
                return channel, bytes(b)
            if t == "string":
                offset += 4 + len(getattr(msg, s).encode()) + 1
            elif t in _SIZES:
                offset += _SIZES[t]
            else:
                return None
        return None


def main(argv=None):
    p = argparse.ArgumentParser(prog="mocart-fuzzbus", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("log", help="the session log whose messages are mutated")
    p.add_argument("-o", "--output", help="write a log (the input's events with mutated copies between them) "
                   "instead of publishing")
    p.add_argument("--only-mutated", action="store_true", help="into a log: only the mutated copies, not the input's "
                   "own events (each stamped with the time of the event it follows)")
    p.add_argument("--rate", type=float, default=10000.0, help="messages per second on the bus (default 10000)")
    p.add_argument("--seconds", type=float, default=5.0, help="how long to publish, s (default 5)")
    p.add_argument("--count", type=int, default=0, help="how many mutated messages (default: rate x seconds on the "
                   "bus; 10 per input event into a log)")
    p.add_argument("--channels", help="regex of the channels to use (default: the channel table's numbered ones)")
    p.add_argument("--kinds", default=",".join(KINDS), help=f"mutations to use, comma-separated (default {','.join(KINDS)})")
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    p.add_argument("--url", help="LCM URL (default: LCM_DEFAULT_URL)")
    a = p.parse_args(argv)
    kinds = [k for k in a.kinds.split(",") if k]
    bad = [k for k in kinds if k not in KINDS]
    if bad or not kinds:
        log(f"--kinds: unknown {','.join(bad) or '(none)'}: expected some of {','.join(KINDS)}")
        return EXIT_USAGE
    if a.rate <= 0 or a.seconds < 0 or a.count < 0:
        log("--rate must be > 0, --seconds and --count >= 0")
        return EXIT_USAGE
    table = load_table()
    if a.channels:
        rx = re.compile(a.channels)
        wanted = lambda c: rx.fullmatch(c) is not None  # noqa: E731
    else:
        names = set(default_channels(table))
        wanted = lambda c: c in names  # noqa: E731
    try:
        messages = read_messages(a.log, wanted)
    except (OSError, ValueError) as e:
        log(f"{a.log}: {e}")
        return EXIT_INPUT
    if not messages:
        log(f"{a.log}: no message on the channels to use")
        return EXIT_INPUT
    classes = {}

    def cls_of(ch):
        if ch not in classes:
            row = table.get(ch)
            classes[ch] = type_class(row["type"]) if row and row.get("type") else None
        return classes[ch]

    rng = random.Random(a.seed)
    channels = sorted({c for _, c, _ in messages})
    mut = Mutator(rng, cls_of, channels, kinds)

    def one():
        _, ch, data = messages[rng.randrange(len(messages))]
        return mut.mutate(ch, data)

    sent = {}
    if a.output:
        n = a.count or 10 * len(messages)
        write_log(a.log, a.output, n, one, sent, a.only_mutated)
    else:
        n = a.count or int(a.rate * a.seconds)
        publish(a.url, n, a.rate, one, sent)
    total = sum(sent.values())
    log(f"sent {total} mutated message(s) from {len(messages)} of {a.log}")
    for (kind, ch), k in sorted(sent.items()):
        print(f"{kind:9s} {ch:28s} {k}")
    return EXIT_OK


def publish(url, n, rate, one, sent):
    import lcm
    lc = lcm.LCM(url) if url else lcm.LCM()
    t0 = time.monotonic()
    for i in range(n):
        kind, ch, data = one()
        lc.publish(ch, data)
        sent[(kind, ch)] = sent.get((kind, ch), 0) + 1
        if i % 100 == 99:  # paced in blocks: a sleep per message would cost more than the message
            ahead = t0 + (i + 1) / rate - time.monotonic()
            if ahead > 0:
                time.sleep(ahead)


def write_log(src, dst, n, one, sent, only_mutated=False):
    """Every event of src (all channels) in order, with n mutated copies spread evenly between them, each stamped
    with the event time it follows; only the copies with only_mutated."""
    import lcm
    events = [(ev.timestamp, ev.channel, bytes(ev.data)) for ev in _log_events(src)]
    out = lcm.EventLog(dst, "w", overwrite=True)
    total = max(1, len(events))
    for i, (t, ch, data) in enumerate(events):
        if not only_mutated:
            out.write_event(t, ch, data)
        # (i + 1) * n // total copies after the first i + 1 events: exactly n in all (a float step summed over
        # 10,071 events came out one short)
        for _ in range((i + 1) * n // total - i * n // total):
            kind, mch, mdata = one()
            out.write_event(t, mch, mdata)
            sent[(kind, mch)] = sent.get((kind, mch), 0) + 1
    out.close()


if __name__ == "__main__":
    sys.exit(main())
