"""The latency and CPU analysis of bench/latency.sh (bench/README.md, "Latency and CPU").

  latency.py LOG [--from-us T0] [--to-us T1] [--cpu-start FILE --cpu-end FILE] [--strict]
  latency.py --self-test

Latency, from the recorder's log (each event's utime is the recorder's receive stamp, taken by LCM's receive
thread):
  bare hop:  recv(ENCODERS_RELAY) - recv(ENCODERS) of the same message (the relay republishes the same bytes);
  a method:  recv(pose) - recv(the input that produced it): the message of its driving stream with the pose's
             utime: ENCODERS for CART_POSE_ODOM, _GYRO and _FUSED; MOCAP for CART_POSE_FOOT, _FOOT_RAW and
             MARKERS_WORLD. MOCAP and MARKERS_WORLD are either form: MOCAP_POINTS and MARKERS_WORLD_POINTS count
             as them (tools/pylib/mocart_markers.py; utime alone, no layout needed).
Only pairs whose input was received inside [T0, T1] (the steady part) count. A pose with no input of its utime
in the log is unmatched (counted, never used); an input in the window with no pose is "missing".

CPU, from two samples of /proc/<pid>/stat written by latency.sh, one line per process:
  ROLE NAME PID TICKS MONOTONIC_S   (TICKS = utime + stime, in clock ticks of CLK_TCK)
ROLE is "pipeline" (estimator, drivers, recorder: the cart's software), "relay", "view" (tools/mocart-view, with
latency.sh --view: its own target, under 15 % of one core) or "other" (fake devices and helpers: not the cart's
software).

Exit code: 0, or with --strict 1 when a target is missed; 2 bad command line; 3 an unreadable log.
"""
import argparse
import json
import math
import os
import sys

# Targets: a method's latency against the bare hop, and the CPU budget of the cart's software.
P50_RATIO_TARGET = 1.25
P99_RATIO_TARGET = 1.5
MAX_TARGET_US = 20000
CPU_TARGET_PCT = 10.0
VIEW_CPU_TARGET_PCT = 15.0  # mocart-view at the real rates (issue 26)

RELAY_CHANNEL = "ENCODERS_RELAY"
# output channel -> (the input channel that drives it, the type of the output)
ROWS = [
    ("CART_POSE_ODOM", "ENCODERS", "cart_pose_t"),
    ("CART_POSE_GYRO", "ENCODERS", "cart_pose_t"),
    ("CART_POSE_FUSED", "ENCODERS", "cart_pose_t"),
    ("CART_POSE_FOOT", "MOCAP", "cart_pose_t"),
    ("CART_POSE_FOOT_RAW", "MOCAP", "cart_pose_t"),
    ("MARKERS_WORLD", "MOCAP", "markers_world_t"),
]
INPUT_TYPES = {"ENCODERS": "encoders_t", "MOCAP": "mocap_frame_t"}
# The compact successors of the marker channels (issue 27): channel -> (the row or input it counts as, its type).
COMPACT = {"MOCAP_POINTS": ("MOCAP", "mocap_points_t"), "MARKERS_WORLD_POINTS": ("MARKERS_WORLD",
                                                                               "markers_world_points_t")}


def percentile(sorted_values, p):
    """Nearest-rank percentile: the smallest value with at least p % of the values at or below it."""
    if not sorted_values:
        return float("nan")
    k = max(1, int(math.ceil(p / 100.0 * len(sorted_values))))
    return sorted_values[min(k, len(sorted_values)) - 1]


class Row:
    def __init__(self, name, driver):
        self.name, self.driver = name, driver
        self.lat_us = []
        self.unmatched = 0   # outputs with no input of their utime in the log
        self.missing = 0     # inputs in the window with no output
        self.negative = 0    # output received before its input (a stamp fault; kept in the figures)
        self.outputs = 0

    def stats(self):
        v = sorted(self.lat_us)
        return {"n": len(v), "p50": percentile(v, 50), "p99": percentile(v, 99), "max": v[-1] if v else float("nan")}


