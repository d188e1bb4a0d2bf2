"""mocart-view: a live 3D web view of a session, or of a recorded one (docs/tools.md, mocart-view).

Joins the LCM bus (or reads a log, a session folder's logs, or a recording it saved) and shows it in rerun's web
viewer: every method's path in its registry colour with its current pose and 2-sigma ellipse, the ground truth, the
world-frame markers with labels, the stance foot, fiducials; beside it speed per method, heading difference between
methods, vibration, the recorder's queue and losses, each process's STATUS counters, and mocart-top's health rows (a
board of coloured boxes, a document, a log of their changes).
Every message is counted; what is drawn is decimated (--hz). What it showed is saved as a rerun recording (.rrd).
"""
import argparse
import glob
import math
import os
import signal
import struct
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tools", "top"))
sys.path.insert(0, os.path.join(ROOT, "tools", "pylib"))
import mocart_bus  # noqa: E402
import mocart_markers  # noqa: E402
import view_logic as vl  # noqa: E402
import view_web  # noqa: E402

EXIT_OK, EXIT_RUNTIME, EXIT_USAGE, EXIT_INPUT = 0, 1, 2, 3  # docs/tools.md, Exit codes
QUEUE_CAPACITY = 100000  # as mocart-top: LCM holds this many for the handler instead of dropping the newest
MARKER_COLOUR = (0, 190, 200)     # the subject's markers (no method's colour: core/include/mocart/core/registry.hpp)
STANCE_COLOUR = (255, 210, 0)     # the stance foot's markers
FIDUCIAL_COLOUR = (255, 0, 255)   # markers fixed in the world (fiducials FID_*, check markers STILL_*)
SURVEY_COLOUR = (120, 0, 120)     # the survey's positions of them
TRUTH_COLOUR = (60, 60, 60)       # the simulation's ground truth
MARKER_BASES = ("MARKERS_WORLD", "MARKERS_WORLD_SMOOTHED")  # drawn, in either form (tools/pylib/mocart_markers.py)
FIXED_PREFIXES = ("FID_", "STILL_")
# Sizes on the screen, not in the world (rerun: a negative radius is in UI points): a 110 m loop seen whole still shows
# its paths and markers, a close look does not hide the cart under them.
PATH_RADIUS, ELLIPSE_RADIUS = -1.5, -1.0
MARKER_RADIUS, STANCE_RADIUS, FIXED_RADIUS = -3.0, -5.0, -4.0
STANCE = {1: "left", 2: "right", 3: "both"}
DRAIN_HZ = 30.0  # live: the bus read at most this often (everything waiting each time), the display rate
# Live, the layout is sent again this often (as the default: a layout the operator changed stays): the data server
# sends a browser that joins late the newest first, the layout logged at the start last of all, and until it comes
# the viewer shows a layout of its own making (a page opened again 35 s into a session, two compilers beside: for the
# 54 s the test waited).
BLUEPRINT_EVERY_S = 5.0
SLOW_HZ = 10.0  # paths and plots: 10 points a second is a path point every 13 cm at walking speed
# Paths, plots and the counts table are sent this often (every sample kept, as columns): the web viewer takes in a
# bounded time of data each frame, a chunk per entity per send, and a page with software rendering on a loaded 2-core
# machine took in 8-12 chunks a second (docs/tools.md, mocart-view: "A page that keeps up").
BATCH_S = 20.0
# Live, the scene's frames are sent this often (offline every BATCH_S): rerun's batcher sends what is logged once a
# second (RERUN_FLUSH_TICK_SECS, main), so the page sees them as soon as before, a chunk an entity a send as before.
SCENE_SEND_S = 1.0
# The health board's boxes: 92 % of a cell's width, 40 % of its height (rerun writes the label under the box), filled:
# rerun's 2D boxes are outlines, and an outline as thick as half the box's height, around a box half as high, covers
# it whole.
BOARD_HALF = (0.46 * vl.Board.CELL_W, 0.2 * vl.Board.CELL_H)
BOARD_LINE = BOARD_HALF[1] / 2


def packed(colours):
    """(r, g, b) colours as rerun's packed 0xRRGGBBAA, opaque."""
    return np.array([(r << 24) | (g << 16) | (b << 8) | 0xFF for r, g, b in colours], dtype=np.uint32)


def uniform(colours, radius):
    """A style's colours (packed) and one radius for each (Scene.style)."""
    return {"colors": packed(colours), "radii": np.full(len(colours), radius, np.float32)}


# _markers' kinds of marker: world-fixed, the stance foot's, the subject's others
MARKER_KIND_COLOURS = packed([FIDUCIAL_COLOUR, STANCE_COLOUR, MARKER_COLOUR])
MARKER_KIND_RADII = np.array([FIXED_RADIUS, STANCE_RADIUS, MARKER_RADIUS], dtype=np.float32)


