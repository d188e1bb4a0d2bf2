"""The cart file's checks (tools/cart/cartfile.py) and the supervisord configuration made from it."""
import configparser
import hashlib
import os
import tempfile
import unittest

import yaml

import cartfile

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
        self.assertEqual(g["autorestart"], "true")  # restart: always
        self.assertEqual(conf["program:encoders"]["autorestart"], "unexpected")
        self.assertIn("--lcm-url udpm://239.255.76.67:7667?ttl=1 --config-free 'a b'", g["command"])
        self.assertIn('MOCART_PROCESS_NAME="gyro"', g["environment"])
        self.assertIn(f'MOCART_STATE_DIR="{self.dir}/state/cart-a"', g["environment"])
        self.assertEqual(conf["program:mocart-prepare"]["command"],
                         f"/repo/tools/mocart-cart clear-state {self.dir}/state/cart-a")
        self.assertFalse(conf.has_section("program:recorder"))  # another host's
        b = configparser.RawConfigParser()
        b.read_string(cartfile.supervisor_conf(cart, cart.host("cart-b"), "x"))
        self.assertEqual(b["program:recorder"]["command"],
                         f"/repo/build/bin/mocart-record {self.dir}/sessions --session bus "
                         "--lcm-url udpm://239.255.76.67:7667?ttl=1")


if __name__ == "__main__":
    unittest.main()
