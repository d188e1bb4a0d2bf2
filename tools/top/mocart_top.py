"""mocart-top: a terminal view of a live session (docs/tools.md, mocart-top).

Joins the LCM bus, subscribes to every channel and shows, refreshed: per channel the message rate over the last
1 s and 10 s against the expected rate, sequence gaps, duplicates and steps back, the age of the last message
(stale after a few periods), undecodable messages and the channels that are not mocart's; per process its
STATUS_<NAME> (state, counters, restarts, clock offset; "silent" when it stops); the recorder's RECORDER_STATUS;
the current pose of each method, the stance foot and the gyro bias (the estimator's STATUS). `--once` prints one
snapshot and exits 0 when nothing needs attention, 1 otherwise. The marker channels are the table's compact ones
(MOCAP_POINTS with MOCAP_LAYOUT, MARKERS_WORLD_POINTS with MARKERS_WORLD_LAYOUT: issue 27); an old producer's or an
old log's legacy form (MOCAP, MARKERS_WORLD) stands for them: either form heard is the channel being there, and the
legacy one is judged at its successor's rate. A layout channel's rate (once a second of frame time) is a floor: more
at the start and when the markers change is no warning; a layout channel that stops while its points go on is stale.
"""
import argparse
import collections
import json
import math
import os
import re
import shutil
import signal
import struct
import sys
import textwrap
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "pylib"))
import mocart_bus  # noqa: E402
import mocart_markers  # noqa: E402
from mocart_bus import counters, text_table  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
CHANNEL_TABLE = "mocart_channels.json"  # the channel table, written by the build beside the generated types
EXIT_OK, EXIT_ATTENTION, EXIT_USAGE, EXIT_INPUT = 0, 1, 2, 3
OK, WARN, BAD = 0, 1, 2  # severity of a cell or an issue: plain, yellow, red
STANCE = {0: "none", 1: "left", 2: "right"}
BIAS_STATE = {0: "estimating", 1: "known", 2: "missed (moved before a standstill)"}
RATE_WINDOWS_S = (1.0, 10.0)
QUEUE_CAPACITY = 100000  # messages LCM may hold for the handler (about 50 MB at most): none dropped while it is busy
RECENT_S = 10.0  # a gap, step back, undecodable message or dropped count this recent needs attention


# ---- The channel table (mocart/channels.hpp, as the build writes it: build/lcmtypes/gen/mocart_channels.json) -----

class ChannelSpec:
    """One row of the channel table: its type, its publisher, the rate it is published at when known."""

    def __init__(self, row):
        self.name, self.publisher = row["name"], row["publisher"]
        self.type_name = row["type"].split(".")[-1]
        self.pattern = re.compile(re.sub(r"<[A-Z]+>", "[A-Z0-9_]+", self.name) + r"\Z") if row["pattern"] else None
        self.log_only = row["where"] == "log"
        # The nominal rate (scaled by the replay speed when of simulated time), or one message per message of `per`.
        self.hz, self.sim_time, self.per = row["hz"] or None, row["sim_time"], row["per"] or None
        # `seq` +1 per message of the channel (bytes 16-24, after utime).
        self.numbered = row["numbered"]
        # Always expected on a live bus: one live mocart program publishes it at a known rate.
        self.always = row["live"]
        # The marker channel's form (mocart_markers.base_channel): "frame" (legacy MOCAP, MARKERS_WORLD, with labels in
        # every message), "points" or "layout" (their compact successors); None for any other channel.
        self.marker_base, self.marker_kind = mocart_markers.base_channel(self.name)
        # A layout's rate is a floor: once a second of frame time, and more at the start and when the markers change.
        self.rate_at_least = self.marker_kind == "layout"

    def matches(self, channel):
        return self.pattern.match(channel) is not None if self.pattern else channel == self.name


def channel_table_path():
    """mocart_channels.json beside the generated Python types (the `mocart` package's folder)."""
    import mocart  # build/lcmtypes/gen
    return os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(mocart.__file__))), CHANNEL_TABLE)


def load_channel_table(path=None):
    """The channel table: {channel name or pattern: ChannelSpec}. Raises OSError or ValueError (naming the file) if
    it cannot be read."""
    path = path or channel_table_path()
    with open(path, encoding="utf-8") as f:
        try:
            rows = json.load(f)["channels"]
            specs = {r["name"]: ChannelSpec(r) for r in rows}
        except (ValueError, KeyError, TypeError) as e:
            raise ValueError(f"{path}: not a channel table ({e})") from e
    if not any(s.always for s in specs.values()):
        raise ValueError(f"{path}: the channel table has no channel always on a live bus")
    return specs


def legacy_form(channel):
    """The legacy channel a compact marker channel replaced: MOCAP_POINTS or MOCAP_LAYOUT -> MOCAP (an old producer
    publishes it instead of both); None for any other channel."""
    base, kind = mocart_markers.base_channel(channel)
    return base if kind in ("points", "layout") else None


