"""What mocart-view computes, without the bus, the clock or the viewer (tests/unit/test_view.py).

`Decimator`: at most one update per key per period of display time, while every message is counted elsewhere;
`ellipse_xy`: the 2-sigma ellipse of a pose's x-y covariance; `heading_diff_deg`: one method's heading minus another's,
wrapped; `load_methods`: the registry's methods with their colours, from the channel table the build writes;
`health_rows` / `health_markdown`: mocart-top's judgement (its `Monitor.snapshot`) as rows with a severity each;
`Board`: the process and channel rows as boxes at places that do not move, coloured by severity.
"""
import json
import math

OK, WARN, BAD = 0, 1, 2  # as mocart-top's severities (tools/top/mocart_top.py)
LEVEL = {OK: "INFO", WARN: "WARN", BAD: "ERROR"}  # rerun's TextLog levels: ERROR shows red, WARN yellow
MARK = {OK: "ok", WARN: "WARNING", BAD: "ATTENTION"}
# The health board's colours by severity. Each is at least BOARD_APART in some channel from every method's registry
# colour (build/lcmtypes/gen/mocart_channels.json), from the markers' (0, 190, 200) and from one another, so a pixel
# within 25 of one (tests/integration/view.sh's tolerance) is not within 25 of another: the red darker than odom's
# (220, 40, 40), the green brighter than foot's (40, 160, 40), the yellow darker than the stance foot's (255, 210, 0)
# and fused_closed's (240, 160, 30): rerun writes a box's label in its colour, legible on the light theme too
# (tests/unit/test_view.py checks them apart).
BOARD_OK = (60, 220, 110)
BOARD_WARN = (190, 190, 0)
BOARD_BAD = (170, 0, 0)
BOARD_COLOUR = {OK: BOARD_OK, WARN: BOARD_WARN, BAD: BOARD_BAD}
BOARD_APART = 50


class Method:
    """One row of the registry's methods (core/include/mocart/core/registry.hpp), as mocart-channels --json writes it."""

    def __init__(self, row):
        self.name, self.channel, self.id = row["name"], row["channel"], int(row["id"])
        r, g, b = row["colour"]
        self.colour = (int(r), int(g), int(b))
        self.offline_only = bool(row["offline_only"])


def load_methods(path):
    """The methods of the channel table at `path` (build/lcmtypes/gen/mocart_channels.json), in report order: a list
    of Method. Raises OSError, or ValueError naming the file when it has no methods (built before they were in it)."""
    with open(path, encoding="utf-8") as f:
        try:
            rows = json.load(f)["methods"]
            methods = [Method(r) for r in rows]
        except (ValueError, KeyError, TypeError) as e:
            raise ValueError(f"{path}: no method table ({e}): rebuild (mocart-channels --json)") from e
    if not methods:
        raise ValueError(f"{path}: the method table is empty")
    return methods


class Decimator:
    """At most one update per key every 1/hz s of the time it is given (display time: receive time live, the
    messages' own stamps offline); `due(key, t)` says whether this one is shown. A stamp a little earlier than the last
    shown (several channels in one key, each in its own order) waits like any other; one more than `back_s` earlier
    (a new log file, the smoothed poses at the end of a log) shows at once and starts over."""

    def __init__(self, hz, back_s=1.0):
        if not hz > 0:
            raise ValueError(f"rate {hz}: must be > 0 Hz")
        self.period = 1.0 / hz
        self.back_s = back_s
        self.last = {}
        self.shown = {}

    def due(self, key, t):
        last = self.last.get(key)
        if last is not None and last - self.back_s <= t < last + self.period:
            return False
        # The next slot is a whole number of periods after the last one, so a steady stream is shown at exactly hz
        # (not at the input's rate rounded down to a multiple of the period).
        if last is not None and t >= last and t < last + 2 * self.period:
            self.last[key] = last + self.period
        else:
            self.last[key] = t
        self.shown[key] = self.shown.get(key, 0) + 1
        return True


def ellipse_xy(x, y, cov, sigmas=2.0, n=48):
    """The `sigmas`-sigma ellipse of the x-y block of a row-major 3x3 (x, y, yaw) covariance around (x, y): n + 1
    points (closed), or None when the method has no x-y model (NaN, negative or non-finite variances)."""
    sxx, sxy, syy = cov[0], cov[1], cov[4]
    if not all(math.isfinite(v) for v in (sxx, sxy, syy)) or sxx < 0 or syy < 0:
        return None
    # Eigen-decomposition of [[sxx, sxy], [sxy, syy]].
    tr, det = sxx + syy, sxx * syy - sxy * sxy
    disc = math.sqrt(max(tr * tr / 4 - det, 0.0))
    l1, l2 = tr / 2 + disc, max(tr / 2 - disc, 0.0)
    ang = 0.5 * math.atan2(2 * sxy, sxx - syy)
    a, b = sigmas * math.sqrt(max(l1, 0.0)), sigmas * math.sqrt(l2)
    ca, sa = math.cos(ang), math.sin(ang)
    pts = []
    for k in range(n + 1):
        t = 2 * math.pi * k / n
        u, v = a * math.cos(t), b * math.sin(t)
        pts.append((x + ca * u - sa * v, y + sa * u + ca * v))
    return pts


