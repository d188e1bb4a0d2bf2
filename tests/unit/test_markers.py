"""The Python marker reader (tools/pylib/mocart_markers.py) on messages built with mocart's generated Python types:
both forms of each marker channel come back as the same frames, the compact ones with their layout's labels and ids;
the layout_id is the C++ one (tests/unit/test_compact_markers.cpp holds the same constant); frames before the first
layout are held and released in order, later ones without their layout counted; bad layouts refused; a log file read
through lcm.EventLog."""
import math
import os
import struct
import tempfile
import unittest

import mocart
import mocart_markers as mm

# layoutId() of these three markers, computed by bus/src/compact_markers.cpp (the gtest
# CompactMarkers.TheLayoutIdOfAFixedSetIsTheOnePythonComputes asserts the same number).
FIXED_LABELS = ["L_HEEL", "", "STILL_\u00e9"]
FIXED_IDS = [7, -1, 2147483647]
CPP_LAYOUT_ID = 5549374677054756389

LABELS = ["L_HEEL", "R_HEEL", "", "STILL_A"]
IDS = [0, 1, 1234, 3]
LID = mm.layout_id(LABELS, IDS)


def layout(labels=LABELS, ids=IDS, lid=None, seq=0, utime=1000):
    m = mocart.marker_layout_t()
    m.utime, m.seq = utime, seq
    m.layout_id = mm.layout_id(labels, ids) if lid is None else lid
    m.num_markers, m.labels, m.ids = len(labels), list(labels), list(ids)
    return m.encode()


def mocap_points(seq, lid=LID, x=(1000000, -2500001, mm.NOT_SEEN, 7), y=(2, 3, 0, -4), z=(5, 6, 0, 2147483647),
                 res=(0, 10, 255, 255), utime=None):
    m = mocart.mocap_points_t()
    m.utime = 1_700_000_000_000_000 + 10_000 * seq if utime is None else utime
    m.seq, m.frame_number, m.device_utime, m.recv_utime = seq, 9000 + seq, 77, m.utime + 310
    m.layout_id, m.num_markers = lid, len(x)
    m.x_um, m.y_um, m.z_um, m.residual_50um = list(x), list(y), list(z), bytes(res)
    return m.encode()


def world_points(seq, lid=LID, cart=(4321.123456789, -2876.987654321, 12.3)):
    m = mocart.markers_world_points_t()
    m.utime, m.seq, m.frame_number, m.method = 5 + seq, seq, 6 + seq, 5
    m.cart_x_m, m.cart_y_m, m.cart_yaw_rad = cart
    m.layout_id, m.num_markers = lid, 4
    m.x_um, m.y_um, m.z_um = [1, -1, mm.NOT_SEEN, 2147483647], [0, 999999, 0, -2147483647], [10, 20, 0, 30]
    m.residual_50um = bytes([254, 0, 255, 1])
    return m.encode()


def old_marker(label, id_, x, y, z, visible, res):
    k = mocart.marker_t()
    k.label, k.id, k.x_m, k.y_m, k.z_m, k.visible, k.residual_m = label, id_, x, y, z, visible, res
    return k


def old_mocap(seq):
    m = mocart.mocap_frame_t()
    m.utime, m.seq, m.frame_number, m.device_utime, m.recv_utime = 100 + seq, seq, 200 + seq, 3, 104 + seq
    m.markers = [old_marker("L_HEEL", 0, 0.5, -0.25, 0.125, True, 0.0005),
                 old_marker("", 9, math.nan, math.nan, math.nan, False, math.nan)]
    m.num_markers = len(m.markers)
    return m.encode()


def old_world(seq):
    m = mocart.markers_world_t()
    m.utime, m.seq, m.frame_number, m.method = 300 + seq, seq, 400 + seq, 2
    m.cart_x_m, m.cart_y_m, m.cart_yaw_rad = 1.5, 2.5, 0.25
    m.markers = [old_marker("STILL_A", 3, 10.0, 20.0, 0.5, True, 0.001)]
    m.num_markers = 1
    return m.encode()


def seqs(frames):
    return [f.seq for f in frames]


