"""Kill processes of a running cart with SIGKILL, one at a time, and time their restart by the supervisor.

Usage: cart_kill.py CART_FILE NAME@SECONDS ... (seconds after the first call). For each: the pid is asked from the
process's supervisord over XML-RPC (the cart's credentials), killed by that PID, and the supervisor is polled every
20 ms until a new pid is running. Prints one line per kill: "killed NAME pid A at T s; restarted pid B after D s".
"""
import os
import signal
import sys
import time

import cartfile
import mocart_cart


def main():
    cart = cartfile.load(sys.argv[1], mocart_cart.ROOT)
    plan = []
    for arg in sys.argv[2:]:
        name, at = arg.split("@")
        plan.append((float(at), name))
    host_of = {p.name: p.host for p in cart.processes()}
    sups = mocart_cart.connect_all(cart)
    t0 = time.time()
    worst = 0.0
    for at, name in sorted(plan):
        time.sleep(max(0.0, t0 + at - time.time()))
        s = sups[host_of[name]]
        info = s.rpc.supervisor.getProcessInfo(name)
        if info["statename"] != "RUNNING":
            print(f"FAIL: {name} is {info['statename']} at {at} s, not RUNNING: nothing to kill", flush=True)
            return 1
        pid = info["pid"]
        os.kill(pid, signal.SIGKILL)
        k = time.time()
        new = None
        while time.time() - k < 10:
            i = s.rpc.supervisor.getProcessInfo(name)
            if i["pid"] not in (0, pid) and i["statename"] in ("STARTING", "RUNNING"):
                new = i["pid"]
                break
            time.sleep(0.02)
        d = time.time() - k
        worst = max(worst, d)
        if new is None:
            print(f"FAIL: {name} (pid {pid}) not restarted within 10 s", flush=True)
            return 1
        print(f"killed {name} pid {pid} at {k - t0:.2f} s; restarted pid {new} after {d:.3f} s", flush=True)
    print(f"longest restart {worst:.3f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
