"""Python's reader of mocart's log chunks (tools/pylib/mocart_log.py) against the C++ writer: a chunked log reads as
the exact events of its plain form (mocart-upgrade --no-chunks); a damaged chunk is counted and skipped; a chunk on
the bus (stock lcm-logplayer) reaches mocart_bus.Bus's subscriber as the messages it holds."""
import os
import shutil
import subprocess
import tempfile
import unittest

import lcm
import mocart_bus
import mocart_log

BIN = os.environ["MOCART_BIN"]


def plain_events(path):
    return [(e.eventnum, e.timestamp, e.channel, bytes(e.data)) for e in lcm.EventLog(path, "r")]


class Chunks(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp()
        cls.chunked = os.path.join(cls.dir, "sim.lcmlog")
        cls.plain = os.path.join(cls.dir, "plain.lcmlog")
        subprocess.run([os.path.join(BIN, "mocart-simlog"), "--sim", "straight_20m", "--seed", "2", "-o", cls.chunked],
                       check=True, capture_output=True)
        subprocess.run([os.path.join(BIN, "mocart-upgrade"), "--no-chunks", cls.chunked, "-o", cls.plain],
                       check=True, capture_output=True)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir)

    def test_a_chunked_log_reads_as_its_plain_forms_exact_events(self):
        stats = {}
        got = [(e.eventnum, e.timestamp, e.channel, bytes(e.data)) for e in mocart_log.events(self.chunked, stats)]
        want = plain_events(self.plain)
        self.assertGreater(len(want), 10000)
        self.assertEqual(got, want)
        self.assertGreater(stats["chunks"], 5)
        self.assertEqual(stats.get("bad_chunks", 0), 0)
        self.assertEqual(stats["file_bytes"], os.path.getsize(self.chunked))
        # The raw file holds chunks (and LOG_CHUNK is what a reader without unpacking sees).
        self.assertIn("LOG_CHUNK", {e.channel for e in lcm.EventLog(self.chunked, "r")})

    def test_a_damaged_chunk_is_counted_and_the_others_read(self):
        raw = [(e.timestamp, e.channel, bytes(e.data)) for e in lcm.EventLog(self.chunked, "r")]
        bad = os.path.join(self.dir, "bad.lcmlog")
        out = lcm.EventLog(bad, "w", overwrite=True)
        hit = None
        for i, (t, ch, data) in enumerate(raw):
            if ch == "LOG_CHUNK" and hit is None:
                data = data[:-5] + bytes([data[-5] ^ 0x10]) + data[-4:]  # a byte of the packed body
                hit = i
            out.write_event(t, ch, data)
        out.close()
        stats = {}
        got = list(mocart_log.events(bad, stats))
        self.assertEqual(stats["bad_chunks"], 1)
        self.assertIn("log_chunk_t", stats["first_bad_chunk"])
        self.assertEqual(stats["chunks"], sum(ch == "LOG_CHUNK" for _, ch, _ in raw) - 1)
        self.assertLess(len(got), len(plain_events(self.plain)))

    def test_a_chunk_on_the_bus_is_its_messages(self):
        seen = []

        class Rec(mocart_bus.Bus):
            def on_message(self, channel, data, now):
                seen.append((channel, bytes(data)))

        bus = Rec("memq://", subscribe_all=True, thread=False)
        chunk = next(bytes(e.data) for e in lcm.EventLog(self.chunked, "r") if e.channel == "LOG_CHUNK")
        bus.lcm.publish("LOG_CHUNK", chunk)
        bus.lcm.publish("LOG_CHUNK", chunk[:-1])
        bus.lcm.handle_timeout(100)
        bus.lcm.handle_timeout(100)
        inner = [(e.channel, bytes(e.data)) for e in mocart_log.unpack_chunk(chunk)]
        self.assertGreater(len(inner), 10)
        self.assertEqual(seen, inner)
        self.assertEqual((bus.chunks, bus.bad_chunks), (1, 1))


if __name__ == "__main__":
    unittest.main()