class LayoutId(unittest.TestCase):
    def test_the_python_hash_is_the_cpp_one(self):
        self.assertEqual(mm.layout_id(FIXED_LABELS, FIXED_IDS), CPP_LAYOUT_ID)
        # and each part of the content counts
        self.assertNotEqual(mm.layout_id(FIXED_LABELS[:2], FIXED_IDS[:2]), CPP_LAYOUT_ID)
        self.assertNotEqual(mm.layout_id(FIXED_LABELS, [7, -1, 2147483646]), CPP_LAYOUT_ID)
        self.assertNotEqual(mm.layout_id(["L_HEEL", "", "STILL_e"], FIXED_IDS), CPP_LAYOUT_ID)
        # a label is hashed up to its first NUL, as LCM writes it
        self.assertEqual(mm.layout_id(["L_HEEL\0junk", "", "STILL_\u00e9"], FIXED_IDS), CPP_LAYOUT_ID)

    def test_a_layout_built_with_the_generated_type_is_accepted_under_its_id(self):
        r = mm.MarkerFrames()
        self.assertEqual(r.feed("MOCAP_LAYOUT", layout(FIXED_LABELS, FIXED_IDS)), [])
        self.assertEqual(r.counters("MOCAP")["layouts"], 1)
        self.assertIn(CPP_LAYOUT_ID, r.pairs["MOCAP"].layouts)


class Channels(unittest.TestCase):
    def test_base_channels_and_headers(self):
        self.assertEqual(mm.base_channel("MOCAP"), ("MOCAP", "frame"))
        self.assertEqual(mm.base_channel("MOCAP_POINTS"), ("MOCAP", "points"))
        self.assertEqual(mm.base_channel("MARKERS_WORLD_SMOOTHED_LAYOUT"), ("MARKERS_WORLD_SMOOTHED", "layout"))
        self.assertEqual(mm.base_channel("MARKERS_WORLD_POINTS"), ("MARKERS_WORLD", "points"))
        self.assertEqual(mm.base_channel("GYRO_POINTS"), (None, None))
        self.assertEqual(mm.base_channel("CART_POSE_FOOT"), (None, None))
        self.assertEqual(len(mm.channels_of()), 9)
        self.assertEqual(mm.header(mocap_points(3, utime=123)), (123, 3))
        self.assertEqual(mm.header(layout(seq=8, utime=99)), (99, 8))
        self.assertEqual(mm.header(old_world(4)), (304, 4))
        with self.assertRaises(ValueError):
            mm.header(b"\0" * 23)
        self.assertEqual(mm.points_layout_id(mocap_points(0)), LID)
        self.assertEqual(mm.points_layout_id(world_points(0, lid=-5)), -5)
        self.assertEqual(mm.points_layout_id(old_mocap(0)), 0)
        self.assertEqual(mm.points_layout_id(mocap_points(0)[:55]), 0)

    def test_only_the_marker_channels_asked_for(self):
        r = mm.MarkerFrames(("MARKERS_WORLD_SMOOTHED",))
        self.assertEqual(r.feed("MOCAP", old_mocap(0)), [])
        self.assertEqual(r.feed("MARKERS_WORLD_SMOOTHED", old_world(0))[0].channel, "MARKERS_WORLD_SMOOTHED")
        self.assertEqual(r.channels, {"MARKERS_WORLD_SMOOTHED", "MARKERS_WORLD_SMOOTHED_POINTS",
                                      "MARKERS_WORLD_SMOOTHED_LAYOUT"})
        with self.assertRaises(ValueError):
            mm.MarkerFrames(("GYRO",))


