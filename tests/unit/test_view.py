"""mocart-view's logic (tools/view): decimation, the 2-sigma ellipse, heading differences, the method table with its
colours, mocart-top's health rows and their changes, and the view fed a made-up session with a stand-in for rerun
(no bus, no clock, no viewer)."""
import math
import struct
import unittest

import mocart
import mocart_top as top
import mocart_udpm
import mocart_view
import view_logic as vl
from test_top import SPEED, SENSOR_HZ, T0, Session, msg, recorder, status

HZ = 30.0


class Archetype:
    """A stand-in for one rerun archetype class: calling it gives (name, args, kwargs); .columns(...) likewise."""

    def __init__(self, name):
        self.name = name

    def __call__(self, *args, **kw):
        return (self.name, args, kw)

    def columns(self, **kw):
        return (self.name + ".columns", (), kw)

    def from_fields(self, **kw):
        return (self.name + ".from_fields", (), kw)

    def __getattr__(self, name):
        if name.startswith("descriptor_"):  # a component's descriptor: (archetype, field)
            return lambda: (self.name, name[len("descriptor_"):])
        raise AttributeError(name)


class Batch:
    """A stand-in for a rerun component batch: its values as plain lists; .described(descriptor).partition(lengths)
    a column of them, one row per length."""

    def __init__(self, values):
        self.values = values.to_pylist() if hasattr(values, "to_pylist") else [
            v.tolist() if hasattr(v, "tolist") else v for v in values]

    def described(self, descriptor):
        self.descriptor = descriptor
        return self

    def partition(self, lengths):
        rows, at = [], 0
        for n in lengths:
            rows.append(self.values[at:at + n])
            at += n
        return ("column", self.descriptor, rows)


class FakeRerun:
    """rerun's calls, recorded: every log a (path, archetype tuple); send_columns of scalars a (path, ("columns",
    times, values)); send_columns of component columns (mocart_view.Scene) a (path, (archetype + ".batches", (),
    {field: values})) for each row, at its time (`row_times`)."""

    def __init__(self):
        self.logged = []
        self.times = []
        self.row_times = {}  # path -> the times of its rows sent as component columns
        self.sends = {}  # path -> its sends of component columns
        self.components = type("components", (), {"__getattr__": lambda _, name: Batch})()

    def set_time(self, timeline, **kw):
        self.times.append((timeline, kw))

    def log(self, path, arch, static=False):
        self.logged.append((path, arch))

    def send_columns(self, path, indexes, columns):
        times = indexes[0][2]["timestamp"]
        if isinstance(columns, list):
            names = {d[0] for _, d, _ in columns}
            if len(names) != 1:
                raise AssertionError(f"one send of columns of several archetypes: {names}")
            name = names.pop()
            for k, t in enumerate(times):
                self.logged.append((path, (name + ".batches", (), {d[1]: rows[k] for _, d, rows in columns})))
            self.row_times.setdefault(path, []).extend(times)
            self.sends[path] = self.sends.get(path, 0) + 1
            return
        self.logged.append((path, ("columns", times, columns[2]["scalars"])))

    def TimeColumn(self, name, **kw):
        return ("TimeColumn", (name,), kw)

    def __getattr__(self, name):
        return Archetype(name)

    def at(self, path, kind=None):
        return [a for p, a in self.logged if p == path and (kind is None or a[0] == kind)]

    def samples(self, path):
        """Every value sent to a time series, in order."""
        return [v for a in self.at(path, "columns") for v in a[2]]


