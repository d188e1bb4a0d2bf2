"""What mocart's Python tools share about the bus (tools/mocart-cart, tools/mocart-top).

`Bus`: one LCM instance handled in a thread, keeping the latest STATUS_<NAME> of each process (status_t) and calling
a subclass's hooks for every other message and once per loop; `counters(status)`: a status_t's named counters as a
dict; `text_table(rows)`: rows of strings as aligned columns. Needs the pinned `lcm` wheel (.venv) and mocart's
generated Python types (build/lcmtypes/gen) on PYTHONPATH.
"""
import threading
import time

STATUS_PREFIX = "STATUS_"


def counters(m):
    """A status_t's named counters, name -> value."""
    return dict(zip(m.counter_names, m.counter_values))


def status_name(channel):
    """STATUS_ESTIMATOR -> estimator (the process's name as the cart file and the tools write it)."""
    return channel[len(STATUS_PREFIX):].lower() if channel.startswith(STATUS_PREFIX) else channel.lower()


def text_table(rows, sep="  "):
    """Rows (sequences of strings, the first the header) as left-aligned columns, one string per row."""
    if not rows:
        return []
    widths = [max(len(r[k]) for r in rows) for k in range(len(rows[0]))]
    return [sep.join(v.ljust(widths[k]) for k, v in enumerate(r)).rstrip() for r in rows]


class Bus:
    """LCM in a thread. STATUS_<NAME> messages on `status_channels` (a regex, or a list of channels) are decoded into
    `latest()`: process name -> (receive time, status_t); a malformed one is counted (`bad_status`) and skipped.
    Subclasses override `on_message(channel, data, now)` (subscribed with `subscribe_all`) and `on_tick(now)`. A log
    chunk (LOG_CHUNK: stock lcm-logplayer replaying a mocart log) is given as the messages it holds (one that does not
    unpack is counted in `bad_chunks` and skipped)."""

    def __init__(self, url, status_channels="STATUS_[A-Z0-9_]+", subscribe_all=False, queue_capacity=None,
                 thread=True, clock=time.time):
        import lcm  # the pinned wheel in .venv
        from mocart import status_t
        self.lcm = lcm.LCM(url) if url else lcm.LCM()
        self.status_t = status_t
        self.clock = clock  # receive times: time.time (mocart-cart), or time.monotonic (never steps: mocart-top)
        self.status = {}  # process name -> (receive time, status_t)
        self.bad_status = 0
        self.chunks = self.bad_chunks = 0
        self.lock = threading.Lock()
        self.stop = threading.Event()
        subs = []
        if subscribe_all:
            subs.append(self.lcm.subscribe(".*", self._on_any))
        else:
            for ch in [status_channels] if isinstance(status_channels, str) else status_channels:
                subs.append(self.lcm.subscribe(ch, self._on_status))
        if queue_capacity is not None:  # LCM's default (30 messages) drops whatever arrives while Python is busy
            for sub in subs:
                sub.set_queue_capacity(queue_capacity)
        self.rx = None
        if thread:
            self.rx = threading.Thread(target=self._loop, daemon=True)
            self.rx.start()

    def _decode_status(self, channel, data, now):
        try:
            m = self.status_t.decode(data)
        except Exception:  # a malformed STATUS is counted and skipped
            self.bad_status += 1
            return None
        with self.lock:
            self.status[status_name(channel)] = (now, m)
        return m

    def _on_status(self, channel, data):
        self._decode_status(channel, data, self.clock())

    def _on_any(self, channel, data):
        now = self.clock()
        if channel != "LOG_CHUNK":
            self.on_message(channel, data, now)
            return
        import mocart_log
        try:
            inner = mocart_log.unpack_chunk(data)
        except mocart_log.ChunkError:
            self.bad_chunks += 1
            return
        self.chunks += 1
        for ev in inner:
            self.on_message(ev.channel, ev.data, now)

    def on_message(self, channel, data, now):
        """Every message, when subscribed with subscribe_all (the subclass decodes STATUS with _decode_status)."""

    def on_tick(self, now):
        """Called from the receive thread about every 50 ms."""

    def _loop(self):
        while not self.stop.is_set():
            self.lcm.handle_timeout(50)
            self.on_tick(self.clock())

    def pump(self, seconds, drain_max_s=1.0):
        """Without the thread (thread=False): handle messages for `seconds`, then whatever is already waiting (for at
        most drain_max_s more), so that what the caller looks at next includes everything received until now."""
        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            if left <= 0:
                break
            self.lcm.handle_timeout(max(1, int(left * 1000)))
        stop = time.monotonic() + drain_max_s
        while time.monotonic() < stop and self.lcm.handle_timeout(0) > 0:
            pass

    def latest(self):
        with self.lock:
            return dict(self.status)

    def close(self):
        self.stop.set()
        if self.rx:
            self.rx.join(timeout=1)