class RoundTrip(unittest.TestCase):
    def test_a_compact_mocap_frame_comes_back_with_its_layouts_labels_and_ids(self):
        r = mm.MarkerFrames()
        r.feed("MOCAP_LAYOUT", layout())
        (f,) = r.feed("MOCAP_POINTS", mocap_points(42))
        self.assertEqual((f.channel, f.source, f.compact), ("MOCAP", "MOCAP_POINTS", True))
        self.assertEqual((f.utime, f.seq, f.frame_number), (1_700_000_000_420_000, 42, 9042))
        self.assertEqual((f.device_utime, f.recv_utime), (77, f.utime + 310))
        self.assertIsNone(f.method)
        self.assertIsNone(f.cart_x_m)
        self.assertEqual((f.layout_id, f.num_markers), (LID, 4))
        self.assertEqual(list(f.labels), LABELS)
        self.assertEqual(list(f.ids), IDS)
        k = f.markers
        self.assertEqual([m.label for m in k], LABELS)
        self.assertEqual([m.id for m in k], IDS)
        self.assertEqual([m.visible for m in k], [True, True, False, True])
        # um x 1e-6 (as readPositions): the same doubles the C++ reader gives
        self.assertEqual((k[0].x_m, k[0].y_m, k[0].z_m), (1000000 * 1e-6, 2 * 1e-6, 5 * 1e-6))
        self.assertEqual((k[1].x_m, k[1].y_m, k[1].z_m), (-2500001 * 1e-6, 3 * 1e-6, 6 * 1e-6))
        self.assertEqual(k[3].z_m, 2147483647 * 1e-6)  # the far end of the range: +2,147 m
        self.assertTrue(all(math.isnan(v) for v in (k[2].x_m, k[2].y_m, k[2].z_m, k[2].residual_m)))
        self.assertEqual(k[0].residual_m, 0.0)
        self.assertEqual(k[1].residual_m, 10 * 50e-6)
        self.assertTrue(math.isnan(k[3].residual_m))  # 255: unknown, though seen
        x, y, z, vis, res = f.columns()
        self.assertEqual(x[:2], [1.0, -2500001 * 1e-6])
        self.assertEqual(vis, [True, True, False, True])
        self.assertEqual(r.counters("MOCAP")["frames"], 1)

    def test_a_compact_world_frame_adds_the_cart_position_back(self):
        r = mm.MarkerFrames()
        r.feed("MARKERS_WORLD_SMOOTHED_LAYOUT", layout())
        (f,) = r.feed("MARKERS_WORLD_SMOOTHED_POINTS", world_points(17))
        self.assertEqual((f.channel, f.seq, f.utime, f.frame_number, f.method), ("MARKERS_WORLD_SMOOTHED", 17, 22,
                                                                                 23, 5))
        self.assertEqual((f.cart_x_m, f.cart_y_m, f.cart_yaw_rad), (4321.123456789, -2876.987654321, 12.3))
        self.assertIsNone(f.device_utime)
        k = f.markers
        # x, y: micrometres from the cart, the same doubles the C++ reader computes; z from the floor
        self.assertEqual(k[0].x_m, 1 * 1e-6 + 4321.123456789)
        self.assertEqual(k[1].y_m, 999999 * 1e-6 + -2876.987654321)
        self.assertEqual(k[3].x_m, 2147483647 * 1e-6 + 4321.123456789)
        self.assertEqual(k[1].z_m, 20 * 1e-6)
        self.assertLess(abs(k[0].x_m - 4321.123457789), 1e-9)
        self.assertFalse(k[2].visible)
        self.assertEqual(k[0].residual_m, 254 * 50e-6)  # 12.7 mm: larger ones were written as this
        # the other world channel keeps its own layouts: this frame's is unknown there (held: none seen yet)
        self.assertEqual(r.feed("MARKERS_WORLD_POINTS", world_points(1)), [])
        self.assertEqual(r.counters("MARKERS_WORLD")["held"], 1)

    def test_old_frames_come_as_the_same_frames(self):
        r = mm.MarkerFrames()
        (f,) = r.feed("MOCAP", old_mocap(5))
        self.assertEqual((f.channel, f.source, f.compact, f.seq, f.utime, f.frame_number), ("MOCAP", "MOCAP", False,
                                                                                          5, 105, 205))
        self.assertEqual((f.device_utime, f.recv_utime, f.layout_id), (3, 109, None))
        self.assertEqual(f.labels, ["L_HEEL", ""])
        self.assertEqual(f.ids, [0, 9])
        self.assertEqual((f.markers[0].label, f.markers[0].x_m, f.markers[0].y_m, f.markers[0].z_m),
                         ("L_HEEL", 0.5, -0.25, 0.125))
        self.assertFalse(f.markers[1].visible)
        self.assertEqual(f.columns()[3], [True, False])
        self.assertAlmostEqual(f.markers[0].residual_m, 0.0005, delta=1e-10)  # float32 on the wire
        (w,) = r.feed("MARKERS_WORLD", old_world(1))
        self.assertEqual((w.channel, w.method, w.cart_x_m, w.cart_y_m, w.cart_yaw_rad), ("MARKERS_WORLD", 2, 1.5,
                                                                                       2.5, 0.25))
        self.assertEqual((w.markers[0].label, w.markers[0].x_m), ("STILL_A", 10.0))
        # a damaged old frame is counted, not raised
        self.assertEqual(r.feed("MOCAP", old_mocap(6)[:-3]), [])
        self.assertEqual(r.feed("MOCAP", b"junk"), [])
        self.assertEqual(r.counters("MOCAP")["malformed"], 2)
        self.assertEqual(r.counters()["frames"], 2)