class TheDecimator(unittest.TestCase):
    def test_a_200_hz_stream_is_shown_at_30_hz_and_every_key_on_its_own(self):
        d = vl.Decimator(HZ)
        shown = {"a": 0, "b": 0}
        for k in range(2000):  # 10 s at 200 Hz
            t = k / 200.0
            shown["a"] += d.due("a", t)
            if k % 2 == 0:
                shown["b"] += d.due("b", t)
        self.assertAlmostEqual(shown["a"], 10 * HZ, delta=1)
        self.assertAlmostEqual(shown["b"], 10 * HZ, delta=1)  # 100 Hz in, 30 Hz out: its own slots
        self.assertEqual(d.shown["a"], shown["a"])

    def test_a_slower_stream_than_the_rate_is_shown_whole(self):
        d = vl.Decimator(HZ)
        self.assertEqual(sum(d.due("x", k / 10.0) for k in range(100)), 100)

    def test_time_going_back_shows_at_once(self):
        d = vl.Decimator(HZ)
        self.assertTrue(d.due("x", 100.0))
        self.assertFalse(d.due("x", 100.01))
        self.assertTrue(d.due("x", 50.0))  # a new log file, an earlier stamp
        self.assertFalse(d.due("x", 50.01))

    def test_channels_a_little_out_of_order_in_one_key_are_still_shown_at_the_rate(self):
        d = vl.Decimator(HZ)
        # two channels at 200 Hz each, one stamped 3 ms behind the other, interleaved: 10 s of them
        shown = sum(d.due("group", k / 200.0 - (0.003 if j else 0.0)) for k in range(2000) for j in (0, 1))
        self.assertAlmostEqual(shown, 10 * HZ, delta=1)

    def test_a_rate_that_is_not_positive_is_refused(self):
        with self.assertRaises(ValueError):
            vl.Decimator(0)


class TheEllipse(unittest.TestCase):
    def test_every_point_is_two_sigma_away_by_the_covariance(self):
        sxx, sxy, syy = 0.04, 0.015, 0.01
        cov = [sxx, sxy, 0, sxy, syy, 0, 0, 0, 0.001]
        pts = vl.ellipse_xy(3.0, -1.0, cov, n=64)
        self.assertEqual(len(pts), 65)
        self.assertEqual(pts[0], pts[-1])  # closed
        det = sxx * syy - sxy * sxy
        for px, py in pts:
            dx, dy = px - 3.0, py + 1.0
            d2 = (syy * dx * dx - 2 * sxy * dx * dy + sxx * dy * dy) / det  # d' C^-1 d
            self.assertAlmostEqual(d2, 4.0, places=9)

    def test_axis_aligned_semi_axes_are_two_sd(self):
        pts = vl.ellipse_xy(0.0, 0.0, [0.01, 0, 0, 0, 0.0025, 0, 0, 0, 0])
        self.assertAlmostEqual(max(abs(x) for x, _ in pts), 0.2, places=9)
        self.assertAlmostEqual(max(abs(y) for _, y in pts), 0.1, delta=1e-3)

    def test_no_model_no_ellipse(self):
        nan = float("nan")
        self.assertIsNone(vl.ellipse_xy(0, 0, [0.01, nan, nan, nan, nan, nan, nan, nan, nan]))  # foot: var(x) only
        self.assertIsNone(vl.ellipse_xy(0, 0, [-1, 0, 0, 0, 1, 0, 0, 0, 0]))


class TheHeadingDifference(unittest.TestCase):
    def test_wrapped_to_half_a_turn_either_side(self):
        self.assertAlmostEqual(vl.heading_diff_deg(math.radians(359), math.radians(1)), -2.0, places=9)
        self.assertAlmostEqual(vl.heading_diff_deg(2 * math.pi + 0.1, 0.0), math.degrees(0.1), places=9)
        self.assertAlmostEqual(vl.heading_diff_deg(0.0, math.radians(90)), -90.0, places=9)
        self.assertTrue(math.isnan(vl.heading_diff_deg(float("nan"), 0.0)))

    def test_the_reference_is_fused_then_gyro_then_odom(self):
        self.assertEqual(vl.reference_method(["odom", "gyro", "fused"]), "fused")
        self.assertEqual(vl.reference_method(["odom", "gyro"]), "gyro")
        self.assertEqual(vl.reference_method(["foot_raw", "foot"]), "foot")
        self.assertIsNone(vl.reference_method([]))


class TheMethodTable(unittest.TestCase):
    def test_every_pose_channel_of_the_channel_table_has_its_method_and_a_colour_of_its_own(self):
        methods = vl.load_methods(top.channel_table_path())
        specs = top.load_channel_table()
        poses = {n for n in specs if n.startswith("CART_POSE_")}
        self.assertEqual({m.channel for m in methods}, poses)
        self.assertEqual(len({m.colour for m in methods}), len(methods))
        for m in methods:
            self.assertTrue(all(0 <= c <= 255 for c in m.colour), m.name)
            # cart_pose_t.METHOD_<NAME> is the id the registry gives
            self.assertEqual(getattr(mocart.cart_pose_t, "METHOD_" + m.name.upper()), m.id, m.name)
        self.assertEqual({m.name for m in methods if not m.offline_only}, {"foot_raw", "foot", "odom", "gyro", "fused"})
        for c in (mocart_view.MARKER_COLOUR, mocart_view.STANCE_COLOUR, mocart_view.FIDUCIAL_COLOUR):
            self.assertNotIn(c, {m.colour for m in methods})  # markers are not mistaken for a method

    def test_a_table_without_methods_is_an_error_naming_the_file(self):
        import tempfile
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            f.write('{"channels": []}')
        with self.assertRaisesRegex(ValueError, f.name):
            vl.load_methods(f.name)