class Scene:
    """The 3D scene's entities drawn at `hz` (the poses, the markers, the ellipses): each frame kept (`add`) and an
    entity's frames sent together (`send`: one rr.send_columns, one chunk) every `every_s` of display time, as rerun
    component batches made straight from arrays. A log call per frame, of an archetype built from Python lists, took
    most of the view's CPU (bench/README.md, mocart-view). Every frame carries its labels, colours and sizes (a page
    that joins late draws whichever it gets first); `style(key, make)` builds them once per key (make(): a dict of
    fields) and keeps the last MAX_STYLES."""

    MAX_STYLES = 1024
    KINDS = {"positions": "Position3DBatch", "origins": "Position3DBatch", "vectors": "Vector3DBatch",
             "strips": "LineStrip3DBatch", "labels": "TextBatch", "colors": "ColorBatch", "radii": "RadiusBatch"}

    def __init__(self, rr, every_s, clock=time.time):
        self.rr, self.clock = rr, clock
        self.sending = vl.Decimator(1.0 / every_s)
        self.styles = {}
        self.descriptors = {}
        self.frames = {}  # entity -> [archetype, [times, s], [log_time: wall clock, s], [rows: (own, style)]]

    def style(self, key, make):
        got = self.styles.get(key)
        if got is None:
            if len(self.styles) >= self.MAX_STYLES:
                del self.styles[next(iter(self.styles))]
            got = self.styles[key] = make()
        return got

    def add(self, entity, archetype, utime, fields, style):
        """One frame of `entity` at utime (us): its own fields (arrays: the first one's length is the frame's count
        of instances) and its style's."""
        f = self.frames.get(entity)
        if f is None:
            f = self.frames[entity] = [archetype, [], [], []]
        f[1].append(utime / 1e6)
        f[2].append(self.clock())  # log_time, as rr.log gives each row: when the view made it
        f[3].append((fields, style))

    def tick(self, now):
        if self.sending.due("send", now):
            self.send()

    def send(self):
        """Every entity's frames since the last send, one rr.send_columns an entity."""
        for entity, (archetype, times, log_times, rows) in self.frames.items():
            if not times:
                continue
            lengths = [len(next(iter(own.values()))) for own, _ in rows]
            columns = [self._column(archetype, field, [own[field] for own, _ in rows], lengths) for field in rows[0][0]]
            columns += [self._column(archetype, field, [st[field] for _, st in rows], lengths) for field in rows[0][1]]
            self.rr.send_columns(entity, indexes=[self.rr.TimeColumn("time", timestamp=times),
                                                  self.rr.TimeColumn("log_time", timestamp=log_times)],
                                 columns=columns)
            for c in (times, log_times, rows):
                c.clear()

    def _column(self, archetype, field, values, lengths):
        d = self.descriptors.get((archetype, field))
        if d is None:
            d = self.descriptors[(archetype, field)] = getattr(getattr(self.rr, archetype), "descriptor_" + field)()
        flat = np.concatenate(values) if isinstance(values[0], np.ndarray) else [v for vs in values for v in vs]
        return getattr(self.rr.components, self.KINDS[field])(flat).described(d).partition(lengths)


def utime_of(data):
    """utime (bytes 8-16, after the fingerprint: every mocart type starts with it), None if too short."""
    return struct.unpack_from(">q", data, 8)[0] if len(data) >= 16 else None


def foot_labels(config_path):
    """The foot marker labels (estimator.foot.left_markers / right_markers) of a session file, else of
    config/session.yaml (the defaults' one place)."""
    import yaml
    left, right = [], []
    for path in [config_path] if config_path else [os.path.join(ROOT, "config", "session.yaml")]:
        try:
            with open(path, encoding="utf-8") as f:
                doc = yaml.safe_load(f) or {}
        except OSError:
            continue
        foot = ((doc.get("estimator") or {}).get("foot") or {})
        left, right = list(foot.get("left_markers") or []), list(foot.get("right_markers") or [])
    return set(left), set(right)


def read_survey(path):
    """label, x, y, z rows of a survey CSV (fiducials.survey_file): [(label, (x, y, z))]."""
    out = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            p = [s.strip() for s in line.split(",")]
            if len(p) < 4 or p[0].startswith("#") or p[0] == "label":
                continue
            try:
                out.append((p[0], (float(p[1]), float(p[2]), float(p[3]))))
            except ValueError:
                continue
    return out


class Buffer:
    """Samples of one time series or path, sent as one column (rr.send_columns) or one strip a second: a call per
    sample would cost more than the budget (a log call is ~0.1-0.2 ms of CPU here)."""

    def __init__(self):
        self.times, self.values = [], []

    def add(self, t, v):
        self.times.append(t)
        self.values.append(v)

    def take(self):
        out = (self.times, self.values)
        self.times, self.values = [], []
        return out