def successor(specs, spec):
    """The table's row of a legacy marker channel's successor (MOCAP -> MOCAP_POINTS), None for any other channel."""
    if spec.marker_kind != "frame":
        return None
    return specs.get(spec.marker_base + mocart_markers.POINTS_SUFFIX)


def find_spec(specs, channel):
    s = specs.get(channel)
    if s:
        return s
    for s in specs.values():
        if s.pattern and s.matches(channel):
            return s
    return None


# ---- What the tool knows of each channel, process and method --------------------------------------------------

class ChannelState:
    def __init__(self, name, spec):
        self.name, self.spec = name, spec
        self.times = collections.deque()  # receive times within the longest rate window
        self.count = 0
        self.first_rx = self.last_rx = None
        self.last_seq = None
        self.gaps = self.back = self.undecodable = 0
        self.event_times = collections.deque()  # (time, what) of gaps, steps back, undecodable messages
        self.last_raw = None  # the last message's bytes, decoded when shown (`last`)
        self.last = None  # the last message that decoded


class ProcessState:
    def __init__(self, name):
        self.name = name
        self.history = collections.deque()  # (receive time, status_t), within RECENT_S
        self.last_rx = None
        self.last = None


class Monitor:
    """Everything mocart-top shows, fed message by message (`feed`) with the receive time: no bus, no clock, so
    the unit tests drive it with made-up messages and times (tests/unit/test_top.py)."""

    def __init__(self, specs, types, channel_filter=None, expect=None, stale_periods=3.0, stale_min_s=0.5,
                 silent_s=3.0, clock_warn_us=2000, rate_tolerance=0.2, start=0.0):
        self.specs, self.types = specs, types  # types: type name -> generated class
        self.fingerprints = {n: c._get_packed_fingerprint() for n, c in types.items()}
        self.filter = re.compile(channel_filter) if channel_filter else None
        self.expect = dict(expect or {})
        self.stale_periods, self.stale_min_s, self.silent_s = stale_periods, stale_min_s, silent_s
        self.clock_warn_us, self.rate_tolerance = clock_warn_us, rate_tolerance
        self.start = start
        self.channels = {}
        self.processes = {}
        self.foreign = collections.OrderedDict()  # channel -> count (not mocart's: listed, counted, not decoded)
        self.speed = None  # SESSION_INFO's speed_factor (simulation)
        self.ever_valid = set()
        self.own_drops = None  # datagrams the kernel dropped on this tool's own socket (None: unknown)
        self.own_drop_history = collections.deque()

    def wanted(self, channel):
        return self.filter is None or self.filter.search(channel) is not None

    def feed(self, channel, data, now):
        spec = find_spec(self.specs, channel)
        if spec is None:
            self.foreign[channel] = self.foreign.get(channel, 0) + 1
            return
        st = self.channels.get(channel)
        if st is None:
            st = self.channels[channel] = ChannelState(channel, spec)
        st.count += 1
        st.times.append(now)
        if st.first_rx is None:
            st.first_rx = now
        st.last_rx = now
        horizon = now - max(RATE_WINDOWS_S)
        while st.times and st.times[0] < horizon:
            st.times.popleft()
        # Per message only the fingerprint, the length of the header and `seq` (bytes 16-24: every mocart type starts
        # with utime, and those that number their messages with seq next): a full decode of every message in Python
        # would cost more than a loaded cart computer has. The last message of each channel is decoded when shown.
        fp = self.fingerprints.get(spec.type_name)
        seq_type = spec.numbered
        if fp is None or data[:8] != fp or len(data) < (24 if seq_type else 16):
            self._undecodable(st, now)
            return
        if seq_type:
            seq = struct.unpack_from(">q", data, 16)[0]
            if st.last_seq is not None:
                if seq > st.last_seq + 1:
                    st.gaps += seq - st.last_seq - 1
                    st.event_times.append((now, "gap"))
                elif seq <= st.last_seq:
                    st.back += 1
                    st.event_times.append((now, "back"))
            st.last_seq = seq
        while st.event_times and st.event_times[0][0] < now - RECENT_S:
            st.event_times.popleft()
        st.last_raw = data
        if spec.type_name not in ("status_t", "session_info_t"):
            return
        m = self._decode(st, now)
        if m is None:
            return
        if spec.type_name == "status_t" and channel.startswith(mocart_bus.STATUS_PREFIX):
            name = mocart_bus.status_name(channel)
            p = self.processes.get(name)
            if p is None:
                p = self.processes[name] = ProcessState(name)
            p.history.append((now, m))
            while len(p.history) > 1 and p.history[0][0] < now - RECENT_S:
                p.history.popleft()
            p.last_rx, p.last = now, m
        elif spec.type_name == "session_info_t":
            self.speed = m.speed_factor if m.speed_factor > 0 else None

    def _undecodable(self, st, now):
        st.undecodable += 1
        st.event_times.append((now, "undecodable"))

    def _decode(self, st, now):
        """The channel's last message decoded (once), or None if it does not decode (counted)."""
        if st.last_raw is not None:
            data, st.last_raw = st.last_raw, None
            try:
                st.last = self.types[st.spec.type_name].decode(data)
            except Exception:
                self._undecodable(st, now)
                return None
            if st.spec.type_name == "cart_pose_t" and st.last.valid:
                self.ever_valid.add(st.name)
            return st.last
        return None

    # ---- judgement ----

    def expected_hz(self, spec, depth=0):
        if spec.name in self.expect:
            return self.expect[spec.name]
        new = successor(self.specs, spec)
        if new is not None and depth < 3:  # a legacy marker channel (an old producer, an old log): as its successor
            return self.expected_hz(new, depth + 1)
        if spec.per and depth < 3:
            src = self.specs.get(spec.per)
            return self.expected_hz(src, depth + 1) if src else None
        if spec.hz is None:
            return None
        if spec.sim_time:
            return spec.hz * self.speed if self.speed else None  # a real device's rate is its own: --expect
        return spec.hz

    def rate(self, st, window, now):
        """Messages per second over the last `window` s (at most since this tool started). A channel first heard
        within that time (it, or this tool, just started) is measured by its messages' spacing, (n - 1) / (last -
        first), unless it has since been silent for more than two of those periods; None if that cannot be said."""
        since = max(now - window, self.start)
        ts = [t for t in st.times if t > since]
        if st.first_rx > since and len(ts) >= 2 and ts[-1] > ts[0]:
            r = (len(ts) - 1) / (ts[-1] - ts[0])
            if now - ts[-1] <= 2.0 / r:
                return r
        if now - since < 0.2:
            return None
        if st.first_rx > since and len(ts) == 1 and now - ts[0] < 2.0:
            return None  # one message so far: no rate yet
        return len(ts) / (now - since)

    def note_own_drops(self, now, n):
        """The kernel's drop count on this tool's own socket (None: unknown); gaps seen while it grows may be ours."""
        self.own_drops = n
        if n is None:
            return
        self.own_drop_history.append((now, n))
        while len(self.own_drop_history) > 1 and self.own_drop_history[0][0] < now - RECENT_S:
            self.own_drop_history.popleft()

    def own_drops_recent(self):
        h = self.own_drop_history
        return h[-1][1] - h[0][1] if len(h) > 1 else 0

    def snapshot(self, now):
        """Rows and issues at `now`: a dict of lists of (cells, severity per cell) and (severity, text)."""
        issues = []
        rows = []
        for st in self.channels.values():
            self._decode(st, now)
        names = [c for c in self.channels if self.wanted(c)]
        known_status = set()
        rec = self._recorder()
        if rec is not None:  # channels the recorder has received this run: expected, even if this tool hears none
            for ch, n in zip(rec.channel, rec.channel_received):
                if n > 0 and find_spec(self.specs, ch) and self.wanted(ch):
                    if ch.startswith(mocart_bus.STATUS_PREFIX):
                        known_status.add(mocart_bus.status_name(ch))
                    elif ch not in self.channels and find_spec(self.specs, ch).always:
                        names.append(ch)
        for s in self.specs.values():
            if s.always and not s.pattern and s.name not in self.channels and s.name not in names \
                    and self.wanted(s.name) and self._expected_unheard(s):
                names.append(s.name)
        for ch in sorted(names, key=self._order):
            rows.append(self._channel_row(ch, now, issues))
        procs = []
        for name in sorted(set(self.processes) | known_status):
            if not self.wanted(mocart_bus.STATUS_PREFIX + name.upper()):
                continue
            procs.append(self._process_row(name, now, issues))
        foreign = [(ch, n) for ch, n in self.foreign.items() if self.wanted(ch)]
        poses = self._pose_rows(now, issues)
        named = [(n, [(k, v) for k, v in zip(p.last.counter_names, p.last.counter_values) if v])
                 for n, p in sorted(self.processes.items()) if self.wanted(mocart_bus.STATUS_PREFIX + n.upper())]
        return {"channels": rows, "processes": procs, "counters": named, "recorder": self._recorder_lines(now, issues),
                "poses": poses, "estimator": self._estimator_lines(now), "foreign": foreign, "issues": issues,
                "speed": self.speed, "own_drops": self.own_drops, "listened_s": now - self.start}

    def _expected_unheard(self, spec):
        """Whether an always-expected channel never heard is missing: a compact marker channel (MOCAP_POINTS,
        MOCAP_LAYOUT) is not while its legacy form (MOCAP) is heard: an old producer publishes that instead."""
        return legacy_form(spec.name) not in self.channels

    def _order(self, ch):
        s = find_spec(self.specs, ch)
        keys = list(self.specs)
        return (keys.index(s.name) if s and s.name in keys else len(keys), ch)

    def _channel_row(self, ch, now, issues):
        st = self.channels.get(ch)
        spec = st.spec if st else find_spec(self.specs, ch)
        exp = self.expected_hz(spec)
        r1 = self.rate(st, 1.0, now) if st else None
        r10 = self.rate(st, 10.0, now) if st else None
        sev = [OK] * 10
        # Stale after a few periods of the expected rate; a channel always on a live bus with no expected rate (a real
        # device's) by its measured one (a legacy marker channel as its successor), a layout channel's at most its
        # nominal one (a burst of layouts when the markers change does not shorten the period); others (bursty,
        # occasional: CLOCK_PING, ESTIMATOR_ACK) are not judged.
        new = successor(self.specs, spec)
        period_hz = exp or (r10 if r10 and (spec.always or (new is not None and new.always)) else None)
        if period_hz and not exp and spec.rate_at_least and spec.hz:
            period_hz = min(period_hz, spec.hz)
        stale_after = max(self.stale_min_s, self.stale_periods / period_hz) if period_hz else None
        age = (now - st.last_rx) if st else None
        state = "ok"
        if st is None:
            state = "none"
            if now - self.start >= (stale_after or self.stale_min_s):
                state = "STALE"
                sev[9] = BAD
                issues.append((BAD, f"{ch}: no message in {now - self.start:.1f} s"
                               + (f" (expected {exp:.0f} Hz)" if exp else "")))
        elif stale_after is not None and age > stale_after:
            state = "STALE"
            sev[9] = sev[7] = BAD
            issues.append((BAD, f"{ch}: stale, last message {age:.1f} s ago (stale after {stale_after:.2f} s)"))
        elif exp and r10 is not None and now - st.first_rx >= 2.0 and \
                (exp - r10 if spec.rate_at_least else abs(r10 - exp)) > \
                max(self.rate_tolerance * exp, 2.0 / min(10.0, now - st.first_rx)):
            # (two messages either way over the window are not a rate: a 1 Hz STATUS ticks on its own timer)
            state = "rate"
            sev[3] = WARN
            issues.append((WARN, f"{ch}: {r10:.1f} msg/s over the last {min(10.0, now - self.start):.0f} s, "
                                 f"expected {exp:.0f} (+-{self.rate_tolerance:.0%})"))
        recent = collections.Counter(w for t, w in st.event_times if t >= now - RECENT_S) if st else {}
        if recent.get("gap"):
            ours = self.own_drops_recent()
            sev[5] = WARN if ours else BAD
            issues.append((sev[5], f"{ch}: {st.gaps} sequence number(s) missing (gaps in the last {RECENT_S:.0f} s)"
                           + (f"; this tool's own socket dropped {ours} datagram(s) meanwhile: the loss may be its "
                              f"own (see the recorder's and the estimator's counts)" if ours else "")))
        if recent.get("back"):
            sev[6] = BAD
            issues.append((BAD, f"{ch}: {st.back} duplicate or earlier sequence number(s)"))
        if recent.get("undecodable"):
            sev[8] = BAD
            issues.append((BAD, f"{ch}: {st.undecodable} undecodable message(s) (not a valid {spec.type_name})"))
        if state == "ok" and (recent.get("gap") or recent.get("back") or recent.get("undecodable")):
            state = "LOSS" if recent.get("gap") else "BAD"
            sev[9] = max(sev[5], sev[6], sev[8])
        cells = [ch, spec.type_name, fmt(r1, 1) if st else "0", fmt(r10, 1) if st else "0",
                 f"{exp:.0f}" if exp else "-", str(st.gaps) if st else "0", str(st.back) if st else "0",
                 f"{age:.2f}" if age is not None else "-", str(st.undecodable) if st else "0", state]
        if not spec.numbered:
            cells[5] = cells[6] = "-"
        return cells, sev

    def _process_row(self, name, now, issues):
        p = self.processes.get(name)
        sev = [OK] * 12
        if p is None:
            sev[2] = BAD
            issues.append((BAD, f"process {name}: silent (the recorder has its STATUS this run; none in "
                                f"{now - self.start:.1f} s)"))
            return [name, "-", "silent", "-", "-", "-", "-", "-", "-", "-", "-", "-"], sev
        m = p.last
        c = counters(m)
        age = now - p.last_rx
        state = m.state
        if age > self.silent_s:
            if m.state in ("finished", "stopping"):
                state = f"{m.state} (gone)"
            else:
                state = "silent"
                sev[2] = BAD
                issues.append((BAD, f"process {name}: silent, last STATUS {age:.1f} s ago (state {m.state})"))
        elif m.state in ("restarted", "reconnecting"):
            sev[2] = WARN
            issues.append((WARN, f"process {name}: {m.state}"))
        old = p.history[0][1]
        for k, field, what in ((7, "drops", BAD), (8, "seq_gaps", BAD), (6, "errors", WARN)):
            d = getattr(m, field) - getattr(old, field)
            if d > 0:
                sev[k] = what
                issues.append((what, f"process {name}: {field} +{d} in the last "
                                     f"{p.history[-1][0] - p.history[0][0]:.0f} s"))
        restarts = c.get("restarts", 0)
        if restarts > 0:
            sev[9] = WARN
            issues.append((WARN, f"process {name}: restarted {restarts} time(s) in this session"))
        off = c.get("clock_offset_us")
        off_text = "-"
        if off is not None and c.get("clock_samples", 0) > 0 and not c.get("clock_reference"):
            off_text = str(off)
            if abs(off) > self.clock_warn_us:
                sev[10] = WARN
                issues.append((WARN, f"process {name}: clock offset {off} us to the recorder's host "
                                     f"(> {self.clock_warn_us} us)"))
        elif c.get("clock_reference"):
            off_text = "ref"
        if age > self.silent_s:
            sev[11] = sev[2]
        return [name, m.host, state, str(m.pid), str(m.messages_in), str(m.messages_out), str(m.errors),
                str(m.drops), str(m.seq_gaps), str(restarts), off_text, f"{age:.1f}"], sev

    def _recorder(self):
        st = self.channels.get("RECORDER_STATUS")
        return st.last if st else None

    def _recorder_lines(self, now, issues):
        m = self._recorder()
        if m is None:
            return []
        sev = OK
        loss = m.cap_drops + m.unwritten + max(0, m.kernel_drops)
        if loss or m.write_errors or m.state != "running":
            sev = BAD if (loss or m.write_errors or m.state == "write_error") else WARN
            issues.append((sev, f"recorder: state {m.state}, {m.cap_drops} cap drops, {m.unwritten} unwritten, "
                                f"{m.kernel_drops} kernel drops, {m.write_errors} write errors"
                                + (f" ({m.last_error})" if m.last_error else "")))
        gaps = sum(g for g in m.channel_seq_gaps if g > 0)
        if gaps:
            sev = BAD
            issues.append((BAD, "recorder: sequence gaps on arrival: " + ", ".join(
                f"{c} {g}" for c, g in zip(m.channel, m.channel_seq_gaps) if g > 0)))
        lines = [(f"recorder  {m.state}  file #{m.file_index}  received {m.received}  written {m.written}  "
                  f"queued {m.queued_messages} ({m.queued_bytes / 2**20:.1f} of {m.queue_cap_bytes / 2**20:.0f} MiB)  "
                  f"{m.bytes_written / 2**20:.1f} MiB written", sev),
                 (f"recorder  drops: cap {m.cap_drops}  kernel {m.kernel_drops}  unwritten {m.unwritten}  "
                  f"write errors {m.write_errors}  seq gaps on arrival {gaps}", sev)]
        return lines + ([(f"recorder  last error: {m.last_error}", BAD)] if m.last_error else [])

    def _pose_rows(self, now, issues):
        rows = []
        moved = any(st.last is not None and abs(st.last.distance_m) > 0.5 for ch, st in self.channels.items()
                    if st.spec.type_name == "cart_pose_t")
        for ch, st in sorted(self.channels.items()):
            if st.spec.type_name != "cart_pose_t" or st.last is None or not self.wanted(ch):
                continue
            m = st.last
            sev = [OK] * 10
            if not m.valid:
                after_start = ch in self.ever_valid or moved
                sev[7] = BAD if after_start else WARN
                if after_start:
                    issues.append((BAD, f"{ch}: pose not valid" + (" (it was valid before)" if ch in self.ever_valid
                                                                   else " while the cart moves")))
            if m.stale_inputs:
                sev[9] = BAD
                issues.append((BAD, f"{ch}: made with stale inputs ({stale_names(m.stale_inputs)})"))
            cov = list(m.covariance)
            rows.append(([ch[len("CART_POSE_"):].lower() if ch.startswith("CART_POSE_") else ch,
                          fmt(m.x_m, 3), fmt(m.y_m, 3), fmt(math.degrees(m.yaw_rad), 2), fmt(m.forward_speed_mps, 3),
                          fmt(m.distance_m, 2), sd_text(cov), "yes" if m.valid else "no",
                          f"{(now - st.last_rx):.2f}", stale_names(m.stale_inputs) or "-"], sev))
        return rows

    def _estimator_lines(self, now):
        """One line per estimator (a process whose STATUS has the estimator's gauges or its gyro_bias_ready counter,
        whatever its name on a cart): the stance foot, the gyro method's and the fused filter's bias."""
        out = []
        for name, p in sorted(self.processes.items()):
            c = counters(p.last)
            if not ({"stance_foot", "gyro_bias_state", "gyro_bias_ready"} & set(c)) or \
                    not self.wanted(mocart_bus.STATUS_PREFIX + name.upper()):
                continue
            parts = []
            if "stance_foot" in c:
                parts.append(f"stance foot {STANCE.get(c['stance_foot'], c['stance_foot'])}")
            if "gyro_bias_state" in c:
                known = c["gyro_bias_state"] == 1
                parts.append(f"gyro bias {BIAS_STATE.get(c['gyro_bias_state'], c['gyro_bias_state'])}"
                             + (f" {c.get('gyro_bias_nradps', 0) / 1e3:.1f} urad/s" if known else ""))
            elif "gyro_bias_ready" in c:  # an estimator from before the gauges
                parts.append(f"gyro bias {'known' if c['gyro_bias_ready'] else 'estimating'}")
            if "fused_bias_known" in c:
                txt = f"fused bias {'known' if c['fused_bias_known'] else 'not yet known'}"
                if "fused_bias_nradps" in c:
                    txt += f" {c['fused_bias_nradps'] / 1e3:.1f} +- {c.get('fused_bias_sd_nradps', 0) / 1e3:.1f} urad/s"
                parts.append(txt)
            out.append("  ".join(parts) + f"  (STATUS_{name.upper()} {now - p.last_rx:.1f} s ago)")
        return out


