"""Marker frames from a mocart log or bus in either form (issue 27), for every Python reader.

The old channels repeat every marker's label in every frame: MOCAP (mocap_frame_t), MARKERS_WORLD and
MARKERS_WORLD_SMOOTHED (markers_world_t). Their successors carry positions only and a layout_id, the labels and ids
going once in a marker_layout_t on the companion _LAYOUT channel:

    MOCAP_POINTS (mocap_points_t, cart frame)                     + MOCAP_LAYOUT
    MARKERS_WORLD_POINTS (markers_world_points_t, world)          + MARKERS_WORLD_LAYOUT
    MARKERS_WORLD_SMOOTHED_POINTS (markers_world_points_t, world) + MARKERS_WORLD_SMOOTHED_LAYOUT

`MarkerFrames`, fed (channel, bytes) in arrival order, gives `MarkerFrame`s of both forms alike, under the base
channel's name ("MOCAP", "MARKERS_WORLD", "MARKERS_WORLD_SMOOTHED"). It mirrors the C++ reader
(bus/include/mocart/compact_markers.hpp, PointsStream and MarkerLayouts) exactly: layouts kept by id (the 64 most
recently seen); a layout whose layout_id is not its content's refused and counted; a frame whose layout is unknown
held (up to 1024, the oldest dropped and counted) while no layout has been seen on its channel pair, and handed out
in order when the first one comes; once one has, counted (without_layout) and skipped.

`log_frames(path)` iterates a whole LCM log's frames (with the input it names: mocart_log.session_events); `frames_by_channel(path)` collects them per base channel.
`base_channel`, `header` and `is_marker_channel` serve readers that only count or match messages (seq, utime), which
need no layouts. No numpy: a frame's positions are plain lists (`columns()`), its `markers` built only when asked.
Needs mocart's generated Python types (build/lcmtypes/gen) on PYTHONPATH, and the pinned `lcm` wheel for the log
helpers.
"""
import collections
import struct

import mocart

BASES = ("MOCAP", "MARKERS_WORLD", "MARKERS_WORLD_SMOOTHED")
POINTS_SUFFIX, LAYOUT_SUFFIX = "_POINTS", "_LAYOUT"
NOT_SEEN = mocart.mocap_points_t.NOT_SEEN
POSITION_UNIT_M = 1e-6   # x_um, y_um, z_um
RESIDUAL_UNIT_M = 50e-6  # residual_50um
RESIDUAL_UNKNOWN = 255
MAX_LAYOUTS = 64         # MarkerLayouts::kMaxLayouts
MAX_HELD = 1024          # PointsStream::kMaxHeld
MAX_MARKERS = 4096       # wire.hpp's kMaxMarkers: a larger count is not a message
NAN = float("nan")

_FNV_OFFSET, _FNV_PRIME, _U64 = 14695981039346656037, 1099511628211, (1 << 64) - 1
_MOCAP_FP = mocart.mocap_frame_t._get_packed_fingerprint()
_WORLD_FP = mocart.markers_world_t._get_packed_fingerprint()
_MOCAP_POINTS_FP = mocart.mocap_points_t._get_packed_fingerprint()
_WORLD_POINTS_FP = mocart.markers_world_points_t._get_packed_fingerprint()
_LAYOUT_FP = mocart.marker_layout_t._get_packed_fingerprint()
# Where the fixed parts end and layout_id sits (fingerprint, then the fields before it): compact_markers.cpp's.
_MOCAP_LAYOUT_ID_AT = 8 + 5 * 8
_WORLD_LAYOUT_ID_AT = 8 + 3 * 8 + 1 + 3 * 8
_MOCAP_FIXED = _MOCAP_LAYOUT_ID_AT + 8 + 4
_WORLD_FIXED = _WORLD_LAYOUT_ID_AT + 8 + 4
_LAYOUT_FIXED = 8 + 3 * 8 + 4
COUNTERS = ("frames", "layouts", "bad_layouts", "evicted", "without_layout", "held_dropped", "held", "malformed",
            "count_mismatch")


def base_channel(channel):
    """(base, kind) of a marker channel: MOCAP -> ("MOCAP", "frame"), MOCAP_POINTS -> ("MOCAP", "points"),
    MOCAP_LAYOUT -> ("MOCAP", "layout"); (None, None) for any other channel."""
    if channel in BASES:
        return channel, "frame"
    for suffix, kind in ((POINTS_SUFFIX, "points"), (LAYOUT_SUFFIX, "layout")):
        if channel.endswith(suffix) and channel[:-len(suffix)] in BASES:
            return channel[:-len(suffix)], kind
    return None, None


def is_marker_channel(channel):
    return base_channel(channel)[0] is not None