class View:
    """Everything mocart-view draws, fed message by message (`feed`) with a display time (receive time live, each
    message's own utime offline), then `tick` once a loop. `rr` is the rerun module (or a stand-in: the unit tests).

    The live methods, MARKERS_WORLD and GROUND_TRUTH are one group, drawn together at `hz` (one entity for the poses,
    one for the ellipses, one for the markers); the offline-only methods and MARKERS_WORLD_SMOOTHED (at the end of a
    log, each over the whole session) each on their own. Paths and plots are sampled at 10 Hz, STATUS and
    RECORDER_STATUS (1 Hz) every one, and all of them sent as columns every `batch_s` (BATCH_S)."""

    def __init__(self, rr, monitor, methods, types, hz=30.0, feet=(set(), set()), live=True, batch_s=BATCH_S):
        self.rr, self.monitor, self.types = rr, monitor, types
        self.methods = {m.channel: m for m in methods}
        self.live_methods = [m for m in methods if not m.offline_only]
        # MARKERS_WORLD in either form: MARKERS_WORLD_POINTS (labels on MARKERS_WORLD_LAYOUT) or the old one
        self.group = {m.channel for m in self.live_methods} | {"MARKERS_WORLD", "MARKERS_WORLD_POINTS", "GROUND_TRUTH"}
        self.markers_in = mocart_markers.MarkerFrames(MARKER_BASES)
        self.fast = vl.Decimator(hz)
        self.slow = vl.Decimator(min(SLOW_HZ, hz))
        self.second = vl.Decimator(1.0)
        self.batch = vl.Decimator(1.0 / batch_s)
        self.live = live
        self.left, self.right = feet
        self.routes = {}  # channel -> how feed treats it (_route)
        self.pending = {}  # channel of the group -> bytes of its newest undrawn message
        self.group_t = None
        self.series = {}  # plot entity -> Buffer
        self.rows = vl.Rows()  # STATUS and RECORDER_STATUS plots: several series an entity, sent once a second
        self.paths = {}  # path entity -> (Buffer, colour, last point sent)
        self.poses = {}  # method name -> its last cart_pose_t
        self.status_prev = {}  # process -> (utime, messages_in, messages_out)
        self.stance = 0
        self.gt_stance = None
        self.changes = vl.Changes()
        self.board = vl.Board()
        self.board_sent = None  # the boxes last logged
        self.decode_errors = {}
        self.drawn = {}  # channel -> messages drawn
        self.last_utime = None
        self.frame_utime = 0  # the scene frame's time: the last valid one _time set, as rr.set_time was for a log call
        self.smoothed_markers = False
        self.scene = Scene(rr, every_s=SCENE_SEND_S if live else batch_s)
        self.bad_datagrams = 0  # the live reader's: not LCM's, or fragments missing
        self.skipped_bytes = 0  # a log's bytes that were not events

    # ---- input ----

    def feed(self, channel, data, now):
        """One message at display time `now` (s): counted and judged by mocart-top's Monitor, drawn when due."""
        self.monitor.feed(channel, data, now)
        route = self.routes.get(channel)
        if route is None:
            route = self.routes[channel] = self._route(channel)
        if route == "skip":
            return
        if route == "now":
            self._draw(channel, data)
            return
        if route == "layout":
            self.markers_in.feed(channel, data)  # at once, never decimated: the frames after it need it
            return
        t = now
        if not self.live:  # offline the log's smoothed channels come last: each message at its own instant
            u = utime_of(data)
            t = u / 1e6 if u is not None else now
        if route == "group":
            self.pending[channel] = data
            self.group_t = t
            if self.fast.due("group", t):
                self._draw_group(slow=self.slow.due("group", t))
        elif route == "slow":
            if self.slow.due(channel, t):
                self._draw(channel, data)
        elif self.fast.due(channel, t):
            self._draw(channel, data, slow=self.slow.due(channel, t))

    def _route(self, channel):
        """How feed treats a channel's messages (worked out once a channel: feed sees thousands a second)."""
        if channel == "RECORDER_STATUS" or channel.startswith(mocart_bus.STATUS_PREFIX):
            return "now"  # 1 Hz: every one
        base, kind = mocart_markers.base_channel(channel)
        if kind == "layout" and base in MARKER_BASES:
            return "layout"
        if channel in self.group:
            return "group"
        if channel.startswith("VIBRATION"):
            return "slow"
        if channel in self.methods or channel.startswith("MARKERS_WORLD"):
            return "fast"
        return "skip"

    def recorder_absent(self):
        """A log that mocart-record did not write (mocart-simlog's, an import): the recorder's RECORDER_STATUS is not
        expected in it, so its absence is no ATTENTION (on a live bus it is: nothing records)."""
        for spec in self.monitor.specs.values():
            if spec.publisher == "mocart-record":
                spec.always = False

    def tick(self, now):
        """Once a loop: the scene's frames when due; once a second of display time the buffered paths and plots,
        and the health rows."""
        self.scene.tick(now)
        if self.second.due("second", now):
            batch = self.batch.due("batch", now)
            self.draw_health(now, summary=batch)
            if batch:
                self.send_buffers()

    def _decode(self, channel, data):
        spec = find_spec(self.monitor, channel)
        try:
            m = self.types[spec.type_name].decode(data)
        except Exception:  # counted and shown (view counts); mocart-top's Monitor counts it as undecodable too
            self.decode_errors[channel] = self.decode_errors.get(channel, 0) + 1
            return None
        self.drawn[channel] = self.drawn.get(channel, 0) + 1
        return m

    def _decode_markers(self, channel, data):
        """A world-markers message of either form as a mocart_markers.MarkerFrame (its markers with their labels),
        None if it does not decode or its layout has not come (counted by the reader: view counts)."""
        frames = self.markers_in.feed(channel, data)
        if not frames:
            return None  # held for its layout, or refused: the reader counts both (markers_in.losses())
        self.drawn[channel] = self.drawn.get(channel, 0) + 1
        return frames[-1]

    def _time(self, utime):
        if utime is not None and utime > 0:
            self.last_utime = utime if self.last_utime is None else max(self.last_utime, utime)
            self.frame_utime = utime
            self.rr.set_time("time", timestamp=utime / 1e6)

    # ---- buffers ----

    def _sample(self, path, name, colour, utime, value):
        b = self.series.get(path)
        if b is None:
            b = self.series[path] = Buffer()
            self.rr.log(path, self.rr.SeriesLines(colors=[colour], names=[name], widths=[1.5]), static=True)
        b.add(utime / 1e6, value)

    def _send_series(self, path, b):
        ts, vs = b.take()
        if ts:
            self.rr.send_columns(path, indexes=[self.rr.TimeColumn("time", timestamp=ts)],
                                 columns=self.rr.Scalars.columns(scalars=vs))

    def _path_point(self, path, colour, utime, point):
        entry = self.paths.get(path)
        if entry is None:
            entry = self.paths[path] = [Buffer(), colour, None]
        entry[0].add(utime, point)

    def _send_path(self, path, entry):
        """The points since the last strip as one strip (joined to the last one), at the time of its last point: the
        blueprint shows every strip up to the time cursor, so the path grows and scrubs with the timeline."""
        ts, pts = entry[0].take()
        if not ts:
            return
        strip = ([entry[2]] if entry[2] is not None else []) + pts
        entry[2] = pts[-1]
        if len(strip) >= 2:
            self._time(ts[-1])
            self.rr.log(path, self.rr.LineStrips3D([strip], colors=[entry[1]], radii=PATH_RADIUS))

    def send_buffers(self):
        """Every path's and plot's samples since the last send, and the counts table (the last one sent is every
        message's count: flush sends it once more at the end)."""
        for path, b in self.series.items():
            self._send_series(path, b)
        for entity, ts, rows in self.rows.take():
            self.rr.send_columns(entity, indexes=[self.rr.TimeColumn("time", timestamp=ts)],
                                 columns=self.rr.Scalars.columns(scalars=rows))
        if self.last_utime is not None:
            self.rr.set_time("time", timestamp=self.last_utime / 1e6)
        self.rr.log("view/counts", self.rr.TextDocument(
            counts_markdown(self.counts(), self.drawn, self.decode_errors, self.monitor.own_drops, self.bad_datagrams,
                            self.skipped_bytes, self.markers_in.losses()), media_type="text/markdown"))
        for path, entry in self.paths.items():
            self._send_path(path, entry)

    # ---- drawing ----

    def _draw_group(self, slow):
        """The live methods' poses and ellipses, the ground truth and MARKERS_WORLD, at the newest of each."""
        got = {}
        for ch in list(self.pending):
            if ch == "GROUND_TRUTH" and not slow:
                continue  # the truth's pose at the path's rate: its message carries every marker, costly to decode
            data = self.pending.pop(ch)
            if ch in ("MARKERS_WORLD", "MARKERS_WORLD_POINTS"):
                m = self._decode_markers(ch, data)
                ch = "MARKERS_WORLD"
            else:
                m = self._decode(ch, data)
            if m is not None:
                got[ch] = m
        if not got:
            return
        self._time(max(m.utime for m in got.values()))
        gt = got.get("GROUND_TRUTH")
        if gt is not None:
            if gt.stance in (1, 2, 3):
                self.gt_stance = gt.stance
            self.truth = gt
        for meth in self.live_methods:
            m = got.get(meth.channel)
            if m is not None and math.isfinite(m.x_m) and math.isfinite(m.y_m):
                self.poses[meth.name] = m
                if slow:
                    self._method_samples(meth, m)
        if gt is not None and slow:
            self._path_point("world/ground_truth/path", TRUTH_COLOUR, gt.utime, (gt.x_m, gt.y_m, 0.0))
            self._sample("plots/speed/ground_truth", "ground truth", TRUTH_COLOUR, gt.utime, gt.forward_speed_mps)
        if any(meth.channel in got for meth in self.live_methods) or gt is not None:
            self._draw_poses(ellipses=slow)
        if "MARKERS_WORLD" in got:
            self._markers(got["MARKERS_WORLD"], smoothed=False)

    def _method_samples(self, meth, m):
        self._path_point(f"world/methods/{meth.name}/path", meth.colour, m.utime, (m.x_m, m.y_m, 0.0))
        self._sample(f"plots/speed/{meth.name}", meth.name, meth.colour, m.utime, m.forward_speed_mps)
        ref = vl.reference_method([n for n in self.poses if not self._offline(n)])
        if ref and ref != meth.name and ref in self.poses:
            d = vl.heading_diff_deg(m.yaw_rad, self.poses[ref].yaw_rad)
            if math.isfinite(d):
                self._sample(f"plots/heading_diff/{meth.name}", f"{meth.name} - {ref}", meth.colour, m.utime, d)

    def _offline(self, name):
        return any(m.name == name and m.offline_only for m in self.methods.values())

    def _draw_poses(self, ellipses=True):
        """One arrow per live method (0.6 m along its heading) and the ground truth; one ellipse per method with an
        x-y covariance (at the paths' rate: it changes slowly)."""
        names, colours, x, y, yaw, strips, scolours = [], [], [], [], [], [], []
        for meth in self.live_methods:
            m = self.poses.get(meth.name)
            if m is None:
                continue
            names.append(meth.name)
            colours.append(meth.colour)
            x.append(m.x_m)
            y.append(m.y_m)
            yaw.append(m.yaw_rad if math.isfinite(m.yaw_rad) else 0.0)
            if ellipses:
                e = vl.ellipse_xy(m.x_m, m.y_m, list(m.covariance))
                if e is not None:
                    strips.append(np.array([(px, py, 0.0) for px, py in e], dtype=np.float32))
                    scolours.append(meth.colour)
        gt = getattr(self, "truth", None)
        if gt is not None:
            names.append("truth")
            colours.append(TRUTH_COLOUR)
            x.append(gt.x_m)
            y.append(gt.y_m)
            yaw.append(gt.yaw_rad)
        zero = np.zeros(len(x))
        origins = np.column_stack((x, y, zero)).astype(np.float32)
        yaw = np.asarray(yaw)
        vectors = np.column_stack((0.6 * np.cos(yaw), 0.6 * np.sin(yaw), zero)).astype(np.float32)
        # Labels and colours with every frame (a page that joins late gets the newest first: arrows without them
        # would be drawn in the viewer's own), built once for these methods.
        style = self.scene.style(("poses",) + tuple(names), lambda: dict(uniform(colours, 0.025), labels=names))
        self.scene.add("world/poses", "Arrows3D", self.frame_utime, {"origins": origins, "vectors": vectors}, style)
        if ellipses:
            style = self.scene.style(("ellipses",) + tuple(scolours), lambda: uniform(scolours, ELLIPSE_RADIUS))
            self.scene.add("world/ellipses", "LineStrips3D", self.frame_utime, {"strips": strips}, style)

    def _draw(self, channel, data, slow=False):
        markers = channel.startswith("MARKERS_WORLD")
        m = self._decode_markers(channel, data) if markers else self._decode(channel, data)
        if m is None:
            return
        self._time(m.utime)
        if channel in self.methods:  # an offline-only method: its own entities
            self._offline_pose(self.methods[channel], m, slow)
        elif markers:
            self._markers(m, smoothed=m.channel == "MARKERS_WORLD_SMOOTHED")
        elif channel.startswith("VIBRATION"):
            self._vibration(m, smoothed=channel.endswith("_SMOOTHED"))
        elif channel == "RECORDER_STATUS":
            self._recorder(m)
        else:
            self._status(mocart_bus.status_name(channel), m)

    def _offline_pose(self, meth, m, slow):
        if not (math.isfinite(m.x_m) and math.isfinite(m.y_m)):
            return
        base = f"world/methods/{meth.name}"
        if slow:
            self._path_point(f"{base}/path", meth.colour, m.utime, (m.x_m, m.y_m, 0.0))
            self._sample(f"plots/speed/{meth.name}", meth.name, meth.colour, m.utime, m.forward_speed_mps)
        yaw = m.yaw_rad if math.isfinite(m.yaw_rad) else 0.0
        style = self.scene.style(("pose", meth.name), lambda: dict(uniform([meth.colour], 0.025), labels=[meth.name]))
        self.scene.add(f"{base}/pose", "Arrows3D", self.frame_utime, {
            "origins": np.array([(m.x_m, m.y_m, 0.0)], dtype=np.float32),
            "vectors": np.array([(0.6 * math.cos(yaw), 0.6 * math.sin(yaw), 0.0)], dtype=np.float32)}, style)
        e = vl.ellipse_xy(m.x_m, m.y_m, list(m.covariance))
        if e is not None:
            style = self.scene.style(("ellipse", meth.name), lambda: uniform([meth.colour], ELLIPSE_RADIUS))
            self.scene.add(f"{base}/ellipse", "LineStrips3D", self.frame_utime,
                           {"strips": [np.array([(px, py, 0.0) for px, py in e], dtype=np.float32)]}, style)

    def _markers(self, m, smoothed):
        """Every visible marker, labelled: the subject's, the stance foot's (larger, gold), the world-fixed ones."""
        x, y, z, vis, _ = m.columns()
        pts = np.column_stack((x, y, z))
        shown = np.isfinite(pts).all(axis=1) & np.asarray(vis, dtype=bool)
        st = self.gt_stance or self.stance
        feet = (st in (1, 3), st in (2, 3))
        layout = m.layout_id if m.compact else tuple(m.labels)
        if smoothed:
            self.smoothed_markers = True
        entity = "world/markers_smoothed" if smoothed else "world/markers"
        # Labels, colours and sizes with every frame (a page that joins late draws whichever frame it gets first),
        # kept per layout, stance and markers shown: building them costs more than the positions.
        style = self.scene.style((entity, layout, feet, shown.tobytes()),
                                 lambda: self._marker_style(m.labels, feet, shown))
        self.scene.add(entity, "Points3D", self.frame_utime, {"positions": pts[shown].astype(np.float32)}, style)

    def _marker_style(self, labels, feet, shown):
        """The shown markers' labels, colours and radii: the world-fixed ones (FID_, STILL_) apart, the stance foot's
        (feet: left, right in stance) larger and gold, the others the markers' colour."""
        left, right = feet
        kinds = [0 if k.startswith(FIXED_PREFIXES) else 1 if (left and k in self.left) or (right and k in self.right)
                 else 2 for k in labels]
        kinds = np.asarray(kinds, dtype=np.intp)[shown]
        return {"labels": [k for k, s in zip(labels, shown) if s],
                "colors": MARKER_KIND_COLOURS[kinds], "radii": MARKER_KIND_RADII[kinds]}

    def _vibration(self, m, smoothed):
        tag = "smoothed" if smoothed else "live"
        for k, axis in enumerate("xyz"):
            self._sample(f"plots/vibration/{tag}_{axis}_mm", f"{tag} {axis} (mm)", AXIS_COLOURS[k], m.utime,
                         m.offset_m[k] * 1e3 if m.valid else float("nan"))

    def _recorder(self, m):
        self._row("plots/recorder", "recorder", vl.RECORDER_SERIES, m.utime, vl.recorder_values(m))

    def _status(self, name, m):
        c = mocart_bus.counters(m)
        if "stance_foot" in c:
            self.stance = int(c["stance_foot"])
        self._row(f"plots/status/{name}", name, vl.STATUS_SERIES, m.utime, vl.status_values(m, c))
        prev = self.status_prev.get(name)
        self.status_prev[name] = (m.utime, m.messages_in, m.messages_out)
        rates = vl.status_rates(prev, m.utime, m.messages_in, m.messages_out)
        if rates is not None:
            self._row(f"plots/status_rates/{name}", name, vl.RATE_SERIES, m.utime, rates)

    def _row(self, entity, who, series, utime, values):
        """One row of an entity's series (sent with the others once a second: send_buffers); their names logged the
        first time (static: "gyro drops", ...)."""
        if self.rows.add(entity, utime / 1e6, values):
            self.rr.log(entity, self.rr.SeriesLines(names=[f"{who} {k}" for k in series]), static=True)

    def draw_health(self, now, summary=True):
        """mocart-top's rows at `now`: a line in the health log per row whose state changed, the board when a box
        changed, the document then too or when `summary` (every BATCH_S: its rates and ages), and a row of the count
        of attention lines (sent with the plots). Each log is a chunk for the page to take in: what did not change is
        not sent again (the viewer shows the last one)."""
        rr = self.rr
        snap = self.monitor.snapshot(now)
        rows = vl.health_rows(snap)
        if self.last_utime is not None:
            rr.set_time("time", timestamp=self.last_utime / 1e6)
        changed = self.changes.update(rows)
        for r in changed:
            rr.log("health/log", rr.TextLog(f"{vl.MARK[r.severity]}: {r.kind} {r.text}", level=vl.LEVEL[r.severity]))
        if self.draw_board(rows) or changed or summary:
            rr.log("health/summary", rr.TextDocument(vl.health_markdown(snap, rows), media_type="text/markdown"))
        if self.last_utime is not None:  # live, `now` is the monotonic clock: no row before the session's time is known
            self._row("health/attention", "attention", ("lines",), self.last_utime, [float(vl.verdict(snap)[1])])

    def draw_board(self, rows):
        """The health board: a filled box per process and channel row, at its place (view_logic.Board), in its
        severity's colour, labelled with its name; logged when a box changed (True then)."""
        boxes = self.board.boxes(rows)
        if not boxes or boxes == self.board_sent:
            return False
        self.board_sent = boxes
        half = (BOARD_HALF[0] - BOARD_LINE, BOARD_HALF[1] - BOARD_LINE)
        self.rr.log("health/board", self.rr.Boxes2D(centers=[b[1] for b in boxes], half_sizes=[half] * len(boxes),
                                                    radii=BOARD_LINE, colors=[b[2] for b in boxes],
                                                    labels=[b[0] for b in boxes], show_labels=True))
        return True

    def counts(self):
        """Messages heard per channel, every one (mocart-top's count; the channels not mocart's too)."""
        out = {ch: st.count for ch, st in self.monitor.channels.items()}
        out.update(self.monitor.foreign)
        return out

    def flush(self, now):
        """At the end: the group's pending messages, the health, the buffers and the counts once more."""
        if self.pending:
            self._draw_group(slow=True)
        self.scene.send()
        self.draw_health(now, summary=True)
        self.send_buffers()