def fmt(v, nd):
    return "-" if v is None or not math.isfinite(v) else f"{v:.{nd}f}"


def sd_text(cov):
    """s.d. of x, y (m) and yaw (deg) from the pose covariance; '-' where the method has no model."""
    def sd(v, scale=1.0):
        return fmt(math.sqrt(v) * scale, 3) if math.isfinite(v) and v >= 0 else "-"
    return f"{sd(cov[0])}/{sd(cov[4])}/{sd(cov[8], 180 / math.pi)}"


def stale_names(bits):
    return ",".join(n for b, n in ((1, "encoders"), (2, "gyro"), (4, "mocap")) if bits & b)


# ---- Rendering ----------------------------------------------------------------------------------------------------

COLOURS = {WARN: "\x1b[33m", BAD: "\x1b[1;31m"}
RESET = "\x1b[0m"


def paint(text, sev, colour):
    return f"{COLOURS[sev]}{text}{RESET}" if colour and sev in COLOURS else text


def table_lines(header, rows, colour):
    """rows: (cells, severities); aligned columns, each cell coloured by its severity."""
    plain = text_table([header] + [r for r, _ in rows])
    if not colour:
        return plain
    widths = [max(len(r[k]) for r in [header] + [c for c, _ in rows]) for k in range(len(header))]
    out = [plain[0]]
    for cells, sev in rows:
        last = len(cells) - 1
        out.append("  ".join(paint(v if k == last else v.ljust(widths[k]), sev[k], colour)
                             for k, v in enumerate(cells)).rstrip())
    return out