class TheBusReader(unittest.TestCase):
    """LCM's datagrams (lcm_udpm.c's layout) put back into messages: short ones, fragmented ones, junk counted."""

    @staticmethod
    def short(seqno, channel, payload):
        return struct.pack(">II", mocart_udpm.MAGIC_SHORT, seqno) + channel.encode() + b"\0" + payload

    @staticmethod
    def fragments(seqno, channel, payload, size):
        chunks = [payload[i:i + size] for i in range(0, len(payload), size)]
        out = []
        for k, c in enumerate(chunks):
            head = struct.pack(">IIIIHH", mocart_udpm.MAGIC_LONG, seqno, len(payload), k * size, k, len(chunks))
            out.append(head + (channel.encode() + b"\0" if k == 0 else b"") + c)
        return out

    def feed(self, r, datagrams, sender=("127.0.0.1", 1)):
        got = []
        for d in datagrams:
            buf = bytearray(d)
            r.datagram(buf, len(buf), sender, lambda c, p: got.append((c, p)))
        return got

    def test_short_and_fragmented_messages_come_out_whole(self):
        r = mocart_udpm.Reassembler()
        big = bytes(range(256)) * 300  # 76800 bytes: more than one datagram
        got = self.feed(r, [self.short(1, "GYRO", b"abc")] + self.fragments(2, "MARKERS_WORLD", big, 30000)
                        + [self.short(3, "STATUS_GYRO", b"")])
        self.assertEqual(got, [("GYRO", b"abc"), ("MARKERS_WORLD", big), ("STATUS_GYRO", b"")])
        self.assertEqual((r.bad, r.incomplete), (0, 0))

    def test_junk_and_lost_fragments_are_counted_not_delivered(self):
        r = mocart_udpm.Reassembler()
        frags = self.fragments(7, "X", b"y" * 100, 40)
        got = self.feed(r, [b"junk", b"\0" * 12, frags[1], frags[0], frags[2]])  # 1 before 0: that one is lost
        self.assertEqual(got, [])
        self.assertEqual(r.bad, 3)
        got = self.feed(r, self.fragments(8, "X", b"z" * 100, 40))  # a new message: the old one never completes
        self.assertEqual(got, [("X", b"z" * 100)])

    def test_only_udpm_urls_are_read_by_it(self):
        self.assertEqual(mocart_udpm.parse_url("udpm://239.255.76.67:7667?ttl=1&recv_buf_size=8388608"),
                         ("239.255.76.67", 7667, {"ttl": "1", "recv_buf_size": "8388608"}))
        with self.assertRaises(ValueError):
            mocart_udpm.parse_url("memq://")


def monitor():
    return top.Monitor(top.load_channel_table(), top.generated_types(), start=T0)


class TheHealthRows(unittest.TestCase):
    def test_a_healthy_session_has_no_red_row_and_a_killed_driver_turns_its_rows_red_once(self):
        mon = monitor()
        s = Session(mon)
        s.run(T0, T0 + 4)
        rows = vl.health_rows(mon.snapshot(T0 + 4))
        self.assertEqual([r for r in rows if r.severity == vl.BAD], [])
        self.assertEqual({r.name for r in rows if r.kind == "process"}, set(Session.PROCESSES))
        ch = vl.Changes()
        self.assertEqual(ch.update(rows), [r for r in rows if r.severity != vl.OK])  # first look: only what is not ok
        # The gyro driver dies: no GYRO, no STATUS_GYRO.
        s.skip = {"GYRO", "STATUS_GYRO"}
        s.run(T0 + 4, T0 + 9)
        snap = mon.snapshot(T0 + 9)
        rows = vl.health_rows(snap)
        red = {(r.kind, r.name) for r in rows if r.severity == vl.BAD}
        self.assertIn(("process", "gyro"), red)
        self.assertIn(("channel", "GYRO"), red)
        self.assertNotIn(("channel", "ENCODERS"), red)
        changed = ch.update(rows)
        self.assertIn(("process", "gyro"), {(r.kind, r.name) for r in changed if r.severity == vl.BAD})
        self.assertEqual(ch.update(rows), [])  # still red: no new line
        md = vl.health_markdown(snap, rows)
        self.assertIn("attention needed", md)
        self.assertRegex(md, r"\| gyro \| \*\*ATTENTION\*\* \| gyro silent")
        self.assertEqual(vl.verdict(snap)[0], vl.BAD)