AXIS_COLOURS = ((220, 40, 40), (40, 160, 40), (20, 90, 200))


def counts_markdown(counts, drawn, errors, own_drops, bad_datagrams=0, skipped_bytes=0, marker_losses=()):
    """The view's own accounting: per channel the messages counted (every one heard) and drawn (decimated); the
    marker frames its reader could not place with a layout (mocart_markers.MarkerFrames.losses())."""
    out = ["| channel | counted | drawn | not decodable |", "|---|---|---|---|"]
    for ch in sorted(counts):
        out.append(f"| {ch} | {counts[ch]} | {drawn.get(ch, 0)} | {errors.get(ch, 0)} |")
    out.append("")
    out.append(f"datagrams the kernel dropped on this tool's socket: {'unknown' if own_drops is None else own_drops}; "
               f"datagrams that were not LCM's or messages with fragments missing: {bad_datagrams}; "
               f"bytes of the log that were not events: {skipped_bytes}")
    for line in marker_losses:
        out.append(f"world markers without their layout: {line}")
    return "\n".join(out) + "\n"


def parse_counts(markdown):
    """counts_markdown's table back: {channel: (counted, drawn, not decodable)} (the tests read the recording)."""
    out = {}
    for line in markdown.splitlines():
        p = [s.strip() for s in line.strip().strip("|").split("|")]
        if len(p) == 4 and p[1].isdigit():
            out[p[0]] = (int(p[1]), int(p[2]), int(p[3]))
    return out