CHANNEL_COLUMNS = (0, 9, 2, 3, 4, 5, 6, 7, 8, 1)  # shown order of a channel row's cells: name and state first


def issue_lines(snap, colour, limit=None):
    bad = [t for s, t in snap["issues"] if s == BAD]
    warn = [t for s, t in snap["issues"] if s == WARN]
    lines = [paint("ATTENTION: " + t, BAD, colour) for t in bad] + [paint("WARNING: " + t, WARN, colour) for t in warn]
    if limit is not None and len(lines) > limit:
        lines = lines[:limit - 1] + [f"... and {len(lines) - limit + 1} more"]
    verdict = f"verdict: {'attention needed' if bad else 'ok'} ({len(bad)} attention, {len(warn)} warning(s))"
    return lines, paint(verdict, BAD if bad else OK, colour)


def render(snap, url, colour, now_wall=None, show_counters=False, live=False, compact=False, width=80):
    """The snapshot as lines. --once (live False): the verdict is the last line, after every issue; the live view
    puts the verdict and at most 6 issue lines under the header, so a small terminal still shows them. compact (the
    live view, when the whole does not fit the terminal): the channels that are ok on one line, by name and rate."""
    lines = []
    stamp = time.strftime("%H:%M:%S", time.localtime(now_wall or time.time()))
    speed = f"simulation at speed {snap['speed']:g}" if snap["speed"] else "speed unknown (no SESSION_INFO)"
    own = "" if snap["own_drops"] is None else f"  own socket drops {snap['own_drops']}"
    lines.append(f"mocart-top {stamp}  bus {url}  listening {snap['listened_s']:.0f} s  {speed}{own}")
    issues, verdict = issue_lines(snap, colour, 6 if live else None)
    if live:
        lines += [verdict] + issues
    lines.append("")
    # STATUS_<NAME> channels are the process table's rows; a channel row only when something is wrong with it.
    rows = [([c[k] for k in CHANNEL_COLUMNS], [v[k] for k in CHANNEL_COLUMNS]) for c, v in snap["channels"]
            if not (c[0].startswith(mocart_bus.STATUS_PREFIX) and c[9] == "ok")]
    if compact:
        ok = [r for r in rows if r[0][1] == "ok"]
        rows = [r for r in rows if r[0][1] != "ok"]
        summary = f"{len(ok)} channels ok (msg/s over 10 s): " + ", ".join(f"{c[0]} {c[3]}" for c, _ in ok)
        lines += textwrap.wrap(summary, width, subsequent_indent="  ")
    if rows:
        lines += table_lines(["channel", "state", "msg/s 1s", "10s", "expect", "gaps", "back", "age s", "undec",
                              "type"], rows, colour)
    if snap["foreign"]:
        lines.append("not mocart's (not decoded): " + ", ".join(f"{c} ({n})" for c, n in snap["foreign"]))
    lines.append("")
    if snap["processes"]:
        lines += table_lines(["process", "host", "state", "pid", "in", "out", "err", "drops", "gaps", "restarts",
                              "clock us", "age s"], snap["processes"], colour)
    else:
        lines.append("no STATUS_<NAME> heard")
    if show_counters:
        for name, cs in snap["counters"]:
            lines.append(f"{name} counters: " + (" ".join(f"{k}={v}" for k, v in cs) or "all 0"))
    for text, sev in snap["recorder"]:
        lines.append(paint(text, sev, colour))
    lines.append("")
    if snap["poses"]:
        lines += table_lines(["method", "x m", "y m", "yaw deg", "m/s", "dist m", "sd x/y m,yaw deg", "valid",
                              "age s", "stale"], snap["poses"], colour)
    lines += snap["estimator"]
    if not live:
        lines += [""] + issues + [verdict]
    return lines