def analyse(events, t0, t1, decoders):
    """events: iterable of (channel, recv_utime, data). decoders: type name -> fn(data) -> message utime (or
    raises). Returns (hop Row, [method Rows], decode_errors)."""
    inputs = {"ENCODERS": {}, "MOCAP": {}}   # utime -> first recv
    enc_bytes = {}                            # ENCODERS bytes -> recv (the relay's copy is the same bytes)
    outputs = {name: [] for name, _, _ in ROWS}
    relay = []
    errors = 0
    row_type = {name: typ for name, _, typ in ROWS}
    in_type = dict(INPUT_TYPES)
    for ch, (base, typ) in COMPACT.items():  # a compact message is matched by utime as its old form is
        (in_type if base in INPUT_TYPES else row_type)[ch] = typ
    for channel, recv, data in events:
        if channel in COMPACT:
            key = COMPACT[channel][0]
        else:
            key = channel
        if key in inputs:
            try:
                u = decoders[in_type[channel]](data)
            except Exception:  # noqa: BLE001 - a damaged message is counted, not fatal
                errors += 1
                continue
            inputs[key].setdefault(u, recv)
            if channel == "ENCODERS":
                enc_bytes.setdefault(bytes(data), recv)
        elif channel == RELAY_CHANNEL:
            relay.append((bytes(data), recv))
        elif key in outputs:
            try:
                u = decoders[row_type[channel]](data)
            except Exception:  # noqa: BLE001
                errors += 1
                continue
            outputs[key].append((u, recv))

    def inside(t):
        return t0 <= t <= t1

    def match(row, pairs, sources):
        """Each output (key, recv) against the input with its key (sources: key -> recv); a second output of the same
        input (not expected) is left out: the first one is the latency."""
        seen = set()
        for key, recv in pairs:
            src = sources.get(key)
            if src is None:
                row.unmatched += 1
                continue
            if key in seen:
                continue
            seen.add(key)
            if inside(src):
                row.outputs += 1
                row.lat_us.append(recv - src)
                row.negative += recv < src
        row.missing = sum(1 for k, r in sources.items() if inside(r) and k not in seen)
        return row

    hop = match(Row("bare hop (" + RELAY_CHANNEL + ")", "ENCODERS"), relay, enc_bytes)
    rows = [match(Row(name, driver), outputs[name], inputs[driver]) for name, driver, _ in ROWS]
    return hop, rows, errors


def readLog(path, t0, t1):
    """The log's events (tools/pylib/mocart_log.py: its chunks unpacked), decoded with mocart's generated types
    (PYTHONPATH: build/lcmtypes/gen)."""
    import mocart
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools", "pylib"))
    from mocart_log import events as log_events
    from mocart_markers import header

    decoders = {}
    for name in set(INPUT_TYPES.values()) | {typ for _, _, typ in ROWS} | {typ for _, typ in COMPACT.values()}:
        t = getattr(mocart, name)
        fp = t._get_packed_fingerprint()

        def dec(data, t=t, fp=fp):
            if data[:8] != fp:
                raise ValueError("fingerprint")
            if t.__name__ in ("mocap_points_t", "markers_world_points_t"):
                return header(data)[0]  # the utime, without decoding every marker (a big log's worth)
            return t.decode(data).utime
        decoders[name] = dec
    wanted = set(INPUT_TYPES) | {n for n, _, _ in ROWS} | {RELAY_CHANNEL} | set(COMPACT)
    events = ((ev.channel, ev.timestamp, ev.data) for ev in log_events(path) if ev.channel in wanted)
    return analyse(events, t0, t1, decoders)


def fmt_us(v):
    return "-" if v != v else "{:,.0f}".format(v)


def fmt_ratio(a, b):
    return "-" if a != a or b != b or b <= 0 else "{:.2f}x".format(a / b)