def find_spec(monitor, channel):
    st = monitor.channels.get(channel)
    if st is not None:
        return st.spec
    import mocart_top
    return mocart_top.find_spec(monitor.specs, channel)


# ---- the layout -----------------------------------------------------------------------------------------------------

def blueprint(rrb, methods, hide_live_markers=False):
    """One layout, ready to use: the 3D scene with the paths accumulated (everything else at the time cursor), the
    health board (its bounds fixed: view_logic.Board.bounds), the health rows and their log, the time series.
    hide_live_markers: a log with MARKERS_WORLD_SMOOTHED shows those."""
    forever = rrb.VisibleTimeRanges([rrb.VisibleTimeRange("time", start=rrb.TimeRangeBoundary.infinite(),
                                                          end=rrb.TimeRangeBoundary.cursor_relative())])
    overrides = {f"world/methods/{m.name}/path": forever for m in methods}
    overrides["world/ground_truth/path"] = forever
    if hide_live_markers:
        overrides["world/markers"] = rrb.EntityBehavior(visible=False)
    scene = rrb.Spatial3DView(origin="world", name="cart, methods, markers", overrides=overrides)
    plots = rrb.Tabs(
        rrb.TimeSeriesView(origin="plots/speed", name="speed m/s"),
        rrb.TimeSeriesView(origin="plots/heading_diff", name="heading difference deg"),
        rrb.TimeSeriesView(origin="plots/vibration", name="vibration mm"),
    )
    health = rrb.Tabs(rrb.TextDocumentView(origin="health/summary", name="health (mocart-top's rows)"),
                      rrb.TextDocumentView(origin="view/counts", name="messages counted"))
    xr, yr = vl.Board().bounds()
    board = rrb.Spatial2DView(origin="health/board", name="health board (processes | channels)",
                              visual_bounds=rrb.VisualBounds2D(x_range=xr, y_range=yr))
    side = rrb.Vertical(
        board,
        health,
        rrb.TextLogView(origin="health/log", name="health changes"),
        rrb.Tabs(rrb.TimeSeriesView(origin="plots/recorder", name="recorder queue, losses"),
                 rrb.TimeSeriesView(origin="plots/status_rates", name="STATUS msg/s"),
                 rrb.TimeSeriesView(origin="plots/status", name="STATUS errors, drops, gaps")),
        row_shares=[5, 3, 2, 2])
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Vertical(scene, plots, row_shares=[3, 1]), side, column_shares=[3, 2]),
        rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed"))