# ---- The bus side -------------------------------------------------------------------------------------------------

def generated_types():
    import mocart  # build/lcmtypes/gen
    out = {}
    for n in dir(mocart):
        cls = getattr(mocart, n)
        if n.endswith("_t") and hasattr(cls, "decode"):
            out[n] = cls
    return out


def with_recv_buf(url, nbytes=8 << 20):
    """udpm URLs get a larger socket receive buffer (the kernel caps it at net.core.rmem_max)."""
    if url.startswith("udpm://") and "recv_buf_size" not in url:
        return url + ("&" if "?" in url else "?") + f"recv_buf_size={nbytes}"
    return url


def own_socket_drops():
    """Datagrams the kernel dropped on this process's UDP sockets (/proc/net/udp*), None if unknown."""
    try:
        inodes = set()
        for fd in os.listdir("/proc/self/fd"):
            try:
                t = os.readlink(f"/proc/self/fd/{fd}")
            except OSError:
                continue
            if t.startswith("socket:["):
                inodes.add(t[8:-1])
        total = 0
        for f in ("/proc/net/udp", "/proc/net/udp6"):
            if not os.path.exists(f):
                continue
            with open(f) as fh:
                next(fh)
                for line in fh:
                    p = line.split()
                    if len(p) >= 13 and p[9] in inodes:
                        total += int(p[-1])
        return total
    except OSError:
        return None