def latencyTable(hop, rows, out):
    """Prints the table; returns the number of targets missed."""
    h = hop.stats()
    missed = 0
    out.write("latency (us, recorder receive stamps; targets: p50 <= {}x hop, p99 <= {}x hop, max < {:,} us)\n".format(
        P50_RATIO_TARGET, P99_RATIO_TARGET, MAX_TARGET_US))
    fmt = "{:<28} {:>7} {:>9} {:>8} {:>8} {:>9} {:>8} {:>8}  {}\n"
    out.write(fmt.format("row", "matched", "unmatched", "p50", "p99", "max", "p50/hop", "p99/hop", "verdict"))
    out.write(fmt.format(hop.name, h["n"], hop.unmatched, fmt_us(h["p50"]), fmt_us(h["p99"]), fmt_us(h["max"]),
                         "1.00x", "1.00x", "(the floor)"))
    for row in rows:
        s = row.stats()
        if s["n"] == 0:
            out.write(fmt.format(row.name, 0, row.unmatched, "-", "-", "-", "-", "-", "MISS (no poses)"))
            missed += 1
            continue
        why = []
        if not s["p50"] <= P50_RATIO_TARGET * h["p50"]:
            why.append("p50")
        if not s["p99"] <= P99_RATIO_TARGET * h["p99"]:
            why.append("p99")
        if not s["max"] < MAX_TARGET_US:
            why.append("max")
        verdict = "PASS" if not why else "MISS (" + ", ".join(why) + ")"
        missed += bool(why)
        out.write(fmt.format(row.name, s["n"], row.unmatched, fmt_us(s["p50"]), fmt_us(s["p99"]), fmt_us(s["max"]),
                             fmt_ratio(s["p50"], h["p50"]), fmt_ratio(s["p99"], h["p99"]), verdict))
    notes = []
    for r in [hop] + rows:
        if r.missing:
            notes.append("{}: {} input(s) in the window without an output".format(r.name, r.missing))
        if r.negative:
            notes.append("{}: {} output(s) stamped before their input".format(r.name, r.negative))
    for n in notes:
        out.write("  note: " + n + "\n")
    return missed


def readCpu(path):
    procs = {}
    with open(path) as f:
        for line in f:
            parts = line.split()
            if len(parts) != 5:
                continue
            role, name, pid, ticks, mono = parts
            procs[int(pid)] = (role, name, int(ticks), float(mono))
    return procs


def cpuTable(start, end, hz, out, result=None):
    """Prints each process's share of one core between the two samples; returns the number of targets missed.
    result (a dict), if given, receives the figures."""
    rows = []
    for pid, (role, name, t_a, m_a) in sorted(start.items(), key=lambda kv: (kv[1][0], kv[1][1])):
        if pid not in end:
            rows.append((role, name, pid, float("nan")))
            continue
        _, _, t_b, m_b = end[pid]
        rows.append((role, name, pid, 100.0 * (t_b - t_a) / hz / (m_b - m_a) if m_b > m_a else float("nan")))
    window = max((e[3] for e in end.values()), default=0) - max((s[3] for s in start.values()), default=0)
    out.write("cpu (% of one core over {:.1f} s, /proc/<pid>/stat utime+stime, {} ticks/s)\n".format(window, hz))
    fmt = "{:<10} {:<22} {:>8} {:>8}\n"
    out.write(fmt.format("role", "process", "pid", "cpu %"))
    total = 0.0
    order = {"pipeline": 0, "relay": 1, "view": 2, "other": 3}
    for role, name, pid, pct in sorted(rows, key=lambda r: (order.get(r[0], 3), r[1])):
        out.write(fmt.format(role, name, pid, "-" if pct != pct else "{:.2f}".format(pct)))
        if role == "pipeline" and pct == pct:
            total += pct
    n = sum(1 for r in rows if r[0] == "pipeline")
    ok = total < CPU_TARGET_PCT and n > 0
    out.write("estimator + drivers + recorder ({} processes): {:.2f} % of one core (target < {:.0f} %): {}\n".format(
        n, total, CPU_TARGET_PCT, "PASS" if ok else "MISS"))
    views = [pct for r, _, _, pct in rows if r == "view" and pct == pct]
    view_ok = all(v < VIEW_CPU_TARGET_PCT for v in views)
    for v in views:  # --view (issue 26)
        out.write("mocart-view: {:.2f} % of one core (target < {:.0f} %): {}\n".format(
            v, VIEW_CPU_TARGET_PCT, "PASS" if v < VIEW_CPU_TARGET_PCT else "MISS"))
    if result is not None:
        result["processes"] = [{"role": r, "name": nm, "pid": p, "cpu_pct": c} for r, nm, p, c in rows]
        result["pipeline_cpu_pct"] = total
        result["window_s"] = window
        if views:
            result["view_cpu_pct"] = views[0]
    return (0 if ok else 1) + (0 if view_ok else 1)