def channels_of(bases=BASES):
    """Every channel the frames of these base channels come on (old form, points, layouts)."""
    return frozenset(c for b in bases for c in (b, b + POINTS_SUFFIX, b + LAYOUT_SUFFIX))


def header(data):
    """(utime, seq) of any mocart message (bytes 8-16 and 16-24 of every type's payload): what a reader that only
    counts or matches messages needs of either form, without a decode. ValueError if too short."""
    if len(data) < 24:
        raise ValueError("shorter than a mocart message's header")
    return struct.unpack_from(">qq", data, 8)


def points_layout_id(data):
    """The layout_id field of a points message of either type; 0 if too short or of another type (pointsLayoutId)."""
    fp = bytes(data[:8])
    if fp == _MOCAP_POINTS_FP and len(data) >= _MOCAP_LAYOUT_ID_AT + 8:
        return struct.unpack_from(">q", data, _MOCAP_LAYOUT_ID_AT)[0]
    if fp == _WORLD_POINTS_FP and len(data) >= _WORLD_LAYOUT_ID_AT + 8:
        return struct.unpack_from(">q", data, _WORLD_LAYOUT_ID_AT)[0]
    return 0


def _fnv(raw):
    h = _FNV_OFFSET
    for b in raw:
        h = ((h ^ b) * _FNV_PRIME) & _U64
    return h - (1 << 64) if h >> 63 else h  # the C++ casts the uint64 to int64


def layout_id(labels, ids):
    """The layout_id of these markers (layoutIdOf in compact_markers.cpp): FNV-1a 64 over the count (uint32,
    little-endian), each label's UTF-8 bytes up to its first NUL and the NUL, each id (int32, little-endian)."""
    raw = [struct.pack("<I", len(labels))]
    for s in labels:
        raw.append(s.encode("utf-8").split(b"\0", 1)[0] + b"\0")
    raw.append(struct.pack("<%di" % len(ids), *ids))
    return _fnv(b"".join(raw))


def _layout_hash_bytes(data):
    """The bytes a layout message's id is the hash of, taken from the message itself (a label is hashed as sent,
    whatever its encoding); None unless the bytes are exactly one well-formed marker_layout_t (wire.hpp's rules)."""
    n = len(data)
    if n < _LAYOUT_FIXED or bytes(data[:8]) != _LAYOUT_FP:
        return None
    count = struct.unpack_from(">i", data, _LAYOUT_FIXED - 4)[0]
    if not 0 <= count <= MAX_MARKERS:
        return None
    raw = [struct.pack("<I", count)]
    at = _LAYOUT_FIXED
    for _ in range(count):
        if at + 4 > n:
            return None
        ln = struct.unpack_from(">i", data, at)[0]
        at += 4
        if ln < 1 or at + ln > n or data[at + ln - 1] != 0 or bytes(data[at:at + ln - 1]).find(b"\0") >= 0:
            return None
        raw.append(bytes(data[at:at + ln]))
        at += ln
    if at + 4 * count != n:
        return None
    raw.append(struct.pack("<%di" % count, *struct.unpack_from(">%di" % count, data, at)))
    return b"".join(raw)


class Marker:
    """One marker of a compact frame, with marker_t's fields (an old frame's markers are its marker_t themselves)."""
    __slots__ = ("label", "id", "x_m", "y_m", "z_m", "visible", "residual_m")

    def __init__(self, label, id_, x, y, z, visible, residual):
        self.label, self.id, self.x_m, self.y_m, self.z_m = label, id_, x, y, z
        self.visible, self.residual_m = visible, residual

    def __repr__(self):
        return "Marker(%r, %d, %r, %r, %r, %r, %r)" % (self.label, self.id, self.x_m, self.y_m, self.z_m,
                                                      self.visible, self.residual_m)