# ---- sources --------------------------------------------------------------------------------------------------------

def session_logs(path):
    """The logs of a session folder (its *.lcmlog, split files in order), or [path] for a file."""
    if os.path.isdir(path):
        logs = sorted(glob.glob(os.path.join(path, "*.lcmlog")))
        if not logs:
            raise FileNotFoundError(f"{path}: a folder with no *.lcmlog")
        return logs
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such file or folder")
    return [path]


def default_rrd(logs):
    """Beside the session's log: LOG.rrd (session.lcmlog -> session.rrd)."""
    base = logs[0]
    return (base[:-len(".lcmlog")] if base.endswith(".lcmlog") else base) + ".rrd"


STOP = {"now": False}


def on_signal(*_):
    STOP["now"] = True


def run_log(view, logs, progress):
    """Every event of the logs, in order, as fast as it can; the display time is the event's receive time. Bytes of a
    log that were not events (junk that LCM's reader skipped, a truncated tail) are counted (view.skipped_bytes) and
    said; a log with no event at all is not a log (FileNotFoundError, exit 3)."""
    import mocart_log
    last_t = 0.0
    n = 0
    recorded = None  # whether the session's first event (after LOG_SOURCE) is mocart-record's LOG_METADATA
    for path in logs:
        try:
            src, _ = mocart_log.log_source(path)  # mocart-offline's output: read with the input it names
            size = os.path.getsize(path) + (os.path.getsize(src) if src else 0)
        except (IOError, OSError, ValueError, mocart_log.SourceError) as e:
            raise FileNotFoundError(f"{path}: cannot be read as an LCM log ({e})")
        stats = {}
        events = 0
        for ev in mocart_log.session_events(path, stats=stats):
            events += 1
            if STOP["now"]:
                return last_t
            t = ev.timestamp / 1e6
            if n == 0:
                view.monitor.start = t  # rates and staleness from the log's first event, as mocart-top from its start
            if recorded is None and ev.channel != "LOG_SOURCE":
                recorded = ev.channel == "LOG_METADATA"
                if not recorded:
                    view.recorder_absent()
            view.feed(ev.channel, ev.data, t)
            view.tick(t)
            last_t = max(last_t, t)
            n += 1
            if progress and n % 20000 == 0:
                print(f"[mocart-view] {n} messages from {os.path.basename(path)}", file=sys.stderr, flush=True)
        used = stats.get("file_bytes", 0)  # the files' own events (a log chunk as it is in the file)
        if stats.get("bad_chunks"):
            print(f"[mocart-view] {path}: {stats['bad_chunks']} damaged log chunk(s) skipped, the first "
                  f"{stats['first_bad_chunk']}", file=sys.stderr, flush=True)
        if events == 0:
            raise FileNotFoundError(f"{path}: no LCM event in it (not an LCM log)")
        if used < size:
            view.skipped_bytes += size - used
            print(f"[mocart-view] {path}: {size - used} bytes were not events (junk skipped, or a truncated tail)",
                  file=sys.stderr, flush=True)
    return last_t