def wrap_pi(a):
    """An angle in [-pi, pi)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def heading_diff_deg(yaw_rad, ref_yaw_rad):
    """A method's heading minus the reference method's, deg in [-180, 180) (the yaws are unwrapped: whole turns of
    difference are not an error of heading), or NaN if either is not finite."""
    if not (math.isfinite(yaw_rad) and math.isfinite(ref_yaw_rad)):
        return float("nan")
    return math.degrees(wrap_pi(yaw_rad - ref_yaw_rad))


def reference_method(names, preferred=("fused", "gyro", "odom")):
    """The method the others' headings are compared with: the first of `preferred` that has poses, else the first."""
    for p in preferred:
        if p in names:
            return p
    return sorted(names)[0] if names else None


class Row:
    """One health row: kind (channel, process, recorder, pose), name, the text mocart-top shows, its severity."""

    def __init__(self, kind, name, text, severity):
        self.kind, self.name, self.text, self.severity = kind, name, text, severity

    def __repr__(self):
        return f"Row({self.kind}, {self.name}, {MARK[self.severity]}: {self.text})"


def health_rows(snap):
    """mocart-top's snapshot (Monitor.snapshot) as rows, each with the worst severity of its cells: the channels that
    are not healthy STATUS channels (those are the process rows), the processes, the recorder's lines, the poses."""
    rows = []
    for cells, sev in snap["channels"]:
        name, state = cells[0], cells[9]
        if name.startswith("STATUS_") and state == "ok":
            continue
        rows.append(Row("channel", name, f"{name} {state}, {cells[2]} msg/s (1 s), {cells[3]} (10 s), expect "
                        f"{cells[4]}, gaps {cells[5]}, back {cells[6]}, age {cells[7]} s", max(sev)))
    for cells, sev in snap["processes"]:
        rows.append(Row("process", cells[0], f"{cells[0]} {cells[2]} on {cells[1]}, pid {cells[3]}, in {cells[4]}, "
                        f"out {cells[5]}, err {cells[6]}, drops {cells[7]}, gaps {cells[8]}, restarts {cells[9]}, "
                        f"age {cells[11]} s", max(sev)))
    for k, (text, sev) in enumerate(snap["recorder"]):
        rows.append(Row("recorder", f"recorder{'' if k == 0 else k}", text.strip(), sev))
    for cells, sev in snap["poses"]:
        rows.append(Row("pose", cells[0], f"{cells[0]} x {cells[1]} y {cells[2]} m, yaw {cells[3]} deg, "
                        f"{cells[4]} m/s, valid {cells[7]}, stale {cells[9]}", max(sev)))
    return rows


def verdict(snap):
    """mocart-top's verdict line's severity and counts: (severity, attention, warnings)."""
    bad = sum(1 for s, _ in snap["issues"] if s == BAD)
    warn = sum(1 for s, _ in snap["issues"] if s == WARN)
    return (BAD if bad else WARN if warn else OK), bad, warn


def health_markdown(snap, rows, header=""):
    """The rows as a markdown document (rerun's TextDocument): the verdict, every ATTENTION / WARNING line, then one
    table per kind with the state first."""
    sev, bad, warn = verdict(snap)
    out = [header] if header else []
    out.append(f"**verdict: {'attention needed' if bad else 'ok'}** ({bad} attention, {warn} warning(s))")
    out.append("")
    for s, text in snap["issues"]:
        if s in (BAD, WARN):
            out.append(f"- **{MARK[s]}**: {text}")
    for kind in ("process", "channel", "recorder", "pose"):
        mine = [r for r in rows if r.kind == kind]
        if not mine:
            continue
        out += ["", f"| {kind} | state | |", "|---|---|---|"]
        for r in mine:
            out.append(f"| {r.name} | {'**' + MARK[r.severity] + '**' if r.severity else 'ok'} | "
                       f"{r.text.replace('|', '/')} |")
    return "\n".join(out) + "\n"


class Changes:
    """Which rows' severity changed since the last call (a row first seen counts as a change unless it is ok): the
    transitions the viewer's health log shows, so a row that turns red is one red line, not one per second."""

    def __init__(self):
        self.last = {}

    def update(self, rows):
        out = []
        seen = set()
        for r in rows:
            key = (r.kind, r.name)
            seen.add(key)
            before = self.last.get(key)
            if before != r.severity and not (before is None and r.severity == OK):
                out.append(r)
            self.last[key] = r.severity
        for key in [k for k in self.last if k not in seen]:
            del self.last[key]
        return out


