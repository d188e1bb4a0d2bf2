"""Kill processes of a running cart with SIGKILL, from outside, by PID, on a schedule; time nothing.

Usage: cart_kill.py CART_FILE NAME@SECONDS[:startup] ... (seconds after the first kill is due: the plan's times
are relative to the start of this script plus --lead-s, default 0). Before the first kill it asks each host's
supervisord once (XML-RPC) for the pid of every process's respawner (mocart-respawn, docs/cart.md); from then on it
asks supervisord nothing: the process itself is the respawner's child, read from /proc, and killed by its PID in
whatever state it is (starting up included). `:startup` then kills its successor too, during its start-up: as soon as
the respawner's new child has become the program (its /proc/PID/exe is no longer the respawner's), after
--startup-delay-ms (default 2 ms), before it has published anything. The restart times come from the respawners'
records and the bus (scripts/cart_restarts.py), not from here: polling a supervisor while timing it changes what
is timed.

Prints one line per kill: "killed NAME pid P at T s (running, up U s)" or "(start-up: D ms after it became the
program)"; "FAIL: ..." when a process cannot be found.
"""
import argparse
import os
import signal
import sys
import time

import cartfile
import mocart_cart


def children(pid):
    """The pids of a process's children (/proc/PID/task/*/children; a scan of /proc where the kernel lacks it)."""
    try:
        out = []
        for t in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{t}/children") as f:
                out += [int(c) for c in f.read().split()]
        return out
    except FileNotFoundError:
        return []
    except OSError:
        pass
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    if int(f.read().rsplit(")", 1)[1].split()[1]) == pid:
                        out.append(int(d))
            except (OSError, IndexError, ValueError):
                pass
    return out


def exe(pid):
    try:
        return os.readlink(f"/proc/{pid}/exe")
    except OSError:
        return ""


def started_s(pid):
    """Seconds since the process started (/proc/PID/stat's starttime against the system's uptime)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            start_ticks = int(f.read().rsplit(")", 1)[1].split()[19])
        with open("/proc/uptime") as f:
            up = float(f.read().split()[0])
        return up - start_ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return float("nan")


def successor(respawner, old, timeout_s=2.0):
    """The respawner's next child once it has exec'd the program (not the fork before it), polled in /proc every
    0.2 ms: (pid, time.monotonic() when it was seen as the program), or (None, 0)."""
    mine = exe(respawner)
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        for c in children(respawner):
            e = exe(c) if c != old else ""
            if e and e != mine:
                return c, time.monotonic()
        time.sleep(0.0002)
    return None, 0.0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cart")
    ap.add_argument("plan", nargs="+", help="NAME@SECONDS or NAME@SECONDS:startup")
    ap.add_argument("--lead-s", type=float, default=0.0, help="seconds before the plan's time 0")
    ap.add_argument("--startup-delay-ms", type=float, default=2.0)
    a = ap.parse_args()
    cart = cartfile.load(a.cart, mocart_cart.ROOT)
    plan = []
    for arg in a.plan:
        name, at = arg.split("@")
        at, _, mode = at.partition(":")
        plan.append((float(at), name, mode == "startup"))
    # The only questions to supervisord: every respawner's pid, once, before the first kill.
    respawner = {}
    for h, s in mocart_cart.connect_all(cart).items():
        for name, i in s.info().items():
            respawner[name] = i["pid"]
    t0 = time.time() + a.lead_s
    rc = 0
    for at, name, startup in sorted(plan):
        time.sleep(max(0.0, t0 + at - time.time()))
        r = respawner.get(name, 0)
        kids = children(r) if r else []
        if not kids:
            print(f"FAIL: {name}: no process under its respawner (pid {r}) at {at} s", flush=True)
            rc = 1
            continue
        pid = kids[0]
        up = started_s(pid)
        os.kill(pid, signal.SIGKILL)
        print(f"killed {name} pid {pid} at {time.time() - t0:.3f} s (running, up {up:.2f} s)", flush=True)
        if not startup:
            continue
        nxt, seen = successor(r, pid)
        if nxt is None:
            print(f"FAIL: {name}: no successor of pid {pid} within 2 s", flush=True)
            rc = 1
            continue
        time.sleep(max(0.0, seen + a.startup_delay_ms / 1000 - time.monotonic()))
        os.kill(nxt, signal.SIGKILL)
        print(f"killed {name} pid {nxt} at {time.time() - t0:.3f} s (start-up: "
              f"{(time.monotonic() - seen) * 1000:.1f} ms after it became the program)", flush=True)
    return rc


if __name__ == "__main__":
    sys.exit(main())
