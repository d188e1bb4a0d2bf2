"""mocart-top's logic (tools/top/mocart_top.py): the channel table it reads, rates, gaps, staleness, silent processes,
the recorder, poses and the verdict, fed made-up messages with made-up receive times (no bus, no clock)."""
import math
import os
import re
import unittest

import mocart
import mocart_top as top

SPEED = 2.0         # the simulated session's speed factor (SESSION_INFO)
SENSOR_HZ = 100.0   # sim.*.rate_hz defaults: on the bus at SPEED times this
T0 = 1000.0         # the monitor's start, s
RATE_TOL = 0.02     # measured rate within 2 % of the fed one (the feed is exact; the window edges cost one message)


def msg(cls, **fields):
    m = cls()
    for k, v in fields.items():
        setattr(m, k, v)
    return m


def status(name, state="running", **c):
    c = {"restarts": 0, "clock_offset_us": 0, "clock_samples": 0, **c}
    return msg(mocart.status_t, process=f"mocart-{name}", host="h", pid=42, state=state, num_counters=len(c),
               counter_names=list(c), counter_values=list(c.values()))


def pose(method, seq, valid=True, distance=1.0, stale=0):
    cov = [float("nan")] * 9
    cov[0] = 0.01
    return msg(mocart.cart_pose_t, seq=seq, method=method, x_m=distance, distance_m=distance, valid=valid,
               covariance=cov, stale_inputs=stale)


def recorder(seq, channels, received):
    n = len(channels)
    return msg(mocart.recorder_status_t, seq=seq, state="running", num_channels=n, channel=channels,
               channel_received=received, channel_cap_drops=[0] * n, channel_seq_gaps=[0] * n,
               channel_last_seq=[0] * n, kernel_drops=0, recv_buf_bytes=1 << 20, queue_cap_bytes=256 << 20)