def run_live(view, url, seconds, layout=None):
    """The bus until stopped (or `seconds`): a udpm bus from a socket of our own (mocart_udpm: LCM's Python binding
    alone costs 6-8 % of a core at a real cart's rates, bench/README.md), any other through LCM. Everything waiting is
    read before each draw; `layout()` every BLUEPRINT_EVERY_S."""
    import select
    import mocart_top
    import mocart_udpm
    try:
        reader = mocart_udpm.UdpmReader(url)
    except ValueError:
        reader = None  # not udpm: LCM's own binding
    if reader is None:
        class ViewBus(mocart_bus.Bus):
            def on_message(self, channel, data, now):
                view.feed(channel, data, now)

        bus = ViewBus(url, subscribe_all=True, queue_capacity=QUEUE_CAPACITY, thread=False, clock=time.monotonic)
    end = time.monotonic() + seconds if seconds else None
    last_drops = 0.0
    last_layout = time.monotonic()  # sent with the sinks at the start
    failures = 0
    clock = time.monotonic

    def handler(channel, data):
        view.feed(channel, data, clock())
    try:
        last_drain = 0.0
        while not STOP["now"] and (end is None or time.monotonic() < end):
            try:
                if reader is not None:
                    # At most DRAIN_HZ wake-ups a second, each reading everything waiting (the socket's buffer holds
                    # seconds of the bus): one wake-up per datagram would cost more than the messages themselves.
                    pause = last_drain + 1.0 / DRAIN_HZ - time.monotonic()
                    if pause > 0:
                        time.sleep(pause)
                    select.select([reader], [], [], 0.02)
                    last_drain = time.monotonic()
                    while reader.read(handler) > 0:  # whatever is waiting, before drawing
                        pass
                else:
                    bus.lcm.handle_timeout(20)
                    while bus.lcm.handle_timeout(0) > 0:
                        pass
                failures = 0
            except (OSError, InterruptedError):
                # A signal interrupts the wait (EINTR: LCM's handle_timeout returns -1) before its handler has run:
                # the loop's condition sees the stop; a bus that keeps failing is an error.
                failures += 1
                if failures > 3:
                    raise
                continue
            now = time.monotonic()
            if now - last_drops >= 1.0:
                view.monitor.note_own_drops(now, mocart_top.own_socket_drops())
                if reader is not None:
                    view.bad_datagrams = reader.bad + reader.incomplete
                last_drops = now
            if layout is not None and now - last_layout >= BLUEPRINT_EVERY_S:
                layout()
                last_layout = now
            view.tick(now)
    finally:
        if reader is not None:
            reader.close()
        else:
            bus.close()
    return time.monotonic()


def serve_rrd(rr, path):
    """A saved recording, sent to the viewer's server as it is (its own blueprint included)."""
    from rerun.chunk import RrdReader
    reader = RrdReader(path)
    n = 0
    for chunk in reader.stream():
        rr.send_chunks(chunk)
        n += 1
    return n


# ---- main -----------------------------------------------------------------------------------------------------------

