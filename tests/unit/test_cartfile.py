"""The cart file's checks (tools/cart/cartfile.py), the supervisord configuration made from it, and the restart
times read from the respawners' records (tools/cart/restarts.py)."""
import configparser
import hashlib
import os
import tempfile
import unittest

import yaml

import cartfile
import restarts

GOOD = """
cart:
  name: lab-cart
  lcm_url: udpm://239.255.76.67:7667?ttl=1
  state_dir: state
  log_dir: /var/log/mocart
  recordings: sessions
  supervisor: {port: 9001, username: mocart, password: secret-pass}
hosts:
  - name: cart-a
    address: 10.0.0.1
    processes:
      - {name: gyro, program: mocart-gyro, args: [--config-free, "a b"], restart: always}
      - {name: encoders, program: mocart-encoders, finite: true}
  - name: cart-b
    address: 10.0.0.2
    processes:
      - {name: estimator, program: mocart-estimator}
      - {name: recorder, program: mocart-record}
"""


class CartFile(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp()
        self.path = os.path.join(self.dir, "cart.yaml")

    def load(self, text):
        with open(self.path, "w") as f:
            f.write(text)
        return cartfile.load(self.path, "/repo")

    def bad(self, edit, key, expected):
        doc = yaml.safe_load(GOOD)
        edit(doc)
        with self.assertRaises(cartfile.CartFileError) as c:
            self.load(yaml.safe_dump(doc))
        msg = str(c.exception)
        self.assertIn(self.path, msg)
        self.assertIn(key, msg)
        self.assertIn(expected, msg)

    def test_good_file_in_bring_up_order_with_paths_made_absolute(self):
        cart = self.load(GOOD)
        self.assertEqual([p.name for p in cart.processes()], ["recorder", "estimator", "gyro", "encoders"])
        self.assertEqual(cart.state_dir, os.path.join(self.dir, "state"))
        self.assertEqual(cart.bin_dir, "/repo/build/bin")
        self.assertEqual(cart.host("cart-b").url, "http://10.0.0.2:9001/RPC2")
        self.assertEqual(cart.processes()[0].status_channel, "STATUS_RECORDER")

    def test_bad_files_name_the_key_and_what_was_expected(self):
        self.bad(lambda d: d["cart"].update(colour=1), "cart.colour", "unknown key")
        self.bad(lambda d: d["hosts"][0]["processes"][0].update(restart="sometimes"),
                 "hosts[0].processes[0].restart", "always or unexpected or never")
        self.bad(lambda d: d["hosts"][1]["processes"].pop(1), "hosts[].processes", "a mocart-record process")
        self.bad(lambda d: d["hosts"][1]["processes"][0].update(name="gyro"), "hosts[1].processes[0].name",
                 "unique over the whole cart")
        self.bad(lambda d: d["hosts"][0]["processes"][0].update(program="rm"), "hosts[0].processes[0].program",
                 "one of mocart-record")
        self.bad(lambda d: d["cart"]["supervisor"].update(port=80), "cart.supervisor.port", "1024..65535")
        self.bad(lambda d: d["cart"]["supervisor"].update(password="short"), "cart.supervisor.password",
                 "at least 8 characters")
        self.bad(lambda d: d["cart"]["supervisor"].update(password_file="x"), "cart.supervisor",
                 "exactly one of password and password_file")
        self.bad(lambda d: d["hosts"][1].update(address="10.0.0.1"), "hosts[1].address", "a different address")
        self.bad(lambda d: d["cart"].update(lcm_url="239.255.76.67:7667"), "cart.lcm_url", "an LCM URL")
        self.bad(lambda d: d["cart"].update(clock_warn_us=0), "cart.clock_warn_us", "> 0")
        self.bad(lambda d: d["hosts"][0]["processes"][0].update(crash_loop_exits=0),
                 "hosts[0].processes[0].crash_loop_exits", "1..1000")
        self.bad(lambda d: d["hosts"][0]["processes"][0].update(crash_loop_window_s="soon"),
                 "hosts[0].processes[0].crash_loop_window_s", "seconds (0.1..3600)")
        self.bad(lambda d: d["hosts"][0]["processes"][0].update(crash_loop_window_s=0.01),
                 "hosts[0].processes[0].crash_loop_window_s", "seconds (0.1..3600)")

    def test_the_example_cart_file_is_valid(self):
        root = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
        example = os.path.join(root, "config", "cart.yaml")
        with open(example) as f:
            doc = yaml.safe_load(f)
        doc["cart"]["supervisor"] = {"username": "mocart", "password": "an-example"}  # its password file is not here
        cart = cartfile.parse(doc, example, root)
        self.assertEqual([p.name for p in cart.processes()], ["recorder", "estimator", "encoders", "gyro", "mocap"])

    def test_not_yaml_is_refused_with_the_file(self):
        with self.assertRaises(cartfile.CartFileError) as c:
            self.load("cart: [unclosed")
        self.assertIn("expected YAML", str(c.exception))

    def test_supervisor_conf_listens_where_the_file_says_behind_the_credentials(self):
        cart = self.load(GOOD)
        conf = configparser.RawConfigParser()
        conf.read_string(cartfile.supervisor_conf(cart, cart.host("cart-a"), "/repo/tools/mocart-cart"))
        self.assertEqual(conf["inet_http_server"]["port"], "10.0.0.1:9001")
        self.assertEqual(conf["inet_http_server"]["username"], "mocart")
        self.assertEqual(conf["inet_http_server"]["password"], "{SHA}" + hashlib.sha1(b"secret-pass").hexdigest())
        self.assertNotIn("secret-pass", cartfile.supervisor_conf(cart, cart.host("cart-a"), "x"))
        self.assertFalse(conf.has_section("unix_http_server"))  # no other control interface
        g = conf["program:gyro"]
        self.assertEqual(g["autostart"], "false")  # mocart-cart up starts it, in order
        self.assertIn("--lcm-url udpm://239.255.76.67:7667?ttl=1 --config-free 'a b'", g["command"])
        self.assertIn('MOCART_PROCESS_NAME="gyro"', g["environment"])
        self.assertIn(f'MOCART_STATE_DIR="{self.dir}/state/cart-a"', g["environment"])
        self.assertEqual(conf["program:mocart-prepare"]["command"],
                         f"/repo/tools/mocart-cart clear-state {self.dir}/state/cart-a")
        self.assertFalse(conf.has_section("program:recorder"))  # another host's
        b = configparser.RawConfigParser()
        b.read_string(cartfile.supervisor_conf(cart, cart.host("cart-b"), "x"))
        self.assertEqual(b["program:recorder"]["command"],
                         "/repo/build/bin/mocart-respawn --restart unexpected --crash-loop-exits 5 "
                         f"--crash-loop-window-s 10 -- /repo/build/bin/mocart-record {self.dir}/sessions --session bus "
                         "--lcm-url udpm://239.255.76.67:7667?ttl=1")

    def test_every_process_runs_under_its_respawner_which_does_the_restarting(self):
        doc = yaml.safe_load(GOOD)
        doc["hosts"][0]["processes"][1].update(restart="never", crash_loop_exits=3, crash_loop_window_s=2.5)
        cart = self.load(yaml.safe_dump(doc))
        conf = configparser.RawConfigParser()
        conf.read_string(cartfile.supervisor_conf(cart, cart.host("cart-a"), "x"))
        g, e = conf["program:gyro"], conf["program:encoders"]
        self.assertTrue(g["command"].startswith("/repo/build/bin/mocart-respawn --restart always --crash-loop-exits 5 "
                                                "--crash-loop-window-s 10 -- /repo/build/bin/mocart-gyro "), g["command"])
        self.assertIn("--restart never --crash-loop-exits 3 --crash-loop-window-s 2.5 -- ", e["command"])
        # supervisord restarts only a respawner that died itself: not its exit 0 or its hold-back (125), and nothing
        # of a process whose policy is never.
        self.assertEqual(g["autorestart"], "unexpected")
        self.assertEqual(g["exitcodes"], "0,125")
        self.assertEqual(e["autorestart"], "false")
        self.assertEqual(g["startsecs"], "0")  # RUNNING at once: start_s is mocart-cart up's to wait for
        # A stop is SIGINT to the respawner alone (it passes it on); the group is killed only after the timeout.
        self.assertEqual(g["stopsignal"], "INT")
        self.assertEqual(g["stopasgroup"], "false")
        self.assertEqual(g["killasgroup"], "true")
        p = cart.processes()[3]
        self.assertEqual((p.name, p.crash_loop_exits, p.crash_loop_window_s), ("encoders", 3, 2.5))
        self.assertEqual(cartfile.supervisor_state(p, {"statename": "EXITED", "exitstatus": 125}),
                         "held back: crash loop (3 exits in 2.5 s)")
        self.assertEqual(cartfile.supervisor_state(p, {"statename": "EXITED", "exitstatus": 0}), "EXITED")
        self.assertEqual(cartfile.supervisor_state(p, {"statename": "RUNNING"}), "RUNNING")


# The same lines as tests/unit/test_respawn.cpp's, which checks that mocart-respawn writes them so.
EXIT_A = ("respawn: exit 2025-12-15T03:15:02.123456Z utime=1765768502123456 pid=4242 signal=9 name=SIGKILL "
          "up_s=12.346")
SPAWN_B = "respawn: spawn 2025-12-15T03:15:02.123600Z utime=1765768502123600 pid=4250 start=2"
EXIT_B = "respawn: exit 2025-12-15T03:15:02.126600Z utime=1765768502126600 pid=4250 signal=9 name=SIGKILL up_s=0.003"
SPAWN_C = "respawn: spawn 2025-12-15T03:15:02.126700Z utime=1765768502126700 pid=4260 start=3"


class Restarts(unittest.TestCase):
    def test_records_read_back_and_other_lines_are_not_records(self):
        r = restarts.parse_record(EXIT_A + "\n")
        self.assertEqual((r.what, r.utime, r.fields["pid"], r.fields["name"]), ("exit", 1765768502123456, "4242",
                                                                               "SIGKILL"))
        self.assertEqual(restarts.how(r), "SIGKILL")
        self.assertEqual(restarts.how(restarts.parse_record(
            "respawn: exit 1970-01-01T00:00:00.000005Z utime=5 pid=7 code=2 up_s=0.000")), "exit 2")
        h = restarts.parse_record("respawn: held-back 1970-01-01T00:00:00.000007Z utime=7 exits=5 span_s=0.080 limit=5 "
                                  "window_s=10.000 -- held back: crash loop (5 exits in 10 s): not started again")
        self.assertEqual((h.what, h.fields["exits"]), ("held-back", "5"))
        self.assertIsNone(restarts.parse_record("[2025-12-15 03:15:02.123] [estimator] [info] resumed the session"))
        self.assertIsNone(restarts.parse_record(EXIT_A.replace("utime=1765768502123456", "utime=1765768502123457")))
        self.assertIsNone(restarts.parse_record("respawn: cannot fork: Resource temporarily unavailable"))

    def test_each_restart_is_timed_to_the_new_process_first_message(self):
        recs = [restarts.parse_record(x) for x in (EXIT_A, SPAWN_B, EXIT_B, SPAWN_C)]
        # The listener's events: B (killed 3 ms into its start-up) sent nothing; C's STATUS 20 ms after A's exit,
        # its first data 25 ms after; a STATUS of another pid is not C's.
        t = 1765768502123456
        bus = restarts.BusIndex([(t + 15000, "STATUS_GYRO", 9999), (t + 20000, "STATUS_GYRO", 4260),
                                 (t + 25000, "GYRO", None), (t - 500, "GYRO", None)])
        rows = restarts.restarts(recs, lambda pid, t0, t1: bus.first({"STATUS_GYRO", "GYRO"}, pid, t0, t1))
        self.assertEqual(len(rows), 2)
        self.assertEqual((rows[0]["new_pid"], rows[0]["first_us"], rows[0]["lived_us"]), (4250, None, 3000))
        self.assertEqual((rows[1]["old_pid"], rows[1]["new_pid"], rows[1]["spawn_us"]), (4250, 4260, 100))
        self.assertEqual((rows[1]["first_us"], rows[1]["channel"]), (t + 20000 - 1765768502126600, "STATUS_GYRO"))
        s = restarts.summary(rows)
        self.assertEqual((s["count"], s["silent"]), (1, 1))
        self.assertAlmostEqual(s["max_ms"], 16.856)
        self.assertIsNone(restarts.summary([])["max_ms"])


if __name__ == "__main__":
    unittest.main()