class Session:
    """A healthy live session at SPEED: the three inputs (the markers on MOCAP_POINTS) and the estimator's outputs
    (MARKERS_WORLD_POINTS among them) at SPEED * 100 Hz, MOCAP_LAYOUT and MARKERS_WORLD_LAYOUT once a second of frame
    time (SPEED Hz), STATUS and RECORDER_STATUS at 1 Hz, SESSION_INFO at SPEED Hz. legacy: an old producer's session,
    the markers on MOCAP and MARKERS_WORLD (labels in every frame, no layouts)."""

    PROCESSES = ("encoders", "gyro", "mocap", "estimator", "record")

    def __init__(self, mon, skip=(), legacy=False):
        self.mon, self.skip, self.seq, self.legacy = mon, set(skip), {}, legacy

    def send(self, ch, m, t):
        if ch not in self.skip:
            self.mon.feed(ch, m.encode(), t)

    def run(self, t_from, t_to):
        dt = 1.0 / (SPEED * SENSOR_HZ)
        k0, k1 = int(round(t_from / dt)), int(round(t_to / dt))
        for k in range(k0, k1):
            t = k * dt
            n = self.seq[k] = k - k0 + self.seq.get("base", 0)
            self.send("ENCODERS", msg(mocart.encoders_t, seq=n), t)
            self.send("GYRO", msg(mocart.gyro_t, seq=n, valid=True, dt_s=0.01), t)
            layout = not self.legacy and k % int(SENSOR_HZ) == 0  # once a second of frame time
            if self.legacy:
                self.send("MOCAP", msg(mocart.mocap_frame_t, seq=n), t)
            else:
                if layout:
                    self.send("MOCAP_LAYOUT", msg(mocart.marker_layout_t, seq=n // int(SENSOR_HZ)), t)
                self.send("MOCAP_POINTS", msg(mocart.mocap_points_t, seq=n), t)
            for ch, method in (("CART_POSE_FOOT", 1), ("CART_POSE_FOOT_RAW", 2), ("CART_POSE_ODOM", 3),
                               ("CART_POSE_GYRO", 4), ("CART_POSE_FUSED", 5)):
                self.send(ch, pose(method, n), t)
            if self.legacy:
                self.send("MARKERS_WORLD", msg(mocart.markers_world_t, seq=n), t)
            else:
                if layout:
                    self.send("MARKERS_WORLD_LAYOUT", msg(mocart.marker_layout_t, seq=n // int(SENSOR_HZ)), t)
                self.send("MARKERS_WORLD_POINTS", msg(mocart.markers_world_points_t, seq=n), t)
            if k % int(SPEED * SENSOR_HZ) == 0:
                for p in self.PROCESSES:
                    self.send("STATUS_" + p.upper(), status(p), t)
                rec = recorder(k // int(SPEED * SENSOR_HZ), ["ENCODERS", "STATUS_GYRO"], [k, 3])
                self.send("RECORDER_STATUS", rec, t)
            if k % int(SENSOR_HZ) == 0:
                self.send("SESSION_INFO", msg(mocart.session_info_t, speed_factor=SPEED), t)
        self.seq["base"] = self.seq.get("base", 0) + k1 - k0


def monitor(**kw):
    return top.Monitor(top.load_channel_table(), top.generated_types(), start=T0, **kw)


def row(snap, section, name):
    for cells, sev in snap[section]:
        if cells[0] == name:
            return cells, sev
    raise AssertionError(f"no row {name} in {section}: {[c[0] for c, _ in snap[section]]}")


def bad(snap):
    return [t for s, t in snap["issues"] if s == top.BAD]


class ChannelTable(unittest.TestCase):
    def test_the_built_table_gives_types_rates_and_what_a_live_bus_carries(self):
        specs = top.load_channel_table()
        for ch in ("ENCODERS", "GYRO", "MOCAP_POINTS"):
            self.assertEqual(specs[ch].hz, SENSOR_HZ)
            self.assertTrue(specs[ch].sim_time and specs[ch].always, ch)
        self.assertEqual(specs["CART_POSE_ODOM"].per, "ENCODERS")
        self.assertEqual(specs["CART_POSE_FOOT"].per, "MOCAP_POINTS")
        self.assertEqual(specs["MARKERS_WORLD_POINTS"].per, "MOCAP_POINTS")
        self.assertTrue(specs["CART_POSE_FUSED"].always and specs["MARKERS_WORLD_POINTS"].always)
        for ch in ("MOCAP_LAYOUT", "MARKERS_WORLD_LAYOUT"):  # once a second of frame time: a floor
            self.assertEqual(specs[ch].hz, 1.0)
            self.assertTrue(specs[ch].sim_time and specs[ch].always and specs[ch].numbered, ch)
            self.assertTrue(specs[ch].rate_at_least, ch)
        self.assertFalse(any(specs[ch].rate_at_least for ch in ("MOCAP_POINTS", "MOCAP", "ENCODERS")))
        for ch in ("MOCAP", "MARKERS_WORLD"):  # the legacy forms: still read, no longer published
            self.assertFalse(specs[ch].always, ch)
        for ch in ("CART_POSE_FUSED_SMOOTHED", "CART_POSE_FOOT_SMOOTHED", "MARKERS_WORLD_SMOOTHED",
                   "MARKERS_WORLD_SMOOTHED_POINTS", "MARKERS_WORLD_SMOOTHED_LAYOUT", "LOG_METADATA"):
            self.assertTrue(specs[ch].log_only and not specs[ch].always, ch)
        self.assertFalse(specs["GROUND_TRUTH"].always)  # simulation only
        self.assertEqual(specs["RECORDER_STATUS"].hz, 1.0)
        self.assertEqual(top.successor(specs, specs["MOCAP"]).name, "MOCAP_POINTS")
        self.assertEqual(top.successor(specs, specs["MARKERS_WORLD"]).name, "MARKERS_WORLD_POINTS")
        self.assertIsNone(top.successor(specs, specs["MOCAP_POINTS"]))
        self.assertEqual([top.legacy_form(c) for c in ("MOCAP_POINTS", "MARKERS_WORLD_LAYOUT", "MOCAP", "GYRO")],
                         ["MOCAP", "MARKERS_WORLD", None, None])
        self.assertEqual(top.find_spec(specs, "STATUS_ESTIMATOR").type_name, "status_t")
        self.assertIsNone(top.find_spec(specs, "STATUS_lower"))
        self.assertIsNone(top.find_spec(specs, "ROS_ODOM"))
        for s in specs.values():  # every row names a type the build generates
            self.assertIn(s.type_name, top.generated_types(), s.name)
        self.assertTrue(specs["ENCODERS"].numbered and specs["CART_POSE_GYRO"].numbered)
        self.assertFalse(specs["ESTIMATOR_ACK"].numbered or specs["RECORDER_STATUS"].numbered)

    def test_a_damaged_table_is_an_error_naming_the_file(self):
        import tempfile
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            f.write('{"channels": [{"name": "X"}]}')
        try:
            with self.assertRaisesRegex(ValueError, f.name):
                top.load_channel_table(f.name)
        finally:
            os.unlink(f.name)


class Channels(unittest.TestCase):
    def test_a_healthy_session_needs_no_attention_and_rates_follow_the_speed(self):
        mon = monitor()
        Session(mon).run(T0, T0 + 12.0)
        snap = mon.snapshot(T0 + 12.0)
        self.assertEqual(bad(snap), [])
        self.assertEqual(snap["speed"], SPEED)
        cells, _ = row(snap, "channels", "ENCODERS")
        self.assertAlmostEqual(float(cells[2]), SPEED * SENSOR_HZ, delta=RATE_TOL * SPEED * SENSOR_HZ)
        self.assertAlmostEqual(float(cells[3]), SPEED * SENSOR_HZ, delta=RATE_TOL * SPEED * SENSOR_HZ)
        self.assertEqual(cells[4], f"{SPEED * SENSOR_HZ:.0f}")
        self.assertEqual(row(snap, "channels", "CART_POSE_FOOT")[0][4], f"{SPEED * SENSOR_HZ:.0f}")
        self.assertEqual(cells[9], "ok")
        names = [c[0] for c, _ in snap["channels"]]
        self.assertFalse({"MOCAP", "MARKERS_WORLD"} & set(names))  # the legacy forms: not expected
        self.assertEqual([c[0] for c, _ in snap["processes"]], sorted(Session.PROCESSES))
        self.assertEqual({c[0] for c, _ in snap["poses"]}, {"foot", "foot_raw", "odom", "gyro", "fused"})
        text = "\n".join(top.render(snap, "udpm://x", colour=False))
        self.assertNotIn("\x1b", text)
        self.assertIn("verdict: ok", text)

    def test_rates_of_channels_that_start_late_stop_or_tick_slowly(self):
        mon = monitor()
        Session(mon).run(T0 + 3.0, T0 + 5.0)  # the session starts 3 s after this tool
        snap = mon.snapshot(T0 + 5.0)
        for col in (2, 3):
            self.assertAlmostEqual(float(row(snap, "channels", "ENCODERS")[0][col]), SPEED * SENSOR_HZ,
                                   delta=RATE_TOL * SPEED * SENSOR_HZ)
        # A 1 Hz STATUS heard twice: 1 msg/s, not 2 (its first message came just after this tool started).
        self.assertAlmostEqual(float(row(snap, "channels", "STATUS_ESTIMATOR")[0][3]), 1.0, delta=0.01)
        # It stops: 3 s later its 1 s rate is 0 and its 10 s rate the 2 s of messages over the 8 s listened.
        snap = mon.snapshot(T0 + 8.0)
        self.assertEqual(float(row(snap, "channels", "ENCODERS")[0][2]), 0.0)
        self.assertAlmostEqual(float(row(snap, "channels", "ENCODERS")[0][3]), 2 * SPEED * SENSOR_HZ / 8.0,
                               delta=RATE_TOL * SPEED * SENSOR_HZ)

    def test_gaps_duplicates_and_undecodable_messages_are_counted_and_flagged(self):
        mon = monitor()
        Session(mon).run(T0, T0 + 3.0)
        t = T0 + 3.0
        mon.feed("ENCODERS", msg(mocart.encoders_t, seq=10000).encode(), t)       # a jump: gaps
        mon.feed("ENCODERS", msg(mocart.encoders_t, seq=10000).encode(), t)       # the same again: back
        mon.feed("ENCODERS", b"\x00" * 7, t)                                      # truncated: undecodable
        last = 3 * int(SPEED * SENSOR_HZ) - 1
        snap = mon.snapshot(t)
        cells, sev = row(snap, "channels", "ENCODERS")
        self.assertEqual(int(cells[5]), 10000 - last - 1)
        self.assertEqual(int(cells[6]), 1)
        self.assertEqual(int(cells[8]), 1)
        self.assertEqual(cells[9], "LOSS")
        self.assertEqual((sev[5], sev[6], sev[8]), (top.BAD, top.BAD, top.BAD))
        self.assertEqual(len([i for i in bad(snap) if i.startswith("ENCODERS")]), 3)
        # Ten seconds later the counts stay, the attention goes.
        Session(mon).run(t, t + top.RECENT_S + 1)
        snap = mon.snapshot(t + top.RECENT_S + 1)
        self.assertEqual(int(row(snap, "channels", "ENCODERS")[0][5]), 10000 - last - 1)
        self.assertEqual([i for i in bad(snap) if i.startswith("ENCODERS")], [])

    def test_gaps_while_this_tools_own_socket_drops_are_only_a_warning(self):
        mon = monitor()
        mon.note_own_drops(T0, 0)
        Session(mon).run(T0, T0 + 2.0)
        mon.feed("GYRO", msg(mocart.gyro_t, seq=10 ** 6).encode(), T0 + 2.0)
        mon.note_own_drops(T0 + 2.0, 5)
        snap = mon.snapshot(T0 + 2.0)
        cells, sev = row(snap, "channels", "GYRO")
        self.assertEqual((cells[9], sev[5]), ("LOSS", top.WARN))
        self.assertTrue(any(s == top.WARN and "own socket dropped 5" in t for s, t in snap["issues"]))
        self.assertEqual(bad(snap), [])

    def test_seq_is_read_where_every_numbered_type_keeps_it(self):
        types = top.generated_types()
        numbered = {s.type_name for s in top.load_channel_table().values() if s.numbered}
        self.assertIn("encoders_t", numbered)
        for name in numbered:  # the fast path reads bytes 16-24 (after the fingerprint and utime)
            m = types[name]()
            m.utime, m.seq = 111, 123456789
            if hasattr(m, "covariance"):
                m.covariance = [0.0] * 9
            self.assertEqual(top.struct.unpack_from(">q", m.encode(), 16)[0], 123456789, name)

    def test_a_truncated_message_with_the_right_fingerprint_is_undecodable_when_shown(self):
        mon = monitor()
        good = pose(5, 0).encode()
        mon.feed("CART_POSE_FUSED", good[:40], T0 + 0.1)
        snap = mon.snapshot(T0 + 0.1)
        self.assertEqual(row(snap, "channels", "CART_POSE_FUSED")[0][8], "1")
        self.assertTrue(any("CART_POSE_FUSED: 1 undecodable" in t for t in bad(snap)))

    def test_a_channel_that_stops_is_stale_and_one_never_heard_is_flagged(self):
        mon = monitor()
        Session(mon, skip={"MOCAP_POINTS"}).run(T0, T0 + 3.0)
        s = Session(mon, skip={"MOCAP_POINTS", "GYRO"})
        s.seq["base"] = 3 * int(SPEED * SENSOR_HZ)
        s.run(T0 + 3.0, T0 + 5.0)
        snap = mon.snapshot(T0 + 5.0)
        self.assertEqual(row(snap, "channels", "GYRO")[0][9], "STALE")
        self.assertEqual(row(snap, "channels", "MOCAP_POINTS")[0][9], "STALE")   # never heard, but always expected
        self.assertEqual(row(snap, "channels", "ENCODERS")[0][9], "ok")
        self.assertEqual(row(snap, "channels", "MOCAP_LAYOUT")[0][9], "ok")
        self.assertTrue(any(i.startswith("GYRO: stale") for i in bad(snap)))
        self.assertTrue(any(i.startswith("MOCAP_POINTS: no message") for i in bad(snap)))
        self.assertNotIn("MOCAP", [c[0] for c, _ in snap["channels"]])  # the legacy form is not missing

    def test_the_compact_marker_channels_are_judged_at_the_tables_rates(self):
        mon = monitor()
        Session(mon).run(T0, T0 + 12.0)
        snap = mon.snapshot(T0 + 12.0)
        self.assertEqual(bad(snap), [])
        for ch, hz in (("MOCAP_POINTS", SPEED * SENSOR_HZ), ("MARKERS_WORLD_POINTS", SPEED * SENSOR_HZ),
                       ("MOCAP_LAYOUT", SPEED), ("MARKERS_WORLD_LAYOUT", SPEED)):
            cells, _ = row(snap, "channels", ch)
            self.assertEqual((cells[4], cells[9]), (f"{hz:.0f}", "ok"), ch)
            self.assertAlmostEqual(float(cells[3]), hz, delta=max(RATE_TOL * hz, 0.11), msg=ch)
        self.assertEqual(row(snap, "channels", "MOCAP_POINTS")[0][1], "mocap_points_t")
        self.assertEqual(row(snap, "channels", "MOCAP_LAYOUT")[0][1], "marker_layout_t")
        # seq gaps, and a stopped layout channel is stale while its points go on
        t = T0 + 12.0
        mon.feed("MOCAP_POINTS", msg(mocart.mocap_points_t, seq=10 ** 6).encode(), t)
        s = Session(mon, skip={"MOCAP_LAYOUT"})
        s.seq["base"] = 12 * int(SPEED * SENSOR_HZ)
        s.run(t, t + 4.0)
        snap = mon.snapshot(t + 4.0)
        self.assertGreater(int(row(snap, "channels", "MOCAP_POINTS")[0][5]), 0)
        self.assertTrue(any(i.startswith("MOCAP_POINTS: ") and "missing" in i for i in bad(snap)))
        self.assertEqual(row(snap, "channels", "MOCAP_LAYOUT")[0][9], "STALE")
        self.assertTrue(any(i.startswith("MOCAP_LAYOUT: stale") for i in bad(snap)))
        self.assertEqual(row(snap, "channels", "MARKERS_WORLD_LAYOUT")[0][9], "ok")

    def test_points_without_any_layout_are_flagged_and_neither_form_is_missing_once(self):
        mon = monitor()
        Session(mon, skip={"MOCAP_LAYOUT"}).run(T0, T0 + 3.0)
        snap = mon.snapshot(T0 + 3.0)
        self.assertTrue(any(i.startswith("MOCAP_LAYOUT: no message") for i in bad(snap)))
        self.assertFalse(any(i.startswith("MOCAP: ") for i in bad(snap)))
        # neither form on the bus: the channels the table names are missing, the legacy form not listed as well
        mon = monitor()
        Session(mon, skip={"MOCAP_POINTS", "MOCAP_LAYOUT"}).run(T0, T0 + 3.0)
        snap = mon.snapshot(T0 + 3.0)
        names = [c[0] for c, _ in snap["channels"]]
        self.assertIn("MOCAP_POINTS", names)
        self.assertIn("MOCAP_LAYOUT", names)
        self.assertNotIn("MOCAP", names)
        self.assertEqual(sorted(i.split(":")[0] for i in bad(snap)), ["MOCAP_LAYOUT", "MOCAP_POINTS"])

    def test_an_old_producers_legacy_marker_channels_are_the_compact_ones_being_there(self):
        mon = monitor()
        Session(mon, legacy=True).run(T0, T0 + 12.0)
        snap = mon.snapshot(T0 + 12.0)
        self.assertEqual(bad(snap), [])
        names = [c[0] for c, _ in snap["channels"]]
        for ch in ("MOCAP_POINTS", "MOCAP_LAYOUT", "MARKERS_WORLD_POINTS", "MARKERS_WORLD_LAYOUT"):
            self.assertNotIn(ch, names)  # their legacy form is on the bus: not missing
        for ch in ("MOCAP", "MARKERS_WORLD", "CART_POSE_FOOT"):  # judged at their successor's rate
            cells, _ = row(snap, "channels", ch)
            self.assertEqual((cells[4], cells[9]), (f"{SPEED * SENSOR_HZ:.0f}", "ok"), ch)
        self.assertEqual(row(snap, "channels", "MOCAP")[0][1], "mocap_frame_t")
        # the old producer's mocap stops: its channel is stale, as MOCAP_POINTS would be
        s = Session(mon, legacy=True, skip={"MOCAP"})
        s.seq["base"] = 12 * int(SPEED * SENSOR_HZ)
        s.run(T0 + 12.0, T0 + 14.0)
        snap = mon.snapshot(T0 + 14.0)
        self.assertEqual(row(snap, "channels", "MOCAP")[0][9], "STALE")
        self.assertEqual([i.split(":")[0] for i in bad(snap)], ["MOCAP"])
        # without SESSION_INFO (a real device: no expected rate) it is judged by its measured rate, as MOCAP_POINTS
        mon = monitor()
        Session(mon, legacy=True, skip={"SESSION_INFO"}).run(T0, T0 + 3.0)
        self.assertEqual(row(mon.snapshot(T0 + 3.0), "channels", "MOCAP")[0][4], "-")
        self.assertEqual(row(mon.snapshot(T0 + 3.6), "channels", "MOCAP")[0][9], "STALE")

    def test_a_layout_channel_faster_than_once_a_second_is_no_warning(self):
        mon = monitor()
        s = Session(mon)
        s.run(T0, T0 + 5.0)
        for k in range(40):  # markers changing: a layout with many frames
            mon.feed("MOCAP_LAYOUT", msg(mocart.marker_layout_t, seq=10 + k).encode(), T0 + 5.0 + k * 0.01)
        snap = mon.snapshot(T0 + 5.5)
        self.assertEqual(row(snap, "channels", "MOCAP_LAYOUT")[0][9], "ok")
        self.assertFalse(any("MOCAP_LAYOUT" in t for _, t in snap["issues"]))
        # slower than once a second of frame time is a warning
        mon = monitor(expect={"MARKERS_WORLD_LAYOUT": 4 * SPEED})
        Session(mon).run(T0, T0 + 5.0)
        snap = mon.snapshot(T0 + 5.0)
        self.assertEqual(row(snap, "channels", "MARKERS_WORLD_LAYOUT")[0][9], "rate")
        # without an expected rate (no SESSION_INFO: a real device), a burst does not make its period shorter than
        # once a second: the next layout, a second after the last, is not late
        mon = monitor()
        Session(mon, skip={"SESSION_INFO"}).run(T0, T0 + 5.0)
        for k in range(40):
            mon.feed("MOCAP_LAYOUT", msg(mocart.marker_layout_t, seq=10 + k).encode(), T0 + 5.0 + k * 0.01)
        self.assertEqual(row(mon.snapshot(T0 + 5.39 + 0.9), "channels", "MOCAP_LAYOUT")[0][9], "ok")
        self.assertEqual(row(mon.snapshot(T0 + 5.39 + 3.1), "channels", "MOCAP_LAYOUT")[0][9], "STALE")

    def test_a_channel_just_older_than_its_periods_is_stale(self):
        mon = monitor(stale_periods=3.0, stale_min_s=0.5)
        Session(mon).run(T0, T0 + 3.0)
        last = T0 + 3.0 - 1.0 / (SPEED * SENSOR_HZ)
        self.assertEqual(row(mon.snapshot(last + 0.49), "channels", "ENCODERS")[0][9], "ok")
        self.assertEqual(row(mon.snapshot(last + 0.51), "channels", "ENCODERS")[0][9], "STALE")
        # RECORDER_STATUS at 1 Hz (the last at T0 + 2 s): stale after 3 periods, not after 0.5 s.
        self.assertNotEqual(row(mon.snapshot(T0 + 2.0 + 2.9), "channels", "RECORDER_STATUS")[0][9], "STALE")
        self.assertEqual(row(mon.snapshot(T0 + 2.0 + 3.1), "channels", "RECORDER_STATUS")[0][9], "STALE")

    def test_a_slow_channel_is_a_warning(self):
        mon = monitor(expect={"GYRO": 2 * SPEED * SENSOR_HZ})  # the gyro ought to run twice as fast
        Session(mon).run(T0, T0 + 5.0)
        snap = mon.snapshot(T0 + 5.0)
        self.assertEqual(row(snap, "channels", "GYRO")[0][9], "rate")
        self.assertTrue(any(s == top.WARN and t.startswith("GYRO:") for s, t in snap["issues"]))
        self.assertEqual(bad(snap), [])

    def test_foreign_channels_are_listed_and_counted_not_decoded(self):
        mon = monitor()
        Session(mon).run(T0, T0 + 2.0)
        for _ in range(3):
            mon.feed("ROS_ODOM", b"anything", T0 + 2.0)
        snap = mon.snapshot(T0 + 2.0)
        self.assertEqual(snap["foreign"], [("ROS_ODOM", 3)])
        self.assertNotIn("ROS_ODOM", [c[0] for c, _ in snap["channels"]])
        self.assertIn("ROS_ODOM (3)", "\n".join(top.render(snap, "u", False)))

    def test_the_channel_filter_limits_rows_and_judgement(self):
        mon = monitor(channel_filter="^(ENCODERS|STATUS_ENCODERS)$")
        Session(mon, skip={"MOCAP_POINTS"}).run(T0, T0 + 2.0)
        snap = mon.snapshot(T0 + 2.0)
        self.assertEqual([c[0] for c, _ in snap["channels"]], ["ENCODERS", "STATUS_ENCODERS"])
        self.assertEqual([c[0] for c, _ in snap["processes"]], ["encoders"])
        self.assertEqual(bad(snap), [])  # MOCAP_POINTS's silence is not looked at


class Processes(unittest.TestCase):
    def test_a_process_whose_status_stops_is_silent_unless_it_finished(self):
        mon = monitor(silent_s=3.0)
        Session(mon).run(T0, T0 + 2.0)
        mon.feed("STATUS_MOCAP", status("mocap", "finished").encode(), T0 + 2.0)
        s = Session(mon, skip={"STATUS_GYRO", "STATUS_MOCAP"})
        s.run(T0 + 2.0, T0 + 6.0)
        snap = mon.snapshot(T0 + 6.0)
        self.assertEqual(row(snap, "processes", "gyro")[0][2], "silent")
        self.assertEqual(row(snap, "processes", "gyro")[1][2], top.BAD)
        self.assertEqual(row(snap, "processes", "mocap")[0][2], "finished (gone)")
        self.assertEqual(row(snap, "processes", "encoders")[0][2], "running")
        self.assertEqual([i for i in bad(snap) if i.startswith("process")],
                         [i for i in bad(snap) if i.startswith("process gyro: silent")])

    def test_a_process_the_recorder_knows_but_never_heard_is_silent(self):
        mon = monitor()
        Session(mon, skip={"STATUS_GYRO"}).run(T0, T0 + 2.0)  # the recorder's status lists STATUS_GYRO
        snap = mon.snapshot(T0 + 2.0)
        self.assertEqual(row(snap, "processes", "gyro")[0][2], "silent")
        self.assertTrue(any(i.startswith("process gyro: silent") for i in bad(snap)))

    def test_drops_clock_offset_and_restarts(self):
        mon = monitor(clock_warn_us=2000)
        Session(mon, skip={"STATUS_ESTIMATOR", "STATUS_GYRO"}).run(T0, T0 + 2.0)
        mon.feed("STATUS_ESTIMATOR", status("estimator").encode(), T0)
        m = status("estimator", restarts=1)
        m.drops = 4
        mon.feed("STATUS_ESTIMATOR", m.encode(), T0 + 1.0)
        mon.feed("STATUS_GYRO", status("gyro", clock_offset_us=-2500, clock_samples=3).encode(), T0 + 1.0)
        snap = mon.snapshot(T0 + 2.0)
        cells, sev = row(snap, "processes", "estimator")
        self.assertEqual((cells[7], sev[7], cells[9], sev[9]), ("4", top.BAD, "1", top.WARN))
        cells, sev = row(snap, "processes", "gyro")
        self.assertEqual((cells[10], sev[10]), ("-2500", top.WARN))
        self.assertTrue(any(s == top.WARN and "clock offset -2500 us" in t for s, t in snap["issues"]))
        self.assertTrue(any("process estimator: drops +4" in t for t in bad(snap)))
        self.assertTrue(any(s == top.WARN and "process estimator: restarted 1 time(s)" in t for s, t in snap["issues"]))


class Poses(unittest.TestCase):
    def test_an_invalid_pose_after_start_needs_attention(self):
        mon = monitor()
        Session(mon).run(T0, T0 + 2.0)
        mon.feed("CART_POSE_GYRO", pose(4, 10 ** 6, valid=False).encode(), T0 + 2.0)
        snap = mon.snapshot(T0 + 2.0)
        cells, sev = row(snap, "poses", "gyro")
        self.assertEqual((cells[7], sev[7]), ("no", top.BAD))
        self.assertTrue(any("CART_POSE_GYRO: pose not valid" in t for t in bad(snap)))
        self.assertEqual(cells[6], "0.100/-/-")  # s.d. of x from the covariance; NaN: no model

    def test_an_invalid_pose_at_the_start_is_only_a_warning(self):
        mon = monitor()
        mon.feed("CART_POSE_GYRO", pose(4, 0, valid=False, distance=0.0).encode(), T0 + 0.1)
        snap = mon.snapshot(T0 + 0.1)
        self.assertEqual(row(snap, "poses", "gyro")[1][7], top.WARN)
        self.assertFalse(any("CART_POSE_GYRO" in t for t in bad(snap)))

    def test_an_estimator_under_another_name_gets_its_line(self):
        mon = monitor()
        mon.feed("STATUS_ESTIMATOR_0", status("estimator_0", stance_foot=1, gyro_bias_state=0).encode(), T0 + 0.1)
        mon.feed("STATUS_GYRO", status("gyro").encode(), T0 + 0.1)
        snap = mon.snapshot(T0 + 0.2)
        self.assertEqual(len(snap["estimator"]), 1)
        self.assertRegex(snap["estimator"][0], r"^stance foot left  gyro bias estimating  \(STATUS_ESTIMATOR_0 ")

    def test_stale_inputs_and_the_estimators_stance_and_bias(self):
        mon = monitor()
        mon.feed("CART_POSE_FUSED", pose(5, 0, stale=2).encode(), T0 + 0.1)
        mon.feed("STATUS_ESTIMATOR", status("estimator", stance_foot=2, gyro_bias_state=1, gyro_bias_nradps=-1500,
                                            fused_bias_known=1, fused_bias_nradps=-1400,
                                            fused_bias_sd_nradps=200).encode(), T0 + 0.1)
        snap = mon.snapshot(T0 + 0.2)
        self.assertEqual(row(snap, "poses", "fused")[0][9], "gyro")
        self.assertTrue(any("CART_POSE_FUSED: made with stale inputs (gyro)" in t for t in bad(snap)))
        self.assertEqual(len(snap["estimator"]), 1)
        self.assertRegex(snap["estimator"][0], r"stance foot right.*gyro bias known -1\.5 urad/s.*"
                                            r"fused bias known -1\.4 \+- 0\.2 urad/s")


class Rendering(unittest.TestCase):
    def test_colour_marks_the_cells_that_need_attention(self):
        mon = monitor()
        Session(mon, skip={"MOCAP_POINTS"}).run(T0, T0 + 2.0)
        snap = mon.snapshot(T0 + 2.0)
        plain = top.render(snap, "u", False)
        coloured = top.render(snap, "u", True)
        self.assertFalse(any("\x1b" in ln for ln in plain))
        red = [ln for ln in coloured if top.COLOURS[top.BAD] in ln]
        self.assertTrue(any(ln.startswith("MOCAP_POINTS") for ln in red))
        self.assertFalse(any(ln.startswith("ENCODERS") and top.COLOURS[top.BAD] in ln for ln in coloured))
        strip = [re.sub(r"\x1b\[[0-9;]*m", "", ln) for ln in coloured]
        self.assertEqual(strip, plain)  # colour changes nothing else
        self.assertEqual(top.clip(coloured[2], 10), coloured[2][:0] + top.clip(coloured[2], 10))
        self.assertEqual(len(re.sub(r"\x1b\[[0-9;]*m", "", top.clip(red[0], 12))), 12)

    def test_the_live_view_puts_the_verdict_and_a_few_issues_under_the_header(self):
        mon = monitor()
        Session(mon, skip={"MOCAP_POINTS", "GYRO", "STATUS_GYRO", "CART_POSE_FOOT", "CART_POSE_FOOT_RAW",
                           "MARKERS_WORLD_POINTS", "CART_POSE_ODOM"}).run(T0, T0 + 2.0)  # 7 issues
        snap = mon.snapshot(T0 + 2.0)
        self.assertGreater(len(snap["issues"]), 6)
        live = top.render(snap, "u", False, live=True)
        self.assertTrue(live[1].startswith("verdict: attention needed"))
        self.assertEqual(live[7], f"... and {len(snap['issues']) - 5} more")
        once = top.render(snap, "u", False)
        self.assertTrue(once[-1].startswith("verdict: attention needed"))
        self.assertEqual(len([ln for ln in once if ln.startswith(("ATTENTION", "WARNING"))]), len(snap["issues"]))
        # Healthy STATUS_<NAME> channels are the process table's rows, not channel rows.
        self.assertFalse(any(ln.startswith("STATUS_ENCODERS") for ln in once))
        self.assertTrue(any(ln.startswith("STATUS_GYRO ") or ln.startswith("gyro ") for ln in once))

    def test_compact_folds_the_channels_that_are_ok(self):
        mon = monitor()
        Session(mon, skip={"MOCAP_POINTS"}).run(T0, T0 + 2.0)
        snap = mon.snapshot(T0 + 2.0)
        full = top.render(snap, "u", False, live=True)
        small = top.render(snap, "u", False, live=True, compact=True, width=80)
        self.assertLess(len(small), len(full))
        self.assertTrue(all(len(ln) <= 80 for ln in small if ln.startswith(("1", "  "))))
        self.assertTrue(any(ln.startswith("MOCAP_POINTS ") for ln in small))  # not ok: still a row
        self.assertFalse(any(ln.startswith("ENCODERS ") for ln in small))    # ok: on the summary line
        self.assertRegex(" ".join(small), r"channels ok \(msg/s over 10 s\): GYRO 19[0-9.]+, ENCODERS")

    def test_counters_on_request(self):
        mon = monitor()
        mon.feed("STATUS_ESTIMATOR", status("estimator", stance_foot=1, late_processed_gyro=0).encode(), T0 + 0.1)
        snap = mon.snapshot(T0 + 0.2)
        self.assertNotIn("estimator counters:", "\n".join(top.render(snap, "u", False)))
        lines = top.render(snap, "u", False, show_counters=True)
        self.assertIn("estimator counters: stance_foot=1", lines)  # the zero ones left out

    def test_a_bad_command_line_is_exit_code_2_before_joining_the_bus(self):
        import contextlib
        import io
        for argv in (["--channels", "("], ["--expect", "GYRO"], ["--interval", "0"]):
            err = io.StringIO()
            with contextlib.redirect_stderr(err):
                self.assertEqual(top.main(argv), top.EXIT_USAGE, argv)
            self.assertIn("mocart-top: ", err.getvalue())

    def test_expect_option_and_url(self):
        self.assertEqual(top.parse_expect(["GYRO=1000"]), {"GYRO": 1000.0})
        with self.assertRaises(Exception):
            top.parse_expect(["GYRO"])
        self.assertEqual(top.with_recv_buf("udpm://239.255.76.67:7667?ttl=1"),
                         "udpm://239.255.76.67:7667?ttl=1&recv_buf_size=8388608")
        self.assertEqual(top.with_recv_buf("memq://"), "memq://")
        self.assertTrue(math.isfinite(top.own_socket_drops() or 0))


if __name__ == "__main__":
    unittest.main()
