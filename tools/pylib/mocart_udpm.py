"""LCM's UDP multicast bus read from a socket of our own, for Python tools that must see every message cheaply
(tools/mocart-view). LCM's Python binding costs about 30 us a message here (its receive thread, a queue, a call into
Python): at a real cart's 2000-2500 msg/s that alone is 7 % of a core. This reads the datagrams in batches from a
non-blocking socket of its own (as the C++ estimator and recorder do, docs/processes.md, Reading the bus) and hands
out (channel, payload) pairs.

The wire format is LCM's (lcm/lcm_udpm.c): a short message is one datagram, magic "LC02", a sequence number, the
channel (NUL-terminated) and the payload; a longer one comes in fragments, magic "LC03", sequence number, payload
size, fragment offset, fragment number, fragment count, the channel in the first fragment only. Fragments are put
together per sender and sequence number; a message whose fragments do not all arrive is counted (`incomplete`), as
is a datagram that is neither (`bad`). Every mocart message is one datagram (they stay under 65 kB by design).
"""
import re
import socket
import struct

MAGIC_SHORT = 0x4C433032  # "LC02"
MAGIC_LONG = 0x4C433033  # "LC03"
SHORT, LONG = struct.pack(">I", MAGIC_SHORT), struct.pack(">I", MAGIC_LONG)
DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0"


def parse_url(url):
    """udpm://GROUP:PORT?opts -> (group, port, {opt: value}); ValueError for anything else (the caller falls back to
    LCM's own binding)."""
    m = re.match(r"^udpm://([0-9.]+):([0-9]+)(?:\?(.*))?$", url or DEFAULT_URL)
    if not m:
        raise ValueError(f"{url}: not a udpm:// URL")
    opts = dict(kv.split("=", 1) for kv in (m.group(3) or "").split("&") if "=" in kv)
    return m.group(1), int(m.group(2)), opts


class Reassembler:
    """LCM datagrams -> messages: `datagram(buf, size, sender, handler)` calls handler(channel, payload) for a whole
    message and returns 1, else 0 (a fragment kept, or a bad datagram counted)."""

    def __init__(self):
        self.partial = {}  # (sender, seqno) -> [channel, payload bytearray, fragments left, size]
        self.bad = self.incomplete = 0
        self.names = {}  # a channel's bytes -> its name (decoded once)

    def datagram(self, buf, size, sender, handler):
        if size < 8:
            self.bad += 1
            return 0
        if buf.startswith(SHORT):
            end = buf.find(0, 8, size)
            if end < 0:
                self.bad += 1
                return 0
            raw = bytes(buf[8:end])
            channel = self.names.get(raw)
            if channel is None:
                channel = raw.decode("utf-8", "replace")
                if len(self.names) < 4096:  # a fuzzed bus's made-up channels are decoded each time
                    self.names[raw] = channel
            handler(channel, bytes(memoryview(buf)[end + 1:size]))
            return 1
        if buf.startswith(LONG):
            return self._fragment(buf, size, sender, handler)
        self.bad += 1
        return 0

    def _fragment(self, buf, size, sender, handler):
        if size < 20:
            self.bad += 1
            return 0
        seqno, total, offset, number, count = struct.unpack_from(">IIIHH", buf, 4)
        key = (sender, seqno)
        data_at = 20
        if number == 0:
            end = buf.find(b"\0", 20, size)
            if end < 0:
                self.bad += 1
                return 0
            if key in self.partial:
                self.incomplete += 1
            self.partial[key] = [bytes(buf[20:end]).decode("utf-8", "replace"), bytearray(total), count, total]
            data_at = end + 1
            if len(self.partial) > 64:  # senders that stopped mid-message: their leftovers are lost messages
                for k in list(self.partial)[:-64]:
                    del self.partial[k]
                    self.incomplete += 1
        p = self.partial.get(key)
        if p is None or offset + size - data_at > p[3]:
            self.bad += 1  # a fragment of a message whose first fragment never came, or that does not fit it
            return 0
        p[1][offset:offset + size - data_at] = buf[data_at:size]
        p[2] -= 1
        if p[2] == 0:
            del self.partial[key]
            handler(p[0], bytes(p[1]))
            return 1
        return 0


class UdpmReader:
    """The bus's datagrams from a socket of our own. `read(handler)` calls handler(channel, payload) for every
    message waiting (at most `limit`) and returns how many; `fileno()` for select()."""

    def __init__(self, url, recv_buf_bytes=8 << 20):
        group, port, opts = parse_url(url)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # beside the LCM instances of this host
        if hasattr(socket, "SO_REUSEPORT"):
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
        want = int(opts.get("recv_buf_size", recv_buf_bytes))
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, want)
        self.sock.bind(("", port))
        mreq = struct.pack("4s4s", socket.inet_aton(group), socket.inet_aton("0.0.0.0"))
        self.sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, mreq)
        self.sock.setblocking(False)
        self.buf = bytearray(65536)
        self.messages = Reassembler()

    @property
    def bad(self):
        return self.messages.bad

    @property
    def incomplete(self):
        return self.messages.incomplete

    def fileno(self):
        return self.sock.fileno()

    def read(self, handler, limit=10000):
        n = 0
        recv, buf, put = self.sock.recvfrom_into, self.buf, self.messages.datagram
        for _ in range(limit):
            try:
                size, sender = recv(buf)
            except (BlockingIOError, InterruptedError):
                break
            n += put(buf, size, sender, handler)
        return n

    def close(self):
        self.sock.close()
