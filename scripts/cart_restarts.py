"""Every restart of a cart's processes, timed from the respawner's record of the exit to the new process's first
message on the bus (docs/cart.md, Restarts).

Usage: cart_restarts.py CART_FILE BUS_LOG. BUS_LOG: an LCM log a listener (lcm-logger) wrote of the bus while the
processes were killed: its event times are the kernel's receive times. The records are in each process's log,
<log_dir>/<host>/<name>.log (supervisord keeps the respawner's stderr there, with the process's). The new process's
first message is its first STATUS_<NAME> naming its pid: every process publishes one as soon as it is ready, before
anything else it sends, and the pid tells it from what the killed process still had on its way (a pose of the old
estimator was once received 0.2 ms after its exit record).

Prints one line per restart, then "process NAME restarts N silent K max_ms X median_ms Y" per process and
"restarts_total N silent K max_ms X" (silent: a new process that sent nothing before it was killed too, in its
start-up; its restart is timed by its successor's row); "held_back NAME ..." for a process held back.
"""
import os
import sys

import cartfile
import mocart_cart
import restarts


def bus_events(path, wanted):
    import mocart_log
    from mocart import status_t
    events = []
    for ev in mocart_log.events(path):
        if ev.channel not in wanted:
            continue
        pid = None
        if ev.channel.startswith("STATUS_"):
            try:
                pid = status_t.decode(ev.data).pid
            except ValueError:
                continue
        events.append((ev.timestamp, ev.channel, pid))
    return events


def records_of(cart, p):
    path = os.path.join(cart.host_log_dir(cart.host(p.host)), f"{p.name}.log")
    try:
        with open(path, errors="replace") as f:
            return [r for r in map(restarts.parse_record, f) if r]
    except OSError:
        return []


def line(name, r):
    head = f"restart {name} pid {r['old_pid']} {r['cause']} -> pid {r['new_pid']}: spawned {r['spawn_us'] / 1000:.2f} ms"
    if r["first_us"] is not None:
        return f"{head}, first message {r['first_us'] / 1000:.2f} ms ({r['channel']})"
    if r["lived_us"] is not None:
        return f"{head}; pid {r['new_pid']} sent no STATUS in its {r['lived_us'] / 1000:.1f} ms (killed in start-up)"
    return f"{head}; no message from pid {r['new_pid']} on the bus log"


def main():
    cart = cartfile.load(sys.argv[1], mocart_cart.ROOT)
    procs = cart.processes()
    index = restarts.BusIndex(bus_events(sys.argv[2], {p.status_channel for p in procs}))
    total = []
    fmt = lambda v: "-" if v is None else f"{v:.2f}"  # noqa: E731
    for p in procs:
        recs = records_of(cart, p)
        rows = restarts.restarts(recs, lambda pid, t0, t1, p=p: index.first({p.status_channel}, pid, t0, t1))
        for r in rows:
            print(line(p.name, r))
        s = restarts.summary(rows)
        total += rows
        print(f"process {p.name} restarts {s['count']} silent {s['silent']} max_ms {fmt(s['max_ms'])} "
              f"median_ms {fmt(s['median_ms'])}")
        hb = restarts.held_back(recs)
        if hb:
            print(f"held_back {p.name} exits {hb.fields.get('exits')} span_s {hb.fields.get('span_s')}")
    s = restarts.summary(total)
    print(f"restarts_total {s['count']} silent {s['silent']} max_ms {fmt(s['max_ms'])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