class Hold(unittest.TestCase):
    def test_frames_before_the_first_layout_are_held_and_handed_out_in_order(self):
        r = mm.MarkerFrames()
        other = mm.layout_id(LABELS[:3], IDS[:3])
        for s in range(3):  # a late joiner: three frames before it hears the layout
            self.assertEqual(r.feed("MOCAP_POINTS", mocap_points(s)), [])
        # one of a layout that never comes, held with them
        self.assertEqual(r.feed("MOCAP_POINTS", mocap_points(99, lid=other, x=(1, 2, 3), y=(0, 0, 0), z=(0, 0, 0),
                                                              res=(0, 0, 0))), [])
        self.assertEqual(r.counters("MOCAP")["held"], 4)
        out = r.feed("MOCAP_LAYOUT", layout())
        self.assertEqual(seqs(out), [0, 1, 2])
        self.assertEqual([f.labels[1] for f in out], ["R_HEEL"] * 3)
        c = r.counters("MOCAP")
        self.assertEqual((c["held"], c["without_layout"], c["frames"], c["layouts"]), (0, 1, 3, 1))
        self.assertEqual(seqs(r.feed("MOCAP_POINTS", mocap_points(3))), [3])
        # a layout unknown once one is known: counted, not held
        self.assertEqual(r.feed("MOCAP_POINTS", mocap_points(4, lid=other)), [])
        c = r.counters("MOCAP")
        self.assertEqual((c["held"], c["without_layout"]), (0, 2))
        self.assertEqual(r.losses(), ["MOCAP: without_layout 2"])

    def test_a_full_hold_drops_the_oldest_and_counts_it(self):
        r = mm.MarkerFrames()
        for s in range(mm.MAX_HELD + 10):
            r.feed("MARKERS_WORLD_POINTS", world_points(s))
        c = r.counters("MARKERS_WORLD")
        self.assertEqual((c["held"], c["held_dropped"], c["frames"]), (1024, 10, 0))
        out = r.feed("MARKERS_WORLD_LAYOUT", layout())
        self.assertEqual(seqs(out), list(range(10, mm.MAX_HELD + 10)))
        self.assertEqual(r.counters("MARKERS_WORLD")["held"], 0)

    def test_a_layout_whose_id_is_not_its_contents_is_refused_and_counted(self):
        r = mm.MarkerFrames()
        r.feed("MOCAP_POINTS", mocap_points(0))
        self.assertEqual(r.feed("MOCAP_LAYOUT", layout(lid=LID + 1)), [])
        self.assertEqual(r.feed("MOCAP_LAYOUT", layout()[:7]), [])
        self.assertEqual(r.feed("MOCAP_LAYOUT", layout()[:-1]), [])  # an id short
        self.assertEqual(r.feed("MOCAP_LAYOUT", layout() + b"\0"), [])  # a byte left over
        # a NUL inside a label: LCM never writes one (the wire check refuses it)
        good = layout(["AB"], [1])
        self.assertEqual(r.feed("MOCAP_LAYOUT", good.replace(b"AB\0", b"A\0\0")), [])
        c = r.counters("MOCAP")
        self.assertEqual((c["bad_layouts"], c["layouts"], c["held"]), (5, 0, 1))
        # refused layouts are no layout: the frame is still held, and comes with the good one
        self.assertEqual(seqs(r.feed("MOCAP_LAYOUT", layout())), [0])
        self.assertEqual(r.losses(), ["MOCAP: bad_layouts 5"])

    def test_a_frame_of_another_count_or_damaged_is_counted_not_read_past(self):
        r = mm.MarkerFrames()
        r.feed("MOCAP_LAYOUT", layout())
        five = mocap_points(1, x=(1,) * 5, y=(0,) * 5, z=(0,) * 5, res=(0,) * 5)
        self.assertEqual(r.feed("MOCAP_POINTS", five), [])  # five positions under a four-marker layout
        self.assertEqual(r.feed("MOCAP_POINTS", mocap_points(2)[:-1]), [])  # a residual short
        self.assertEqual(r.feed("MOCAP_POINTS", mocap_points(3) + b"\0"), [])
        self.assertEqual(r.feed("MOCAP_POINTS", world_points(4)), [])  # the other points type on this channel
        c = r.counters("MOCAP")
        self.assertEqual((c["count_mismatch"], c["malformed"], c["frames"]), (1, 3, 0))

    def test_the_newest_layouts_are_kept_and_the_least_recently_seen_goes(self):
        r = mm.MarkerFrames()
        ids = []
        for n in range(1, mm.MAX_LAYOUTS + 2):
            labels = ["m%d" % i for i in range(n)]
            ids.append(mm.layout_id(labels, list(range(n))))
            r.feed("MOCAP_LAYOUT", layout(labels, list(range(n))))
            if n == 2:  # the first seen again: now the second goes first
                r.feed("MOCAP_LAYOUT", layout(["m0"], [0]))
        known = r.pairs["MOCAP"].layouts
        self.assertEqual(r.counters("MOCAP")["evicted"], 1)
        self.assertIn(ids[0], known)
        self.assertNotIn(ids[1], known)
        self.assertIn(ids[-1], known)
        self.assertEqual(len(known), mm.MAX_LAYOUTS)