class TheHealthBoard(unittest.TestCase):
    def test_processes_go_down_the_first_column_channels_row_by_row_and_no_box_moves(self):
        b = vl.Board(columns=3)
        rows = [vl.Row("channel", "GYRO", "", vl.OK), vl.Row("process", "gyro", "", vl.OK),
                vl.Row("channel", "MOCAP", "", vl.WARN), vl.Row("pose", "fused", "", vl.BAD),
                vl.Row("channel", "ENCODERS", "", vl.BAD), vl.Row("recorder", "recorder", "", vl.BAD),
                vl.Row("process", "mocap", "", vl.BAD)]
        W, H = vl.Board.CELL_W, vl.Board.CELL_H
        first = {name: (xy, colour) for name, xy, colour, _ in b.boxes(rows)}
        self.assertEqual(first, {"GYRO": ((W, 0.0), vl.BOARD_OK), "gyro": ((0.0, 0.0), vl.BOARD_OK),
                                 "MOCAP": ((2 * W, 0.0), vl.BOARD_WARN), "ENCODERS": ((W, H), vl.BOARD_BAD),
                                 "mocap": ((0.0, H), vl.BOARD_BAD)})  # the pose and the recorder are not on it
        # A channel seen first now goes after the others; one that went comes back to its place; states recoloured.
        later = [vl.Row("channel", "STATUS_GYRO", "", vl.BAD), vl.Row("channel", "ENCODERS", "", vl.OK),
                 vl.Row("process", "gyro", "", vl.BAD), vl.Row("channel", "GYRO", "", vl.BAD)]
        b.boxes(later)
        again = {name: (xy, colour) for name, xy, colour, _ in b.boxes(later + rows[2:3])}
        self.assertEqual(again["STATUS_GYRO"], ((2 * W, H), vl.BOARD_BAD))
        self.assertEqual(again["ENCODERS"], ((W, H), vl.BOARD_OK))
        self.assertEqual(again["GYRO"], ((W, 0.0), vl.BOARD_BAD))
        self.assertEqual(again["gyro"], ((0.0, 0.0), vl.BOARD_BAD))
        self.assertEqual(again["MOCAP"], ((2 * W, 0.0), vl.BOARD_WARN))
        self.assertNotIn("mocap", again)  # a row that is not there: no box, its place kept
        self.assertEqual(b.place("process", "mocap"), (0, 1))
        (x0, x1), (y0, y1) = b.bounds()
        self.assertEqual((x0, x1), (-W / 2, 2.5 * W))  # three columns whole
        self.assertEqual((y0, y1), (-H / 2, vl.Board.LINES * H))  # LINES lines and the last one's label
        with self.assertRaises(ValueError):
            vl.Board(columns=1)

    def test_a_killed_driver_turns_its_boxes_red_in_place_and_the_others_stay_green(self):
        mon = monitor()
        s = Session(mon)
        s.run(T0, T0 + 4)
        b = vl.Board()
        before = {n: (xy, c) for n, xy, c, _ in b.boxes(vl.health_rows(mon.snapshot(T0 + 4)))}
        self.assertEqual({c for _, c in before.values()}, {vl.BOARD_OK})
        self.assertTrue(set(Session.PROCESSES) <= set(before))
        s.skip = {"GYRO", "STATUS_GYRO"}
        s.run(T0 + 4, T0 + 9)
        after = {n: (xy, c) for n, xy, c, _ in b.boxes(vl.health_rows(mon.snapshot(T0 + 9)))}
        red = {n for n, (_, c) in after.items() if c == vl.BOARD_BAD}
        self.assertEqual(red, {"gyro", "GYRO", "STATUS_GYRO"})
        for n, (xy, _) in before.items():
            self.assertEqual(after[n][0], xy)  # nothing moved
        self.assertEqual(len({xy for xy, _ in after.values()}), len(after))  # one place each

    def test_its_colours_are_apart_from_every_method_the_markers_and_each_other(self):
        others = {m.name: m.colour for m in vl.load_methods(top.channel_table_path())}
        others["marker"] = mocart_view.MARKER_COLOUR
        board = {"ok": vl.BOARD_OK, "warn": vl.BOARD_WARN, "bad": vl.BOARD_BAD}
        for name, c in board.items():
            for other, o in list(others.items()) + [(k, v) for k, v in board.items() if k != name]:
                apart = max(abs(a - b) for a, b in zip(c, o))
                self.assertGreaterEqual(apart, vl.BOARD_APART, f"board {name} {c} and {other} {o}")