class Board:
    """The health board: one box per process row and channel row, at a place of its own from the first time the row is
    seen on, so no row moves when another appears or goes: the processes down the first column, the channels row by row
    in the other `columns - 1`. A row that goes (a STATUS channel healthy again) leaves its place empty and gets it back
    when it returns. Places are cell centres, `CELL_W` x `CELL_H` apart, y down (a 2D view's axes)."""

    CELL_W, CELL_H = 6.0, 1.0  # a box over its label (rerun writes it under the box, as wide as the box)
    KINDS = ("process", "channel")
    LINES = 8  # the lines the view shows whole (the blueprint's bounds): 8 processes, 16 channels

    def __init__(self, columns=3):
        if columns < 2:
            raise ValueError(f"{columns} columns: the board needs one for the processes and one for the channels")
        self.columns = columns
        self.slots = {}  # (kind, name) -> (column, line)
        self.taken = {kind: 0 for kind in self.KINDS}

    def place(self, kind, name):
        key = (kind, name)
        slot = self.slots.get(key)
        if slot is None:
            k = self.taken[kind]
            self.taken[kind] = k + 1
            per_line = self.columns - 1
            slot = self.slots[key] = (0, k) if kind == "process" else (1 + k % per_line, k // per_line)
        return slot

    def bounds(self, lines=None):
        """The board's part of the plane, (x_min, x_max), (y_min, y_max): every cell of `lines` lines (LINES) whole,
        with the last line's label."""
        lines = self.LINES if lines is None else lines
        return ((-0.5 * self.CELL_W, (self.columns - 0.5) * self.CELL_W),
                (-0.5 * self.CELL_H, (lines - 0.5) * self.CELL_H + 0.5 * self.CELL_H))

    def boxes(self, rows):
        """The process and channel rows as (name, (x, y) centre, colour, severity), in the order given; every other
        kind left out."""
        out = []
        for r in rows:
            if r.kind not in self.KINDS:
                continue
            col, line = self.place(r.kind, r.name)
            out.append((r.name, (col * self.CELL_W, line * self.CELL_H), BOARD_COLOUR[r.severity], r.severity))
        return out


# The series of the plots that come once a second per process (STATUS_*) and from the recorder (RECORDER_STATUS): each
# process's counters are one entity with these series (rerun's multi-series Scalars, named by SeriesLines), its rates
# another: a chunk each per send instead of one per counter per message (tests/integration/view.sh: the page kept up).
STATUS_SERIES = ("errors", "drops", "seq_gaps", "restarts")
RATE_SERIES = ("in", "out")
RECORDER_SERIES = ("queued_messages", "queued_MiB", "cap_drops", "kernel_drops", "unwritten", "write_errors",
                   "seq_gaps")


def status_values(m, counters):
    """A STATUS message's plotted counters, in STATUS_SERIES order (`counters`: mocart_bus.counters(m))."""
    return [float(m.errors), float(m.drops), float(m.seq_gaps), float(counters.get("restarts", 0))]


def status_rates(prev, utime, messages_in, messages_out):
    """Messages in and out per second since the process's previous STATUS (prev: (utime, in, out)), RATE_SERIES order;
    None for the first, or one not later than the previous (a restart's counters start again: 0, not negative)."""
    if not prev or utime <= prev[0]:
        return None
    dt = (utime - prev[0]) / 1e6
    return [max(messages_in - prev[1], 0) / dt, max(messages_out - prev[2], 0) / dt]


def recorder_values(m):
    """RECORDER_STATUS's plotted values, in RECORDER_SERIES order."""
    return [float(m.queued_messages), m.queued_bytes / 2**20, float(m.cap_drops), float(m.kernel_drops),
            float(m.unwritten), float(m.write_errors), float(sum(g for g in m.channel_seq_gaps if g > 0))]


class Rows:
    """Rows of several series per entity (a fixed number per entity: rerun takes an entity's scalars to have the same
    dimension at every time), kept until `take`: one send (rr.send_columns) per entity per take, whatever the rows."""

    def __init__(self):
        self.width = {}  # entity -> its number of series
        self.pending = {}  # entity -> (times, rows)

    def add(self, entity, t, values):
        """One row at time t (s). True the first time the entity is seen (its series' names are to be logged). A row
        of another width than the entity's first is refused (ValueError): a plot's series never change."""
        first = entity not in self.width
        n = self.width.setdefault(entity, len(values))
        if len(values) != n:
            raise ValueError(f"{entity}: {len(values)} values, its series are {n}")
        times, rows = self.pending.setdefault(entity, ([], []))
        times.append(t)
        rows.append(list(values))
        return first

    def take(self):
        """[(entity, times, rows)] of every entity with rows since the last take, in the order first seen; emptied."""
        out = [(e, ts, rs) for e, (ts, rs) in self.pending.items() if ts]
        self.pending = {}
        return out