class Logs(unittest.TestCase):
    def test_a_log_of_both_forms_reads_frame_by_frame(self):
        import lcm
        fd, path = tempfile.mkstemp(suffix=".lcmlog")
        os.close(fd)
        try:
            log = lcm.EventLog(path, "w", overwrite=True)
            t = 1_000_000
            events = [("MOCAP", old_mocap(0)), ("MOCAP_POINTS", mocap_points(1)), ("MOCAP_LAYOUT", layout()),
                      ("MOCAP_POINTS", mocap_points(2)), ("MARKERS_WORLD", old_world(0)),
                      ("MARKERS_WORLD_SMOOTHED_LAYOUT", layout()), ("MARKERS_WORLD_SMOOTHED_POINTS", world_points(7)),
                      ("GYRO", b"not a marker channel"), ("MARKERS_WORLD_POINTS", world_points(8))]
            for ch, data in events:
                log.write_event(t, ch, data)
                t += 1000
            log.close()
            got = [(f.channel, f.seq, f.compact) for f in mm.log_frames(path)]
            self.assertEqual(got, [("MOCAP", 0, False), ("MOCAP", 1, True), ("MOCAP", 2, True),
                                   ("MARKERS_WORLD", 0, False), ("MARKERS_WORLD_SMOOTHED", 7, True)])
            by, r = mm.frames_by_channel(path)
            self.assertEqual({b: seqs(v) for b, v in by.items()},
                             {"MOCAP": [0, 1, 2], "MARKERS_WORLD": [0], "MARKERS_WORLD_SMOOTHED": [7]})
            # MARKERS_WORLD_POINTS's frame never got a layout: held at the end, lost
            self.assertEqual(r.counters("MARKERS_WORLD")["held"], 1)
            self.assertEqual(r.losses(), ["MARKERS_WORLD: held 1"])
            by, _ = mm.frames_by_channel(path, ("MARKERS_WORLD_SMOOTHED",))
            self.assertEqual(list(by), ["MARKERS_WORLD_SMOOTHED"])
            self.assertEqual(by["MARKERS_WORLD_SMOOTHED"][0].markers[0].x_m, 1e-6 + 4321.123456789)
        finally:
            os.unlink(path)


if __name__ == "__main__":
    unittest.main()