class MarkerFrame:
    """One frame of markers, of either form. `channel`: the base channel (MOCAP, MARKERS_WORLD,
    MARKERS_WORLD_SMOOTHED); `source`: the channel it came on; utime, seq, frame_number; device_utime and
    recv_utime (MOCAP; None otherwise); method, cart_x_m, cart_y_m, cart_yaw_rad (world frames; None otherwise);
    layout_id (None for the old form). `labels`, `ids`: per marker; `columns()`: (x, y, z, visible, residual) lists,
    metres, world x, y with the cart's position added back, NaN where not seen or unknown; `markers`: objects with
    marker_t's fields (label, id, x_m, y_m, z_m, visible, residual_m), built when first asked for."""
    __slots__ = ("channel", "source", "utime", "seq", "frame_number", "device_utime", "recv_utime", "method",
                 "cart_x_m", "cart_y_m", "cart_yaw_rad", "layout_id", "num_markers", "_msg", "_labels", "_ids",
                 "_markers", "_columns")

    def __init__(self, channel, source, msg, labels=None, ids=None, layout=None):
        self.channel, self.source, self._msg = channel, source, msg
        self.utime, self.seq, self.frame_number = msg.utime, msg.seq, msg.frame_number
        self.num_markers = msg.num_markers
        world = channel != "MOCAP"
        self.device_utime = None if world else msg.device_utime
        self.recv_utime = None if world else msg.recv_utime
        self.method = msg.method if world else None
        self.cart_x_m = msg.cart_x_m if world else None
        self.cart_y_m = msg.cart_y_m if world else None
        self.cart_yaw_rad = msg.cart_yaw_rad if world else None
        self.layout_id = layout
        self._labels, self._ids = labels, ids
        self._markers = None if layout is not None else msg.markers
        self._columns = None

    @property
    def compact(self):
        return self.layout_id is not None

    @property
    def labels(self):
        if self._labels is None:
            self._labels = [k.label for k in self._msg.markers]
        return self._labels

    @property
    def ids(self):
        if self._ids is None:
            self._ids = [k.id for k in self._msg.markers]
        return self._ids

    def columns(self):
        """(x, y, z, visible, residual): per-marker lists, m (old frames: their marker_t values as they are)."""
        if self._columns is None:
            m = self._msg
            if self.layout_id is None:
                ks = m.markers
                self._columns = ([k.x_m for k in ks], [k.y_m for k in ks], [k.z_m for k in ks],
                                 [bool(k.visible) for k in ks], [k.residual_m for k in ks])
            else:
                dx = self.cart_x_m or 0.0
                dy = self.cart_y_m or 0.0
                # As readPositions: x_um * 1e-6 + the cart's position, the same doubles the C++ reader computes.
                xu = m.x_um
                vis = [v != NOT_SEEN for v in xu]
                x = [v * POSITION_UNIT_M + dx if s else NAN for v, s in zip(xu, vis)]
                y = [v * POSITION_UNIT_M + dy if s else NAN for v, s in zip(m.y_um, vis)]
                z = [v * POSITION_UNIT_M if s else NAN for v, s in zip(m.z_um, vis)]
                r = [c * RESIDUAL_UNIT_M if s and c != RESIDUAL_UNKNOWN else NAN
                     for c, s in zip(m.residual_50um, vis)]
                self._columns = (x, y, z, vis, r)
        return self._columns

    @property
    def markers(self):
        if self._markers is None:
            x, y, z, vis, r = self.columns()
            self._markers = [Marker(*a) for a in zip(self._labels, self._ids, x, y, z, vis, r)]
        return self._markers

    def __repr__(self):
        return "MarkerFrame(%s from %s, utime %d, seq %d, %d markers)" % (self.channel, self.source, self.utime,
                                                                         self.seq, self.num_markers)