def selfTest():
    """The analysis on a tiny synthetic log whose percentiles are known."""
    failures = []

    def check(what, got, want):
        if got != want:
            failures.append("{}: got {!r}, expected {!r}".format(what, got, want))

    vals = list(range(1, 101))
    check("p50 of 1..100", percentile(vals, 50), 50)
    check("p99 of 1..100", percentile(vals, 99), 99)
    check("p100 of 1..100", percentile(vals, 100), 100)
    check("p50 of [7]", percentile([7], 50), 7)
    check("p99 of 1..10", percentile(list(range(1, 11)), 99), 10)

    # Synthetic log: 100 encoder messages at 10 ms (bytes "E<i>", utime i), received at 1e6 + 10000 i. The relay's
    # copy arrives i + 1 us later (hop 1..100 us); odom i + 101 us later; a mocap frame every 2nd encoder, whose foot
    # pose arrives 1000 us later. One odom pose has no input (unmatched); two encoder messages get no odom pose.
    # The window drops encoder 0.
    ev = []
    base = 1_000_000
    for i in range(100):
        t = base + 10000 * i
        ev.append(("ENCODERS", t, b"E%d" % i))
        ev.append((RELAY_CHANNEL, t + i + 1, b"E%d" % i))
        if i not in (50, 51):
            ev.append(("CART_POSE_ODOM", t + i + 101, b"P%d" % i))
        if i % 2 == 0:
            ev.append(("MOCAP", t + 5, b"M%d" % i))
            ev.append(("CART_POSE_FOOT", t + 1005, b"F%d" % i))
    ev.append(("CART_POSE_ODOM", base + 5, b"P999"))
    # The markers row from the compact channels (MOCAP_POINTS in, MARKERS_WORLD_POINTS out): frames 0, 4, ..., 96
    # (frames 2, 6, ... stay old-form MOCAP, without a markers output), each 2000 us after its input.
    for i in range(0, 100, 4):
        t = base + 10000 * i
        ev.remove(("MOCAP", t + 5, b"M%d" % i))
        ev.append(("MOCAP_POINTS", t + 5, b"M%d" % i))
        ev.append(("MARKERS_WORLD_POINTS", t + 2005, b"W%d" % i))
    ev.sort(key=lambda e: e[1])

    def utime(data):
        return int(data[1:])
    decoders = {name: utime for name in ("encoders_t", "mocap_frame_t", "cart_pose_t", "markers_world_t",
                                         "mocap_points_t", "markers_world_points_t")}
    hop, rows, errors = analyse(ev, base + 1, base + 10**9, decoders)
    check("decode errors", errors, 0)
    h = hop.stats()
    # hop over encoders 1..99: values 2..100 (99 values)
    check("hop n", h["n"], 99)
    check("hop p50", h["p50"], 51)   # rank ceil(49.5) = 50 -> 2 + 49
    check("hop p99", h["p99"], 100)  # rank ceil(98.01) = 99 -> the largest
    check("hop max", h["max"], 100)
    check("hop unmatched", hop.unmatched, 0)
    odom = rows[0].stats()
    check("odom n", odom["n"], 97)          # encoders 1..99 without 50, 51
    check("odom unmatched", rows[0].unmatched, 1)
    check("odom missing", rows[0].missing, 2)
    check("odom max", odom["max"], 200)
    check("odom p50", odom["p50"], 150)     # 97 values 102..200 without 151, 152: rank ceil(48.5) = 49 -> 150
    foot = [r for r in rows if r.name == "CART_POSE_FOOT"][0].stats()
    check("foot n", foot["n"], 50)          # frames 0, 2, ..., 98 (frame 0 is received at base + 5, inside)
    check("foot p99", foot["p99"], 1000)
    check("foot_raw n (none)", [r for r in rows if r.name == "CART_POSE_FOOT_RAW"][0].stats()["n"], 0)
    markers = [r for r in rows if r.name == "MARKERS_WORLD"][0]
    check("markers n (compact)", markers.stats()["n"], 25)
    check("markers max (compact)", markers.stats()["max"], 2000)
    check("markers missing (the old-form frames)", markers.missing, 25)

    class Sink:
        text = ""

        def write(self, s):
            self.text += s
    s = Sink()
    missed = latencyTable(hop, rows, s)
    # odom: p50 151 > 1.25 x 51, so MISS; foot MISS; the rows with no poses MISS: every row misses here
    check("rows missed", missed, 6)
    # CPU: 100 ticks/s; the estimator used 50 ticks in 10 s = 5 %, the recorder 30 = 3 %; a fake device 90 % (other)
    a = {1: ("pipeline", "mocart-estimator", 1000, 0.0), 2: ("pipeline", "mocart-record", 0, 0.0),
         3: ("other", "mocart-fake-serial", 0, 0.0)}
    b = {1: ("pipeline", "mocart-estimator", 1050, 10.0), 2: ("pipeline", "mocart-record", 30, 10.0),
         3: ("other", "mocart-fake-serial", 900, 10.0)}
    s = Sink()
    check("cpu missed", cpuTable(a, b, 100, s), 0)
    check("cpu sum line", "(2 processes): 8.00 %" in s.text, True)
    check("cpu other shown", "90.00" in s.text, True)
    if failures:
        for f in failures:
            print("self-test FAILED:", f)
        return 1
    print("self-test passed (percentiles, matching, unmatched/missing counts, compact channels, verdicts, CPU "
          "shares)")
    return 0


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log", nargs="?")
    ap.add_argument("--from-us", type=int, default=0, help="window start: inputs received before it are left out")
    ap.add_argument("--to-us", type=int, default=2**62, help="window end")
    ap.add_argument("--cpu-start", help="CPU sample at the start of the window (latency.sh writes it)")
    ap.add_argument("--cpu-end", help="CPU sample at the end of the window")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    ap.add_argument("--strict", action="store_true", help="exit 1 when a target is missed")
    ap.add_argument("--self-test", action="store_true", help="check the analysis on a synthetic log and exit")
    a = ap.parse_args(argv)
    if a.self_test:
        return selfTest()
    if not a.log:
        ap.error("a log is required (or --self-test)")
    if not os.path.isfile(a.log):
        print("latency.py: cannot read log '{}'".format(a.log), file=sys.stderr)
        return 3
    try:
        hop, rows, errors = readLog(a.log, a.from_us, a.to_us)
    except (IOError, OSError, ValueError) as e:
        print("latency.py: cannot read log '{}': {}".format(a.log, e), file=sys.stderr)
        return 3
    if not hop.lat_us and not any(r.lat_us or r.unmatched for r in rows) and not hop.missing:
        print("latency.py: '{}' holds no ENCODERS, MOCAP or pose events (not a mocart session log?)".format(a.log),
              file=sys.stderr)
        return 3
    if errors:
        print("  note: {} message(s) could not be decoded".format(errors))
    missed = latencyTable(hop, rows, sys.stdout)
    result = {"hop": hop.stats(), "rows": {r.name: dict(r.stats(), unmatched=r.unmatched, missing=r.missing)
                                           for r in rows}}
    if a.cpu_start and a.cpu_end:
        start, end = readCpu(a.cpu_start), readCpu(a.cpu_end)
        result["cpu"] = {}
        missed += cpuTable(start, end, os.sysconf("SC_CLK_TCK"), sys.stdout, result["cpu"])
    if a.json:
        with open(a.json, "w") as f:
            json.dump(result, f, indent=1)
    if missed:
        print("targets missed: {}".format(missed))
    return 1 if (a.strict and missed) else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