def main(argv=None):
    ap = argparse.ArgumentParser(prog="mocart-view", description=__doc__.split("\n\n")[0])
    ap.add_argument("source", nargs="?", help="a log, a session folder (its *.lcmlog), or a .rrd this tool saved; "
                                              "none: the live bus")
    ap.add_argument("--lcm-url", "--url", dest="url", help="LCM URL (default: $LCM_DEFAULT_URL, else LCM's default)")
    ap.add_argument("--bind", default="127.0.0.1",
                    help="address the web page and its data are served on (default 127.0.0.1: this computer only; "
                         "the cart's address, or 0.0.0.0, for a laptop on the cart's network)")
    ap.add_argument("--web-port", type=int, default=9090, help="the web page's port (default 9090)")
    ap.add_argument("--grpc-port", type=int, default=9876, help="the viewer's data port (default 9876)")
    ap.add_argument("--no-serve", action="store_true", help="serve nothing: only write the recording (--rrd)")
    ap.add_argument("--rrd", help="where to save the recording (default: beside the log, LOG.rrd; live: "
                                  "mocart-view-<time>.rrd in the current folder); 'none' saves nothing")
    ap.add_argument("--hz", type=float, default=30.0, help="display rate of the 3D scene, Hz (default 30); paths "
                                                           "and plots at most 10 Hz; every message is counted")
    ap.add_argument("--seconds", type=float, default=0.0, help="live: stop after this many seconds (default: at "
                                                                "Ctrl-C or SIGTERM)")
    ap.add_argument("--exit-after-log", action="store_true",
                    help="a log: leave once it is read (by default the page is served on until Ctrl-C)")
    ap.add_argument("--config", help="session file: the foot marker labels (estimator.foot) and the fiducials' "
                                     "survey (fiducials.survey_file); default config/session.yaml's labels")
    ap.add_argument("--memory-limit", default="1GiB", help="the data server's buffer for late browsers "
                                                           "(default 1GiB: the oldest is dropped past it)")
    a = ap.parse_args(argv)
    if not a.hz > 0 or a.seconds < 0 or not (0 < a.web_port < 65536) or not (0 < a.grpc_port < 65536):
        print("mocart-view: --hz must be > 0, --seconds >= 0, ports 1-65535", file=sys.stderr)
        return EXIT_USAGE
    if a.web_port == a.grpc_port:
        print("mocart-view: --web-port and --grpc-port must differ", file=sys.stderr)
        return EXIT_USAGE
    if a.config and not os.path.isfile(a.config):
        print(f"mocart-view: --config {a.config}: no such file", file=sys.stderr)
        return EXIT_INPUT

    os.environ.update(view_web.private_rerun_env())  # before rerun is imported: its analytics off
    # rerun's batcher sends what was logged every 0.2 s (its default, 8 ms, made 3.4 times the chunks of a log read
    # offline: each one more for the browser to take in); the view is that much later, its counts are not.
    os.environ.setdefault("RERUN_FLUSH_TICK_SECS", "1.0")
    try:
        import mocart_top
        import rerun as rr
        import rerun.blueprint as rrb
        specs = mocart_top.load_channel_table()
        types = mocart_top.generated_types()
        methods = vl.load_methods(mocart_top.channel_table_path())
        feet = foot_labels(a.config)
    except (OSError, ValueError, ImportError) as e:
        print(f"mocart-view: {e} (the channel table and the types are built into build/lcmtypes/gen; rerun-sdk is "
              f"in .venv: scripts/setup.sh)", file=sys.stderr)
        return EXIT_INPUT

    rrd_in = a.source if a.source and a.source.endswith(".rrd") else None
    logs = []
    if a.source and not rrd_in:
        try:
            logs = session_logs(a.source)
        except FileNotFoundError as e:
            print(f"mocart-view: {e}", file=sys.stderr)
            return EXIT_INPUT
    if rrd_in and not os.path.isfile(rrd_in):
        print(f"mocart-view: {rrd_in}: no such file", file=sys.stderr)
        return EXIT_INPUT
    if a.rrd == "none" or rrd_in:
        rrd_out = None
    elif a.rrd:
        rrd_out = a.rrd
    elif logs:
        rrd_out = default_rrd(logs)
    else:
        rrd_out = os.path.abspath(time.strftime("mocart-view-%Y%m%d-%H%M%S.rrd"))
    if a.no_serve and not rrd_out:
        print("mocart-view: --no-serve with nothing to save (--rrd none, or a .rrd input)", file=sys.stderr)
        return EXIT_USAGE

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    rr.init("mocart-view", spawn=False)
    bp = blueprint(rrb, methods)
    sinks = []
    web = None
    try:
        if not a.no_serve:  # before anything is written: a port that is taken is the end
            view_web.check_port(a.bind, a.grpc_port)
            view_web.check_port(a.bind, a.web_port)
        if rrd_out:
            os.makedirs(os.path.dirname(os.path.abspath(rrd_out)), exist_ok=True)
            sinks.append(rr.FileSink(rrd_out))
        if not a.no_serve:
            assets = view_web.cached_assets(view_web.rerun_binary(), rr.__version__)
            # The page (web port) reads the data port: a cross-origin request the server must allow for the page's
            # origin, which is the address the browser used (any of this computer's when bound to every address).
            origins = ["*"] if a.bind in ("0.0.0.0", "::") else [f"http://{a.bind}:{a.web_port}"]
            grpc = rr.GrpcServerSink(bind_ip=a.bind, port=a.grpc_port, server_memory_limit=a.memory_limit,
                                     newest_first=True,  # a browser that joins late sees now first
                                     cors_allow_origin=origins)
            sinks.append(grpc)
            web = view_web.serve(a.bind, a.web_port, a.grpc_port, assets)
        rr.set_sinks(*sinks, default_blueprint=bp)
    except (OSError, RuntimeError, ValueError) as e:
        print(f"mocart-view: cannot serve or save: {e}", file=sys.stderr)
        return EXIT_RUNTIME
    if web is not None:
        host = a.bind if a.bind not in ("0.0.0.0", "::") else "<this computer's address>"
        print(f"[mocart-view] open {view_web.viewer_url(host, a.web_port, a.grpc_port)} in a browser "
              f"(served on {a.bind}:{a.web_port}, data on {a.bind}:{a.grpc_port})", flush=True)
    if rrd_out:
        print(f"[mocart-view] saving the recording to {rrd_out}", flush=True)

    if rrd_in:
        try:
            n = serve_rrd(rr, rrd_in)
        except Exception as e:  # not a recording rerun can read
            print(f"mocart-view: {rrd_in}: cannot be read as a rerun recording ({e})", file=sys.stderr)
            return EXIT_INPUT
        print(f"[mocart-view] {rrd_in}: {n} chunks served; Ctrl-C leaves", flush=True)
        while not STOP["now"] and not a.no_serve:
            time.sleep(0.2)
        return EXIT_OK

    live = not logs
    mon = mocart_top.Monitor(specs, types, start=time.monotonic() if live else 0.0)
    view = View(rr, mon, methods, types, hz=a.hz, feet=feet, live=live)
    if a.config:
        survey = None
        try:
            import yaml
            with open(a.config, encoding="utf-8") as f:
                doc = yaml.safe_load(f) or {}
            s = ((doc.get("fiducials") or {}).get("survey_file") or "")
            survey = os.path.join(os.path.dirname(os.path.abspath(a.config)), s) if s else None
        except (OSError, ValueError) as e:
            print(f"mocart-view: --config {a.config}: {e}", file=sys.stderr)
            return EXIT_USAGE
        if survey:
            try:
                rows = read_survey(survey)
            except OSError as e:
                print(f"mocart-view: the survey {survey}: {e}", file=sys.stderr)
                return EXIT_INPUT
            rr.log("world/survey", rr.Points3D([p for _, p in rows], labels=[n for n, _ in rows],
                                               colors=[SURVEY_COLOUR], radii=0.02), static=True)
    t0 = time.monotonic()
    try:
        if live:
            url = mocart_top.with_recv_buf(a.url or os.environ.get("LCM_DEFAULT_URL")
                                           or "udpm://239.255.76.67:7667?ttl=0")
            print(f"[mocart-view] listening on {url}", flush=True)
            try:
                end = run_live(view, url, a.seconds,
                               layout=lambda: rr.send_blueprint(bp, make_active=False, make_default=True))
            except OSError as e:
                print(f"mocart-view: cannot join the bus {url}: {e}", file=sys.stderr)
                return EXIT_RUNTIME
        else:
            end = run_log(view, logs, progress=True)
        view.flush(end)
        if view.smoothed_markers:  # offline, the smoothed markers are the ones to see
            bp2 = blueprint(rrb, methods, hide_live_markers=True)
            rr.send_blueprint(bp2, make_active=False, make_default=True)
    except FileNotFoundError as e:
        print(f"mocart-view: {e}", file=sys.stderr)
        if rrd_out and sum(view.counts().values()) == 0:  # nothing was read: no recording of it left behind
            rr.disconnect()
            try:
                os.remove(rrd_out)
            except OSError:
                pass
        return EXIT_INPUT
    counts = view.counts()
    total = sum(counts.values())
    drawn = sum(view.drawn.values())
    errors = sum(view.decode_errors.values())
    print(f"[mocart-view] {total} messages counted on {len(counts)} channels, {drawn} drawn, {errors} not decodable, "
          f"{time.monotonic() - t0:.1f} s", flush=True)
    for line in view.markers_in.losses():
        print(f"[mocart-view] world markers without their layout: {line}", flush=True)
    for ch in sorted(counts):
        print(f"[mocart-view] count {ch} {counts[ch]} drawn {view.drawn.get(ch, 0)}"
              + (f" undecodable {view.decode_errors[ch]}" if ch in view.decode_errors else ""))
    if logs and not a.no_serve and not a.exit_after_log and not STOP["now"]:
        print("[mocart-view] the whole log is in the viewer; Ctrl-C leaves", flush=True)
        while not STOP["now"]:
            time.sleep(0.2)
    rr.disconnect()
    if web is not None:
        web.shutdown()
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
