"""mocart-cart: one command for a whole cart (docs/cart.md).

Each cart computer runs supervisord with a configuration generated from the cart file (`mocart-cart supervisord`,
started by systemd on a real cart). mocart-cart drives them all through supervisord's XML-RPC interface: it clears
every host's state folder, announces the session on CART_SESSION, starts the processes in order (recorder first),
shows one status table (supervisor state and the processes' own STATUS_<NAME> from the bus), and stops them in the
reverse order (recorder last).
"""
import argparse
import contextlib
import datetime
import os
import socket
import sys
import time
import xmlrpc.client

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "pylib"))
import cartfile  # noqa: E402
import mocart_bus  # noqa: E402  (tools/pylib: the bus and the table, shared with mocart-top)
from mocart_bus import counters  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
TOOL = os.path.join(ROOT, "tools", "mocart-cart")
EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INPUT = 0, 1, 2, 3


def log(msg):
    print(f"[cart] {msg}", flush=True)


# ---- Supervisor control -------------------------------------------------------------------------------------------

class Supervisor:
    """One host's supervisord, over XML-RPC with the cart's credentials."""

    def __init__(self, cart, host, timeout_s=5.0):
        self.host = host
        url = f"http://{cart.username}:{cart.password}@{host.address}:{host.port}/RPC2"
        self.rpc = xmlrpc.client.ServerProxy(url, transport=_Transport(timeout_s), allow_none=True)

    def state(self):
        return self.rpc.supervisor.getState()["statename"]

    def info(self):
        return {i["name"]: i for i in self.rpc.supervisor.getAllProcessInfo()}

    def start(self, name, wait=True):
        try:
            return self.rpc.supervisor.startProcess(name, wait)
        except xmlrpc.client.Fault as f:
            if "ALREADY_STARTED" in f.faultString:
                return True
            raise

    def stop(self, name):
        try:
            return self.rpc.supervisor.stopProcess(name, True)
        except xmlrpc.client.Fault as f:
            if "NOT_RUNNING" in f.faultString:
                return True
            raise


class _Transport(xmlrpc.client.Transport):
    def __init__(self, timeout_s):
        super().__init__()
        self.timeout_s = timeout_s

    def make_connection(self, host):
        c = super().make_connection(host)
        c.timeout = self.timeout_s
        return c


def connect_all(cart, hosts=None):
    """A Supervisor per host; raises RuntimeError naming every host that cannot be reached."""
    sups, bad = {}, []
    for h in cart.hosts:
        if hosts and h.name not in hosts:
            continue
        s = Supervisor(cart, h)
        try:
            st = s.state()
            if st != "RUNNING":
                bad.append(f"{h.name} ({h.address}:{h.port}): supervisord is {st}")
            sups[h.name] = s
        except xmlrpc.client.ProtocolError as e:
            hint = " (wrong cart.supervisor credentials?)" if e.errcode == 401 else ""
            bad.append(f"{h.name} ({h.address}:{h.port}): HTTP {e.errcode} {e.errmsg}{hint}")
        except (OSError, socket.timeout) as e:
            bad.append(f"{h.name} ({h.address}:{h.port}): {e} (is `mocart-cart supervisord` running there?)")
    if bad:
        raise RuntimeError("cannot control: " + "; ".join(bad))
    return sups


# ---- The bus: the session announcement and the processes' STATUS -------------------------------------------------

class Bus(mocart_bus.Bus):
    """CART_SESSION out, STATUS_<NAME> of the cart's processes in (mocart_bus.Bus: LCM in a thread)."""

    def __init__(self, cart):
        from mocart import cart_session_t
        self.cart = cart
        self.session_t = cart_session_t
        self.announce = None
        self.next_announce = 0.0
        super().__init__(cart.lcm_url, [p.status_channel for p in cart.processes()])

    def on_tick(self, now):
        if self.announce and now >= self.next_announce:
            self.lcm.publish("CART_SESSION", self._session_msg(now).encode())
            self.next_announce = now + 0.25

    def _session_msg(self, now):
        m = self.session_t()
        m.utime = int(now * 1e6)
        m.cart = self.cart.name
        m.session_id, m.start_utime, m.state = self.announce
        return m

    def announce_session(self, session_id, start_utime, state):
        self.announce = (session_id, start_utime, state)