class ThePlotRows(unittest.TestCase):
    """STATUS and RECORDER_STATUS as rows of several series per entity (view_logic.Rows), sent once per BATCH_S."""

    def test_rows_are_kept_per_entity_until_taken_and_their_width_never_changes(self):
        r = vl.Rows()
        self.assertTrue(r.add("plots/status/gyro", 1.0, [0, 0, 0, 0]))  # first seen: its series' names to log
        self.assertFalse(r.add("plots/status/gyro", 2.0, [1, 0, 0, 0]))
        self.assertTrue(r.add("plots/recorder", 1.5, [0.0] * 7))
        self.assertEqual(r.take(), [("plots/status/gyro", [1.0, 2.0], [[0, 0, 0, 0], [1, 0, 0, 0]]),
                                    ("plots/recorder", [1.5], [[0.0] * 7])])
        self.assertEqual(r.take(), [])  # nothing new: nothing to send
        with self.assertRaises(ValueError):
            r.add("plots/status/gyro", 3.0, [1, 2])

    def test_status_counters_and_rates(self):
        m = status("gyro", restarts=2)
        m.errors, m.drops, m.seq_gaps = 1, 2, 3
        self.assertEqual(vl.status_values(m, {"restarts": 2}), [1.0, 2.0, 3.0, 2.0])
        self.assertEqual(len(vl.status_values(m, {})), len(vl.STATUS_SERIES))
        self.assertIsNone(vl.status_rates(None, 1_000_000, 10, 5))  # the first: no rate yet
        self.assertEqual(vl.status_rates((1_000_000, 10, 5), 3_000_000, 2010, 5), [1000.0, 0.0])  # over 2 s
        self.assertEqual(vl.status_rates((1_000_000, 10, 5), 2_000_000, 0, 0), [0.0, 0.0])  # restarted: not < 0
        self.assertIsNone(vl.status_rates((2_000_000, 10, 5), 2_000_000, 20, 5))  # not later: no rate

    def test_recorder_values(self):
        m = recorder(1, ["GYRO", "ENCODERS"], [10, 20])
        m.queued_messages, m.queued_bytes, m.cap_drops, m.unwritten = 7, 3 * 2**20, 1, 2
        m.channel_seq_gaps = [4, -1]  # -1: unknown, not counted
        v = vl.recorder_values(m)
        self.assertEqual(len(v), len(vl.RECORDER_SERIES))
        self.assertEqual(v, [7.0, 3.0, 1.0, 0.0, 2.0, 0.0, 4.0])

    def test_the_view_sends_each_process_status_as_one_entity_with_every_message_a_row(self):
        rr = FakeRerun()
        view = mocart_view.View(rr, monitor(), vl.load_methods(top.channel_table_path()), top.generated_types(),
                                live=True)
        view.tick(T0 - 1.0)  # live, before any message: its health has no session time to be plotted at
        n = 12
        for k in range(n):  # 12 s of two processes' STATUS at 1 Hz, the recorder's too
            t = T0 + k
            for name in ("gyro", "estimator"):
                m = status(name)
                m.utime, m.messages_in, m.errors = int(1.7e15) + k * 1_000_000, 100 * k, k
                view.feed(f"STATUS_{name.upper()}", m.encode(), t)
            r = recorder(k, ["GYRO"], [k])
            r.utime = int(1.7e15) + k * 1_000_000
            view.feed("RECORDER_STATUS", r.encode(), t)
            view.tick(t)
        view.flush(T0 + n)
        sent = [p for p, a in rr.logged if a[0] == "columns"]
        self.assertEqual(set(sent), {"plots/status/gyro", "plots/status/estimator", "plots/status_rates/gyro",
                                     "plots/status_rates/estimator", "plots/recorder", "health/attention"})
        # Sent once per BATCH_S (and at the end), not once per message: n messages in a few sends.
        self.assertLessEqual(sent.count("plots/status/gyro"), n / mocart_view.BATCH_S + 2)
        rows = [row for a in rr.at("plots/status/gyro", "columns") for row in a[2]]
        self.assertEqual(len(rows), n)  # every message a row
        attention = [t for a in rr.at("health/attention", "columns") for t in a[1]]
        self.assertGreaterEqual(min(attention), 1.7e9)  # every row at the session's time, none at the clock's
        self.assertEqual([row[0] for row in rows], [float(k) for k in range(n)])  # errors, in order
        rates = [row for a in rr.at("plots/status_rates/gyro", "columns") for row in a[2]]
        self.assertEqual(rates, [[100.0, 0.0]] * (n - 1))  # from the second message on
        names = rr.at("plots/status/gyro", "SeriesLines")
        self.assertEqual(names[0][2]["names"], [f"gyro {k}" for k in vl.STATUS_SERIES])
        self.assertEqual(sum(len(a[2]) for a in rr.at("plots/recorder", "columns")), n)