class _Pair:
    """One base channel: its old-form frames, and its points channel with the layouts (PointsStream)."""

    def __init__(self, base):
        self.base = base
        world = base != "MOCAP"
        self.old_type = mocart.markers_world_t if world else mocart.mocap_frame_t
        self.points_type = mocart.markers_world_points_t if world else mocart.mocap_points_t
        self.points_fixed = _WORLD_FIXED if world else _MOCAP_FIXED
        self.layouts = {}  # layout_id -> [labels, ids, added]
        self.held = collections.deque()
        self.c = dict.fromkeys(COUNTERS, 0)

    def old(self, channel, data, out):
        try:
            m = self.old_type.decode(data)
        except Exception:  # noqa: BLE001 - the generated decoder's ValueError or struct.error: counted, skipped
            self.c["malformed"] += 1
            return
        self.c["frames"] += 1
        out.append(MarkerFrame(self.base, channel, m))

    def add_layout(self, data):
        """MarkerLayouts::addLayout: False (counted) if malformed or its id is not its content's."""
        raw = _layout_hash_bytes(data)
        if raw is None:
            self.c["bad_layouts"] += 1
            return False
        try:
            m = mocart.marker_layout_t.decode(data)
        except Exception:  # noqa: BLE001 - cannot happen after the walk above, but a reader never stops on a message
            self.c["bad_layouts"] += 1
            return False
        lid = _fnv(raw)
        if lid != m.layout_id:  # damaged in a way the wire check cannot see
            self.c["bad_layouts"] += 1
            return False
        self.c["layouts"] += 1
        e = self.layouts.get(lid)
        if e is not None:
            e[2] = self.c["layouts"]  # a repeat: now the most recently seen
            return True
        if len(self.layouts) >= MAX_LAYOUTS:  # the least recently seen goes
            del self.layouts[min(self.layouts, key=lambda k: self.layouts[k][2])]
            self.c["evicted"] += 1
        self.layouts[lid] = [tuple(m.labels), tuple(m.ids), self.c["layouts"]]
        return True

    def layout(self, data, out):
        if not self.add_layout(data):
            return
        while self.held:
            channel, b = self.held.popleft()
            if points_layout_id(b) in self.layouts:
                self.decode_points(channel, b, out)
            else:
                self.c["without_layout"] += 1

    def points(self, channel, data, out):
        if points_layout_id(data) in self.layouts:
            return self.decode_points(channel, data, out)
        if self.c["layouts"] > 0:
            self.c["without_layout"] += 1
            return
        if len(self.held) >= MAX_HELD:
            self.held.popleft()
            self.c["held_dropped"] += 1
        self.held.append((channel, bytes(data)))

    def decode_points(self, channel, data, out):
        """decodeMocap / decodeWorld: malformed (not exactly one message of the type) or a count other than the
        layout's are counted and skipped."""
        try:
            m = self.points_type.decode(data)
        except Exception:  # noqa: BLE001
            m = None
        # The generated decoder reads a short residual array without complaint: the length says it all.
        if m is None or not 0 <= m.num_markers <= MAX_MARKERS or len(data) != self.points_fixed + 13 * m.num_markers:
            self.c["malformed"] += 1
            return
        e = self.layouts.get(m.layout_id)
        if e is None:  # its bytes' layout_id was known: only a message of the other points type gets here
            self.c["malformed"] += 1
            return
        if len(e[0]) != m.num_markers:
            self.c["count_mismatch"] += 1
            return
        self.c["frames"] += 1
        out.append(MarkerFrame(self.base, channel, m, e[0], e[1], m.layout_id))


class MarkerFrames:
    """Marker frames of both forms from messages fed in arrival order (a live bus, or a log from its start or from
    anywhere in it). `feed(channel, data)` returns the frames the message completes: none (another channel, a
    layout, a frame held or skipped), one, or those held until a first layout came. `counters(base)`: frames given,
    layouts accepted, bad_layouts refused, layouts evicted, frames without_layout, held_dropped and still held (at the
    end of a log: lost), malformed and count_mismatch frames."""

    def __init__(self, bases=BASES):
        unknown = set(bases) - set(BASES)
        if unknown:
            raise ValueError("not a marker channel: %s" % ", ".join(sorted(unknown)))
        self.bases = tuple(bases)
        self.pairs = {b: _Pair(b) for b in self.bases}
        self.channels = channels_of(self.bases)
        self._route = {}
        for b, p in self.pairs.items():
            self._route[b] = p.old
            self._route[b + POINTS_SUFFIX] = p.points
            self._route[b + LAYOUT_SUFFIX] = lambda channel, data, out, p=p: p.layout(data, out)

    def feed(self, channel, data):
        out = []
        fn = self._route.get(channel)
        if fn is not None:
            fn(channel, data, out)
        return out

    def counters(self, base=None):
        """One base channel's counters, or all of them summed (base None)."""
        pairs = [self.pairs[base]] if base else self.pairs.values()
        out = dict.fromkeys(COUNTERS, 0)
        for p in pairs:
            for k in COUNTERS:
                out[k] += len(p.held) if k == "held" else p.c[k]
        return out

    def losses(self):
        """Lines naming each base channel's frames that were lost or refused (nothing when none were)."""
        lines = []
        for b in self.bases:
            c = self.counters(b)
            bad = [(k, c[k]) for k in ("bad_layouts", "without_layout", "held_dropped", "held", "malformed",
                                       "count_mismatch") if c[k]]
            if bad:
                lines.append("%s: %s" % (b, ", ".join("%s %d" % kv for kv in bad)))
        return lines


def log_frames(path, bases=BASES, reader=None):
    """Every marker frame of an LCM log, in the order a reader gets them (MarkerFrame, .channel the base channel).
    reader: a MarkerFrames to feed (its counters stay with the caller), else a new one of `bases`."""
    import mocart_log
    r = reader if reader is not None else MarkerFrames(bases)
    wanted = r.channels
    for ev in mocart_log.session_events(path):  # with the input it names (mocart-offline's LOG_SOURCE)
        if ev.channel in wanted:
            yield from r.feed(ev.channel, ev.data)


def frames_by_channel(path, bases=BASES):
    """({base channel: [MarkerFrame, ...]}, the MarkerFrames that read them) of a whole log."""
    r = MarkerFrames(bases)
    out = {b: [] for b in r.bases}
    for f in log_frames(path, reader=r):
        out[f.channel].append(f)
    return out, r