class TopBus(mocart_bus.Bus):
    def __init__(self, url, monitor):
        self.monitor = monitor
        # No receive thread: the main loop handles the bus until each refresh and drains what is waiting before it
        # looks, so a process descheduled on a loaded computer shows its backlog, never a stale bus.
        super().__init__(url, subscribe_all=True, queue_capacity=QUEUE_CAPACITY, thread=False, clock=time.monotonic)
        with self.lock:
            monitor.note_own_drops(time.monotonic(), own_socket_drops())

    def on_message(self, channel, data, now):
        with self.lock:
            self.monitor.feed(channel, data, now)

    def snapshot(self, now):
        with self.lock:
            self.monitor.note_own_drops(now, own_socket_drops())
            return self.monitor.snapshot(now)


def parse_expect(items):
    out = {}
    for it in items or []:
        name, sep, hz = it.partition("=")
        try:
            out[name] = float(hz)
        except ValueError:
            raise argparse.ArgumentTypeError(f"--expect {it}: expected CHANNEL=HZ (e.g. GYRO=1000)")
        if not sep or not name or out[name] <= 0:
            raise argparse.ArgumentTypeError(f"--expect {it}: expected CHANNEL=HZ with HZ > 0")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(prog="mocart-top", description=__doc__.split("\n\n")[0])
    ap.add_argument("--url", help="LCM URL (default: $LCM_DEFAULT_URL, else LCM's default)")
    ap.add_argument("--interval", type=float, default=1.0, help="refresh interval, s (default 1)")
    ap.add_argument("--once", action="store_true",
                    help="listen --listen s, print one snapshot (no escape codes), exit 0 if nothing needs attention, "
                         "1 otherwise")
    ap.add_argument("--listen", type=float, default=2.0, help="--once: seconds to listen (default 2)")
    ap.add_argument("--channels", help="only channels (and STATUS_<NAME> of processes) matching this regex")
    ap.add_argument("--counters", action="store_true",
                    help="also print each process's non-zero named STATUS counters (one line per process)")
    ap.add_argument("--no-color", "--no-colour", dest="no_color", action="store_true", help="no colour")
    ap.add_argument("--expect", action="append", metavar="CHANNEL=HZ",
                    help="expected rate of a channel, msg/s (repeatable; default: the channel table's rate, the "
                         "simulated ones times SESSION_INFO's speed factor)")
    ap.add_argument("--stale-periods", type=float, default=3.0,
                    help="a channel is stale when its last message is older than this many periods (default 3) ...")
    ap.add_argument("--stale-min-s", type=float, default=0.5, help="... and than this, s (default 0.5)")
    ap.add_argument("--silent-s", type=float, default=3.0,
                    help="a process is silent when its last STATUS is older than this, s (default 3)")
    ap.add_argument("--clock-warn-us", type=int, default=2000,
                    help="warn when a process's clock offset to the recorder's host is larger, us (default 2000)")
    a = ap.parse_args(argv)
    try:
        expect = parse_expect(a.expect)
    except argparse.ArgumentTypeError as e:
        print(f"mocart-top: {e}", file=sys.stderr)
        return EXIT_USAGE
    try:
        if a.channels:
            re.compile(a.channels)
    except re.error as e:
        print(f"mocart-top: --channels {a.channels!r}: not a regular expression ({e})", file=sys.stderr)
        return EXIT_USAGE
    if a.interval <= 0 or a.listen <= 0:
        print("mocart-top: --interval and --listen must be > 0 s", file=sys.stderr)
        return EXIT_USAGE
    try:
        specs = load_channel_table()
        types = generated_types()
    except (OSError, ValueError, ImportError) as e:
        print(f"mocart-top: {e} (the channel table and the types are built into "
              f"build/lcmtypes/gen)", file=sys.stderr)
        return EXIT_INPUT
    url = with_recv_buf(a.url or os.environ.get("LCM_DEFAULT_URL") or "udpm://239.255.76.67:7667?ttl=0")
    colour = not a.no_color and not a.once and sys.stdout.isatty() and os.environ.get("TERM") != "dumb"
    mon = Monitor(specs, types, a.channels, expect, a.stale_periods, a.stale_min_s, a.silent_s, a.clock_warn_us,
                  start=time.monotonic())  # ages and rates on the monotonic clock: a wall clock step changes nothing
    try:
        bus = TopBus(url, mon)
    except Exception as e:  # LCM cannot join the bus
        print(f"mocart-top: cannot join the bus {url}: {e}", file=sys.stderr)
        return EXIT_ATTENTION
    try:
        if a.once:
            bus.pump(a.listen)
            snap = bus.snapshot(time.monotonic())
            print("\n".join(render(snap, url, False, show_counters=a.counters)), flush=True)
            return EXIT_ATTENTION if any(s == BAD for s, _ in snap["issues"]) else EXIT_OK
        tty = sys.stdout.isatty()
        for sig in (signal.SIGTERM, signal.SIGHUP):  # leave the terminal as it was (cursor shown) when stopped
            signal.signal(sig, lambda *_: sys.exit(EXIT_OK))
        if tty:
            sys.stdout.write("\x1b[?25l\x1b[2J")  # hide the cursor, clear once
        while True:
            bus.pump(a.interval)
            snap = bus.snapshot(time.monotonic())
            lines = render(snap, url, colour, show_counters=a.counters, live=True)
            if tty:
                cols, rows = shutil.get_terminal_size((120, 50))
                if len(lines) > rows - 1:  # a small terminal: the channels that are ok on one line
                    lines = render(snap, url, colour, show_counters=a.counters, live=True, compact=True, width=cols)
                lines = [clip(ln, cols) for ln in lines[:rows - 1]]
                sys.stdout.write("\x1b[H" + "".join(ln + "\x1b[K\n" for ln in lines) + "\x1b[J")
            else:
                sys.stdout.write("\n".join(lines) + "\n\n")
            sys.stdout.flush()
    except KeyboardInterrupt:
        return EXIT_OK
    finally:
        if not a.once and sys.stdout.isatty():
            sys.stdout.write(RESET + "\x1b[?25h\n")
            sys.stdout.flush()
        bus.close()


def clip(line, cols):
    """A line cut to the terminal's width, escape codes not counted."""
    out, n, i = [], 0, 0
    while i < len(line):
        if line[i] == "\x1b":
            j = line.index("m", i) + 1
            out.append(line[i:j])
            i = j
            continue
        if n < cols:
            out.append(line[i])
        n += 1
        i += 1
    return "".join(out)


if __name__ == "__main__":
    sys.exit(main())