class TheView(unittest.TestCase):
    """The view fed a session at SPEED x 100 Hz for 5 s: every message counted, the scene decimated to HZ."""

    def feed_session(self, seconds=5.0, **kw):
        rr = FakeRerun()
        mon = monitor()
        methods = vl.load_methods(top.channel_table_path())
        view = mocart_view.View(rr, mon, methods, top.generated_types(), hz=HZ,
                                feet=({"L_HEEL", "L_TOE"}, {"R_HEEL", "R_TOE"}), live=True)
        fed = {}
        dt = 1.0 / (SPEED * SENSOR_HZ)
        n = int(seconds / dt)
        for k in range(n):
            t = T0 + k * dt
            utime = int(1.7e15) + int(k * dt * SPEED * 1e6)
            cov = [0.01 * k * dt, 0, 0, 0, 0.0025, 0, 0, 0, 1e-4]
            for ch, method in (("CART_POSE_ODOM", 3), ("CART_POSE_FUSED", 5)):
                m = msg(mocart.cart_pose_t, utime=utime, seq=k, method=method, x_m=0.01 * k, y_m=0.0, yaw_rad=0.1,
                        forward_speed_mps=1.0, covariance=cov, valid=True)
                self.send(view, fed, ch, m, t)
            marks = []
            for label, x, z in (("L_HEEL", 0.0, 0.0), ("L_TOE", 0.2, 0.0), ("R_HEEL", 0.5, 0.1), ("R_TOE", 0.7, 0.1),
                                ("FID_01_A", 5.0, 0.0), ("HEAD", 0.3, 1.7)):
                marks.append(msg(mocart.marker_t, label=label, x_m=x + 0.01 * k, y_m=0.0, z_m=z, visible=True))
            marks.append(msg(mocart.marker_t, label="HIDDEN", x_m=float("nan"), y_m=float("nan"),
                             z_m=float("nan"), visible=False))
            self.send(view, fed, "MARKERS_WORLD", msg(mocart.markers_world_t, utime=utime, seq=k,
                                                      num_markers=len(marks), markers=marks), t)
            self.send(view, fed, "GROUND_TRUTH", msg(mocart.ground_truth_t, utime=utime, seq=k, x_m=0.01 * k,
                                                     stance=1, forward_speed_mps=1.0), t)
            view.tick(t)
        view.flush(T0 + seconds)
        return rr, view, fed

    def send(self, view, fed, ch, m, t):
        view.feed(ch, m.encode(), t)
        fed[ch] = fed.get(ch, 0) + 1

    def test_every_message_is_counted_and_the_scene_is_drawn_at_the_display_rate(self):
        rr, view, fed = self.feed_session()
        self.assertEqual({c: n for c, n in view.counts().items() if c in fed}, fed)
        frames = len(rr.at("world/markers"))
        self.assertAlmostEqual(frames, 5 * HZ, delta=2)  # 200 msg/s in, 30 Hz drawn (+ the last one at the end)
        # Sent once a second of display time (and what is left at the end), each frame at its own time
        self.assertAlmostEqual(rr.sends["world/markers"], 5 / mocart_view.SCENE_SEND_S, delta=1.01)
        ts = rr.row_times["world/markers"]
        self.assertEqual(ts, sorted(ts))
        self.assertAlmostEqual(ts[-1] - ts[0], 5 * SPEED, delta=0.1)
        poses = rr.at("world/poses")
        self.assertAlmostEqual(len(poses), 5 * HZ, delta=2)
        # Every frame in full: the methods heard so far, in registry order, with their colours
        for _, _, kw in poses:
            self.assertEqual(len(kw["labels"]), len(kw["origins"]))
            self.assertEqual(len(kw["colors"]), len(kw["origins"]))
        self.assertEqual(poses[-1][2]["labels"], ["odom", "fused", "truth"])
        odom = [m for m in view.methods.values() if m.name == "odom"][0]
        self.assertEqual(poses[-1][2]["colors"][0], mocart_view.packed([odom.colour])[0])
        self.assertEqual(len(poses[-1][2]["origins"]), 3)
        self.assertAlmostEqual(poses[-1][2]["vectors"][0][0], 0.6 * math.cos(0.1), delta=1e-6)
        # Paths and plots sampled at 10 Hz, sent in strips and columns of 10 samples (and what is left at the end).
        path = rr.at("world/methods/fused/path")
        points = sum(len(a[1][0][0]) for a in path) - (len(path) - 1)  # each strip starts at the last one's end
        self.assertAlmostEqual(points, 5 * mocart_view.SLOW_HZ, delta=2)
        self.assertAlmostEqual(len(rr.samples("plots/speed/odom")), 5 * mocart_view.SLOW_HZ, delta=2)
        self.assertEqual(rr.at("world/methods/gyro/path"), [])  # a method never heard is not drawn
        board = rr.at("health/board", "Boxes2D")
        # The board when a box changed (a channel first heard), never the same boxes twice in a row; the summary with
        # it, and every BATCH_S besides.
        self.assertGreaterEqual(len(board), 1)
        self.assertLessEqual(len(board), len(rr.at("health/summary")))
        for a, b in zip(board, board[1:]):
            self.assertNotEqual((a[2]["labels"], a[2]["colors"]), (b[2]["labels"], b[2]["colors"]))
        kw = board[-1][2]
        self.assertIn("CART_POSE_ODOM", kw["labels"])
        self.assertEqual(len(kw["centers"]), len(kw["labels"]))
        self.assertEqual(len(kw["colors"]), len(kw["labels"]))
        counts = mocart_view.parse_counts(rr.at("view/counts")[-1][1][0])
        self.assertEqual(counts["MARKERS_WORLD"][0], fed["MARKERS_WORLD"])  # the last count: every message
        self.assertEqual(counts["MARKERS_WORLD"][1], frames)

    def test_a_log_the_recorder_did_not_write_does_not_expect_its_status(self):
        rr, view, _ = self.feed_session(seconds=12.0)
        now = T0 + 12.0
        stale = [t for _, t in view.monitor.snapshot(now)["issues"] if "RECORDER_STATUS" in t]
        self.assertTrue(stale)  # on a live bus: nothing records, ATTENTION
        view.recorder_absent()
        self.assertEqual([t for _, t in view.monitor.snapshot(now)["issues"] if "RECORDER_STATUS" in t], [])

    def test_markers_are_labelled_the_stance_foot_marked_and_fiducials_apart(self):
        rr, view, _ = self.feed_session(seconds=1.0)
        frames = rr.at("world/markers")
        self.assertGreater(len(frames), 20)
        # Every frame with its labels, colours and sizes (the first before GROUND_TRUTH was decoded: no stance yet)
        self.assertEqual({a[0] for a in frames}, {"Points3D.batches"})
        c = mocart_view
        for _, _, kw in frames:
            self.assertEqual(kw["labels"], ["L_HEEL", "L_TOE", "R_HEEL", "R_TOE", "FID_01_A", "HEAD"])  # not the hidden
            self.assertEqual(len(kw["positions"]), 6)
            self.assertEqual(len(kw["colors"]), 6)
            self.assertEqual(len(kw["radii"]), 6)
        kw = frames[-1][2]
        self.assertAlmostEqual(kw["positions"][5][2], 1.7, delta=1e-6)  # HEAD's z
        # GROUND_TRUTH says left: the left foot's markers in the stance colour, larger
        self.assertEqual(kw["colors"], c.packed([c.STANCE_COLOUR] * 2 + [c.MARKER_COLOUR] * 2
                                                + [c.FIDUCIAL_COLOUR, c.MARKER_COLOUR]).tolist())
        self.assertEqual(kw["radii"], [c.STANCE_RADIUS] * 2 + [c.MARKER_RADIUS] * 2 + [c.FIXED_RADIUS, c.MARKER_RADIUS])
        self.assertEqual(frames[0][2]["colors"][0], c.packed([c.MARKER_COLOUR])[0])  # no stance known yet

    def test_the_ellipse_follows_the_pose_covariance_and_heading_differences_are_against_fused(self):
        rr, view, _ = self.feed_session(seconds=1.0)
        _, _, kw = rr.at("world/ellipses")[-1]
        self.assertEqual(len(kw["strips"]), 2)  # odom and fused
        self.assertEqual(len(kw["colors"]), 2)
        xs = [p[0] for p in kw["strips"][0]]
        last = view.poses["odom"]
        # rerun's positions are float32: 1e-7 m at half a metre
        self.assertAlmostEqual((max(xs) - min(xs)) / 2, 2 * math.sqrt(last.covariance[0]), delta=1e-6)
        diffs = rr.samples("plots/heading_diff/odom")
        self.assertTrue(diffs)
        self.assertEqual([d for d in diffs if d != 0.0], [])  # the same yaw as fused: 0 deg
        self.assertEqual(rr.at("plots/heading_diff/fused"), [])  # the reference has none