# ---- Commands -----------------------------------------------------------------------------------------------------

def cmd_check(cart, a):
    log(f"{cart.path}: cart {cart.name}, {len(cart.hosts)} host(s), bus {cart.lcm_url}")
    for p in cart.processes():
        h = cart.host(p.host)
        log(f"  {p.order:3d} {h.name:10s} {p.name:12s} {' '.join(cartfile.command(cart, p))}")
    return EXIT_OK


def cmd_supervisor_conf(cart, a):
    text = cartfile.supervisor_conf(cart, cart.host(a.host), TOOL)
    if a.output:
        with open(a.output, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return EXIT_OK


def cmd_supervisord(cart, a):
    """Writes this host's configuration next to its logs and runs supervisord in the foreground (systemd's
    ExecStart, or a test's namespace)."""
    h = cart.host(a.host)
    logs = cart.host_log_dir(h)
    os.makedirs(logs, exist_ok=True)
    os.makedirs(cart.host_state_dir(h), exist_ok=True)
    conf = os.path.join(logs, "supervisord.conf")
    with open(conf, "w") as f:
        f.write(cartfile.supervisor_conf(cart, h, TOOL))
    os.chmod(conf, 0o600)  # it holds the password's hash
    exe = a.supervisord or "supervisord"
    os.execvp(exe, [exe, "-n", "-c", conf])


def cmd_clear_state(a):
    """Run by each host's supervisord (program mocart-prepare) before a session: empties the state folder."""
    d = a.dir
    os.makedirs(d, exist_ok=True)
    n = 0
    for e in os.scandir(d):
        if e.is_file() or e.is_symlink():
            os.unlink(e.path)
            n += 1
    print(f"cleared {n} file(s) from {d}")
    return EXIT_OK


def prepare(cart, sups):
    for name, s in sups.items():
        s.start("mocart-prepare", True)
        for _ in range(50):
            i = s.rpc.supervisor.getProcessInfo("mocart-prepare")
            if i["statename"] in ("EXITED", "FATAL", "STOPPED") and i["stop"] >= i["start"]:
                break
            time.sleep(0.05)
        if i["statename"] != "EXITED" or i["exitstatus"] != 0:
            raise RuntimeError(f"{name}: clearing the state folder failed ({i['statename']}, exit {i['exitstatus']}); "
                               f"see {cart.host_log_dir(cart.host(name))}/mocart-prepare.log")


def up(cart, sups, bus, session_id, start_in_s):
    """Clears the state folders, announces the session, starts every process in order."""
    prepare(cart, sups)
    start_utime = int((time.time() + start_in_s) * 1e6)
    bus.announce_session(session_id, start_utime, "starting")
    log(f"session {session_id}: start at {datetime.datetime.fromtimestamp(start_utime / 1e6).strftime('%H:%M:%S.%f')[:-3]}"
        f", announced on CART_SESSION")
    time.sleep(0.3)  # the first announcements are out before the first process listens for one
    # Spawned in order, a group (same order) at a time, each group given a moment to subscribe before the next;
    # supervisord's startsecs (the time a process must stay up to count as RUNNING) is waited for all at once.
    procs = cart.processes()
    for k, p in enumerate(procs):
        if k > 0 and p.order != procs[k - 1].order:
            time.sleep(0.3)
        sups[p.host].start(p.name, False)
    # supervisord reports the respawner RUNNING at once (startsecs=0); a process counts as started when its
    # respawner has run for its start_s without holding it back (a crash loop at start-up ends the respawner).
    # Its time up is counted from when this loop first saw it RUNNING: supervisord's own start and now are whole
    # seconds, and a respawner spawned just before a second's turn had "1 s" up 10 ms later (a crash loop held back
    # 0.1 s after its start was taken for running: integration.cart_holdback).
    deadline = time.time() + max(p.start_s for p in procs) + 10
    pending = list(procs)
    running_since = {}
    while pending and time.time() < deadline:
        infos = {h: s.info() for h, s in sups.items()}
        for p in list(pending):
            i = infos[p.host][p.name]
            st = i["statename"]
            if st == "RUNNING":
                running_since.setdefault((p.host, p.name), time.time())
            if st == "RUNNING" and time.time() - running_since[(p.host, p.name)] >= p.start_s or \
                    p.finite and st == "EXITED" and i["exitstatus"] == 0:
                log(f"  {p.host}/{p.name} running (pid {i['pid']})")
                pending.remove(p)
            elif st in ("FATAL", "EXITED", "STOPPED", "BACKOFF"):
                why = cartfile.supervisor_state(p, i) if st != "EXITED" or i["exitstatus"] == cartfile.EXIT_HELD_BACK \
                    else f"EXITED with {i['exitstatus']}"
                raise RuntimeError(f"{p.host}/{p.name} did not start: {why} {i['spawnerr']}".rstrip() +
                                   f"; see {i['stdout_logfile']} on {p.host}")
        time.sleep(0.1)
    if pending:
        raise RuntimeError("not running after bring-up: " + ", ".join(f"{p.host}/{p.name}" for p in pending) +
                           f"; see their logs in {cart.log_dir}/<host>/ on each host")
    bus.announce_session(session_id, start_utime, "running")
    return start_utime


def down(cart, sups, bus=None):
    """Stops every process in the reverse order (recorder last); returns the processes that did not stop cleanly."""
    if bus and bus.announce:
        sid, st, _ = bus.announce
        bus.announce_session(sid, st, "stopping")
    bad = []
    for p in reversed(cart.processes()):
        s = sups[p.host]
        before = s.rpc.supervisor.getProcessInfo(p.name)
        s.stop(p.name)
        after = s.rpc.supervisor.getProcessInfo(p.name)
        log(f"  stopped {p.host}/{p.name} ({before['statename']} -> {after['statename']})")
        if after["statename"] not in ("STOPPED", "EXITED"):
            bad.append(p.name)
    return bad


def table(cart, sups, bus, seen_pids):
    """One status table: supervisor state (or the hold-back), the process's pid and uptime, restarts, and each
    process's own STATUS. supervisord knows only the respawner: the pid, uptime and restarts are the process's own,
    from its STATUS (supervisord's pid, the respawner's, until one is heard)."""
    rows = [("host", "process", "supervisor", "pid", "up s", "restarts", "STATUS", "in", "out", "err", "drops",
             "gaps", "clock us", "age s")]
    warn = []
    now = time.time()
    status = bus.latest() if bus else {}
    infos = {}
    for h, s in sups.items():
        try:
            infos[h] = s.info()
        except (OSError, xmlrpc.client.Error) as e:  # a host that went away: shown, not fatal
            infos[h] = {}
            warn.append(f"{h}: its supervisord does not answer ({e})")
    for p in cart.processes():
        i = infos[p.host].get(p.name, {})
        st = status.get(p.name)
        c = counters(st[1]) if st else {}
        running = i.get("statename") == "RUNNING"
        pid = st[1].pid if st and running else i.get("pid", 0)
        seen = seen_pids.setdefault(p.name, [])
        if pid and (not seen or seen[-1] != pid):
            seen.append(pid)
        restarts = c.get("restarts", max(0, len(seen) - 1))
        started = c.get("started_utime", 0) / 1e6 if st else i.get("start", 0)
        up_s = int(now - started) if running and started else 0
        off = c.get("clock_offset_us")
        if off is not None and c.get("clock_samples", 0) > 0 and abs(off) > cart.clock_warn_us:
            warn.append(f"{p.host}/{p.name}: clock offset {off} us to the recorder's host (> {cart.clock_warn_us} us)")
        state = cartfile.supervisor_state(p, i)
        if i.get("statename") in ("FATAL", "BACKOFF"):
            warn.append(f"{p.host}/{p.name}: {i.get('statename')} {i.get('spawnerr', '')}")
        elif state != i.get("statename", "?"):
            warn.append(f"{p.host}/{p.name}: {state}; not restarted (see {i.get('stdout_logfile', 'its log')})")
        rows.append((p.host, p.name, state, str(pid or "-"), str(up_s), str(restarts),
                     st[1].state if st else "-",
                     str(st[1].messages_in) if st else "-", str(st[1].messages_out) if st else "-",
                     str(st[1].errors) if st else "-", str(st[1].drops) if st else "-",
                     str(st[1].seq_gaps) if st else "-",
                     str(off) if off is not None else "-", f"{now - st[0]:.1f}" if st else "-"))
    return "\n".join(mocart_bus.text_table(rows)), warn


def watch(cart, sups, bus, until_finite, interval_s, once=False):
    """Prints the table every interval (plain refresh, works over ssh); returns when every `finite` process has
    exited by itself, or on Ctrl-C."""
    seen = {}
    finite = [p for p in cart.processes() if p.finite]
    try:
        while True:
            text, warn = table(cart, sups, bus, seen)
            stamp = datetime.datetime.now().strftime("%H:%M:%S")
            print(f"--- {cart.name} {stamp}\n{text}", flush=True)
            for w in warn:
                print(f"WARNING: {w}", flush=True)
            if once:
                return seen
            if until_finite and finite:
                try:
                    infos = {h: s.info() for h, s in sups.items()}
                except (OSError, xmlrpc.client.Error):
                    infos = None  # a host not answering: shown in the table; go on watching
                if infos and all(infos[p.host][p.name]["statename"] == "EXITED"
                                 and infos[p.host][p.name]["exitstatus"] == 0 for p in finite):
                    log("every finite process has finished")
                    return seen
            time.sleep(interval_s)
    except KeyboardInterrupt:
        log("interrupted")
        return seen


@contextlib.contextmanager
def controlled(cart):
    """Every host's supervisord, and the bus (closed on the way out)."""
    sups = connect_all(cart)
    bus = Bus(cart)
    try:
        yield sups, bus
    finally:
        bus.close()


def session_id(a):
    return a.session_id or datetime.datetime.now().strftime("%Y%m%d-%H%M%S")


def cmd_up(cart, a):
    with controlled(cart) as (sups, bus):
        sid = session_id(a)
        up(cart, sups, bus, sid, a.start_in)
        time.sleep(a.announce_s)  # every process has heard the session (and kept it in its state folder)
        print(table(cart, sups, bus, {})[0])
        log(f"up: session {sid}, recording into {cart.recordings}/{sid} on the recorder's host")
        return EXIT_OK


def cmd_down(cart, a):
    bad = down(cart, connect_all(cart))
    if bad:
        log(f"did not stop cleanly: {', '.join(bad)}")
        return EXIT_FAILED
    log("down")
    return EXIT_OK


def cmd_status(cart, a):
    with controlled(cart) as (sups, bus):
        time.sleep(2.2 if a.once else 0)  # a STATUS from each process (1 Hz, and the recorder's a little slower)
        watch(cart, sups, bus, False, a.interval, once=a.once)
        return EXIT_OK


def cmd_run(cart, a):
    """up, watch until the finite processes finish (or Ctrl-C), down."""
    with controlled(cart) as (sups, bus):
        sid = session_id(a)
        up(cart, sups, bus, sid, a.start_in)
        time.sleep(a.quiet_s)  # nothing asks the supervisors anything meanwhile (a drill timing restarts)
        watch(cart, sups, bus, True, a.interval)
        time.sleep(a.settle_s)  # the estimator's last outputs reach the recorder
        bad = down(cart, sups, bus)
        log(f"session {sid}: recorded into {cart.recordings}/{sid} on the recorder's host")
        procs = {p.name: p for p in cart.processes()}
        failed = [f"{h}/{name} " + (cartfile.held_back_text(procs[name]) if i["exitstatus"] == cartfile.EXIT_HELD_BACK
                                    else f"exit {i['exitstatus']}")
                  for h, s in sups.items() for name, i in s.info().items()
                  if name in procs and i["statename"] == "EXITED" and i["exitstatus"] != 0]
        if bad or failed:
            log("failed: " + ", ".join(bad + failed))
            return EXIT_FAILED
        return EXIT_OK


def main(argv=None):
    ap = argparse.ArgumentParser(prog="mocart-cart", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)

    def with_cart(name, helptext):
        p = sub.add_parser(name, help=helptext)
        p.add_argument("cart", help="cart file (YAML, docs/cart.md)")
        return p

    with_cart("check", "read and check the cart file, print what each host would run")
    p = with_cart("supervisor-conf", "print (or write) one host's supervisord configuration")
    p.add_argument("--host", required=True)
    p.add_argument("-o", "--output")
    p = with_cart("supervisord", "write this host's configuration and run supervisord in the foreground")
    p.add_argument("--host", required=True)
    p.add_argument("--supervisord", help="the supervisord program (default: supervisord on PATH)")
    for name, h in (("up", "bring the whole cart up: clear state, announce the session, start in order"),
                    ("run", "up, watch until the finite processes finish (or Ctrl-C), down")):
        p = with_cart(name, h)
        p.add_argument("--session-id", help="session id (default: the local time, YYYYMMDD-HHMMSS)")
        p.add_argument("--start-in", type=float, default=3.0,
                       help="seconds from now to the session start (simulated drivers start there; default 3)")
        p.add_argument("--interval", type=float, default=2.0, help="status table refresh, s (default 2)")
        p.add_argument("--announce-s", type=float, default=1.0, help=argparse.SUPPRESS)
        p.add_argument("--settle-s", type=float, default=1.0,
                       help="wait after the finite processes end, before stopping the rest, s (default 1)")
        if name == "run":
            p.add_argument("--quiet-s", type=float, default=0.0,
                           help="after bring-up, wait this long before the first status table: nothing asks the "
                                "supervisors anything meanwhile (a drill timing restarts; default 0)")
    with_cart("down", "stop every process in reverse order (recorder last)")
    p = with_cart("status", "the status table, refreshed (Ctrl-C to leave) or --once")
    p.add_argument("--once", action="store_true")
    p.add_argument("--interval", type=float, default=2.0)
    p = sub.add_parser("clear-state", help=argparse.SUPPRESS)
    p.add_argument("dir")
    a = ap.parse_args(argv)
    if a.cmd == "clear-state":
        return cmd_clear_state(a)
    try:
        cart = cartfile.load(a.cart, ROOT)
    except cartfile.CartFileError as e:
        print(f"mocart-cart: bad cart file: {e}", file=sys.stderr)
        return EXIT_USAGE
    try:
        return {"check": cmd_check, "supervisor-conf": cmd_supervisor_conf, "supervisord": cmd_supervisord,
                "up": cmd_up, "down": cmd_down, "status": cmd_status, "run": cmd_run}[a.cmd](cart, a)
    except cartfile.CartFileError as e:
        print(f"mocart-cart: bad cart file: {e}", file=sys.stderr)
        return EXIT_USAGE
    except (RuntimeError, xmlrpc.client.Fault, OSError) as e:
        print(f"mocart-cart: {e}", file=sys.stderr)
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