class TheExitCodes(unittest.TestCase):
    """docs/tools.md, Exit codes: 2 a bad command line, 3 an input that is not there or not a log (no recording left
    behind), 1 a port that is taken (before anything is written)."""

    def run_main(self, *args):
        import contextlib
        import io
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            try:
                rc = mocart_view.main(list(args))
            except SystemExit as e:  # argparse
                rc = e.code
        return rc, err.getvalue()

    def test_bad_command_lines_are_2(self):
        self.assertEqual(self.run_main("--bogus")[0], 2)
        self.assertEqual(self.run_main("--hz", "0")[0], 2)
        self.assertEqual(self.run_main("--web-port", "9000", "--grpc-port", "9000")[0], 2)

    def test_inputs_that_are_not_there_or_not_logs_are_3_and_leave_no_recording(self):
        import os
        import tempfile
        with tempfile.TemporaryDirectory() as d:
            rc, err = self.run_main(os.path.join(d, "missing.lcmlog"))
            self.assertEqual(rc, 3)
            self.assertIn("no such file", err)
            junk = os.path.join(d, "junk.lcmlog")
            with open(junk, "w") as f:
                f.write("not a log\n")
            rc, err = self.run_main(junk, "--no-serve", "--rrd", os.path.join(d, "junk.rrd"))
            self.assertEqual(rc, 3)
            self.assertIn("not an LCM log", err)
            self.assertFalse(os.path.exists(os.path.join(d, "junk.rrd")))
            self.assertEqual(self.run_main(d)[0], 3)  # a folder with no *.lcmlog

    def test_a_port_that_is_taken_is_1_before_anything_is_written(self):
        import os
        import socket
        import tempfile
        with socket.socket() as s, tempfile.TemporaryDirectory() as d:
            s.bind(("127.0.0.1", 0))
            s.listen()
            taken = s.getsockname()[1]
            log = os.path.join(d, "x.lcmlog")
            with open(log, "w") as f:
                f.write("x")
            rc, err = self.run_main(log, "--grpc-port", str(taken), "--web-port", str(taken + 1 if taken < 65535
                                                                                       else taken - 1))
            self.assertEqual(rc, 1)
            self.assertIn("Address already in use", err)
            self.assertFalse(os.path.exists(os.path.join(d, "x.rrd")))


if __name__ == "__main__":
    unittest.main()
