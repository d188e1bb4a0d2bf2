"""C3D fixtures of the DEC and SGI/MIPS processor types, made from an Intel file (not recorded on a DEC or an SGI).

An independent writer (Python struct, not mocart's C++ converter) re-encodes an Intel C3D image for another
processor: the header's words, floats and event times, every parameter record (walked by its next-offset; int16 and
float values by the record's type), and the declared frames of the data section (int16 or float by the sign of
POINT:SCALE). Then the independent pure-Python `c3d` reader must read every fixture exactly as it reads the Intel
original (header, events, every parameter value, every point and analog sample), so the fixtures are real C3D files
by another implementation's reading.

    c3d_fixtures.py INTEL OUTDIR [--int16]
        -> OUTDIR/intel.c3d (the original with two header events added), OUTDIR/intel_mips.c3d, intel_dec.c3d;
           with --int16 also OUTDIR/int16.c3d (the same, float data rewritten as int16 data) and int16_mips.c3d,
           int16_dec.c3d. Prints what it checked; exit 1 if the c3d reader reads a fixture differently.
"""
import struct
import sys
import warnings

INTEL, DEC, MIPS = 84, 85, 86


def dec_bytes(x):
    """IEEE single -> DEC F-float (4 bytes as stored): the IEEE bits of 4x with their 16-bit words swapped."""
    if x == 0:
        return b"\0\0\0\0"  # DEC has one zero; its sign bit set would be the reserved operand
    if x != x or abs(x) >= 2.0 ** 127 or abs(x) < 2.0 ** -126:
        raise ValueError("%r has no exact DEC F-float encoding" % x)
    (bits,) = struct.unpack("<I", struct.pack("<f", x * 4.0))
    return struct.pack("<HH", bits >> 16, bits & 0xFFFF)


class Encoder:
    def __init__(self, src, proc):
        self.src, self.out, self.proc = src, bytearray(src), proc

    def word(self, o):
        (v,) = struct.unpack_from("<H", self.src, o)
        struct.pack_into(">H" if self.proc == MIPS else "<H", self.out, o, v)

    def real(self, o):
        (x,) = struct.unpack_from("<f", self.src, o)
        if self.proc == MIPS:
            self.out[o:o + 4] = self.src[o:o + 4][::-1]
        else:
            self.out[o:o + 4] = dec_bytes(x)


def encode_data(src, out, start, count, proc, is_float):
    """The count data words (float or int16) of src at byte start re-encoded for proc into out: the same conversion
    as Encoder.real and Encoder.word, a whole section at once (numpy)."""
    import numpy as np
    if not is_float:
        a = np.frombuffer(src, dtype="<u2", count=count, offset=start)
        b = a.astype(">u2") if proc == MIPS else a
    elif proc == MIPS:
        b = np.frombuffer(src, dtype="<f4", count=count, offset=start).astype(">f4")
    else:
        a = np.frombuffer(src, dtype="<f4", count=count, offset=start)
        x = np.abs(a[a != 0])
        if np.isnan(x).any() or (x >= 2.0 ** 127).any() or (x < 2.0 ** -126).any():
            raise ValueError("a data word has no exact DEC F-float encoding")
        bits = (a * np.float32(4.0)).view("<u4")
        b = ((bits >> np.uint32(16)) | (bits << np.uint32(16))).astype("<u4")
        b[a == 0] = 0  # DEC has one zero
    data = b.tobytes()
    out[start:start + len(data)] = data


def encode(src, proc):
    """The Intel image src re-encoded for proc (MIPS or DEC)."""
    e = Encoder(src, proc)
    # Header: words 2-6, scale, data block, analog per frame, rate, reserved words, event key and count, the event
    # times (18 floats), one reserved word, the last 22 reserved words. Bytes as they are: block, key, flags, labels.
    for o in list(range(2, 12, 2)) + [16, 18] + list(range(24, 304, 2)) + [394] + list(range(468, 512, 2)):
        e.word(o)
    for o in [12, 20] + list(range(304, 376, 4)):
        e.real(o)
    start = (src[0] - 1) * 512
    end = start + 512 * src[start + 2]
    assert src[start + 3] == INTEL, "the source must be an Intel file"
    e.out[start + 3] = proc
    groups, params, pos = {}, [], start + 4
    while pos + 2 <= end:
        nlen, gid = struct.unpack_from("<bb", src, pos)
        if nlen == 0 or gid == 0:
            break
        name = src[pos + 2:pos + 2 + abs(nlen)].decode("latin-1").upper()
        op = pos + 2 + abs(nlen)
        (nxt,) = struct.unpack_from("<H", src, op)
        e.word(op)
        if gid < 0:
            groups[-gid] = name
        else:
            kind, nd = struct.unpack_from("<bB", src, op + 2)
            dims = src[op + 4:op + 4 + nd]
            n = 1
            for d in dims:
                n *= d
            vals = op + 4 + nd
            for i in range(n):
                if kind == 2:
                    e.word(vals + 2 * i)
                elif kind == 4:
                    e.real(vals + 4 * i)
            params.append((gid, name, kind, vals))
        if nxt == 0:
            break
        pos = op + nxt

    def value(group, name, fmt):
        for gid, pname, kind, vals in params:
            if groups.get(gid) == group and pname == name:
                return struct.unpack_from(fmt, src, vals)[0]
        raise KeyError(group + ":" + name)

    points, analog, first, last, block = struct.unpack_from("<HHHH", src, 2) + struct.unpack_from("<H", src, 16)
    is_float = value("POINT", "SCALE", "<f") < 0
    encode_data(src, e.out, (block - 1) * 512, (last - first + 1) * (4 * points + analog), proc, is_float)
    return bytes(e.out), (last - first + 1), points, analog


def with_header_events(src):
    """The Intel image with two header events (time s, label): the original has none."""
    out = bytearray(src)
    events = [(3.7075, b"LHS "), (4.1325, b"RTO ")]
    struct.pack_into("<HH", out, 298, 12345, len(events))  # 4-character labels, count
    for i, (t, label) in enumerate(events):
        struct.pack_into("<f", out, 304 + 4 * i, t)
        out[376 + i] = 1
        out[396 + 4 * i:400 + 4 * i] = label
    return bytes(out)


def read_all(path):
    """Everything the c3d reader gives: header fields, header events, parameters, frames (points, analog)."""
    import c3d
    import numpy as np
    with open(path, "rb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = c3d.Reader(f)
        h = r.header
        head = (h.point_count, h.analog_count, h.first_frame, h.last_frame, h.max_gap, float(h.scale_factor),
                h.data_block, h.analog_per_frame, float(h.frame_rate))
        events = [(float(t), str(l)) for t, l in h.events]
        params = {}
        for gname, g in r.group_items():
            for pname, p in g.param_items():
                if p.bytes_per_element == 2:
                    v = p.int16_array.tolist() if p.dimensions else [p.int16_value]
                elif p.bytes_per_element == 4:
                    v = p.float_array.tolist() if p.dimensions else [p.float_value]
                else:
                    v = bytes(p.bytes)
                params[gname + ":" + pname] = (p.bytes_per_element, tuple(p.dimensions), v)
        frames = [(n, np.array(pt), np.array(an)) for n, pt, an in r.read_frames(check_nan=False)]
        return r.proc_type, head, events, params, frames


def same(a, b):
    import numpy as np
    pa, ha, ea, ka, fa = a
    pb, hb, eb, kb, fb = b
    if ha != hb:
        return "header %r != %r" % (ha, hb)
    if ea != eb:
        return "header events %r != %r" % (ea, eb)
    if ka.keys() != kb.keys():
        return "parameters differ: %r" % sorted(set(ka) ^ set(kb))
    for k in ka:
        if ka[k] != kb[k]:
            return "parameter %s: %r != %r" % (k, ka[k], kb[k])
    if len(fa) != len(fb):
        return "%d frames != %d" % (len(fa), len(fb))
    for (na, pa_, aa), (nb, pb_, ab) in zip(fa, fb):
        if na != nb or not np.array_equal(pa_, pb_, equal_nan=True) or not np.array_equal(aa, ab, equal_nan=True):
            return "frame %d differs" % na
    return None


def params_of(src):
    """{GROUP:NAME: (type, offset of the first value)} of an Intel image."""
    start = (src[0] - 1) * 512
    end = start + 512 * src[start + 2]
    groups, params, pos = {}, [], start + 4
    while pos + 2 <= end:
        nlen, gid = struct.unpack_from("<bb", src, pos)
        if nlen == 0 or gid == 0:
            break
        name = src[pos + 2:pos + 2 + abs(nlen)].decode("latin-1").upper()
        op = pos + 2 + abs(nlen)
        (nxt,) = struct.unpack_from("<H", src, op)
        if gid < 0:
            groups[-gid] = name
        else:
            params.append((gid, name, struct.unpack_from("<b", src, op + 2)[0], op + 4 + src[op + 3]))
        if nxt == 0:
            break
        pos = op + nxt
    return {groups.get(g, "?") + ":" + n: (k, v) for g, n, k, v in params}


def with_int16_data(src):
    """The float-format Intel image as an int16-format one: POINT:SCALE (and the header's) made positive, every
    coordinate divided by it and rounded, the residual/camera word as the integer it holds, the analog words
    divided by 4 and rounded (to fit int16: a fixture, not a measurement); the file shortened to whole blocks."""
    out = bytearray(src)
    kind, at = params_of(src)["POINT:SCALE"]
    (scale,) = struct.unpack_from("<f", src, at)
    assert kind == 4 and scale < 0, "the source must hold float data"
    struct.pack_into("<f", out, at, -scale)
    struct.pack_into("<f", out, 12, -scale)
    points, analog, first, last = struct.unpack_from("<HHHH", src, 2)
    (block,) = struct.unpack_from("<H", src, 16)
    data = (block - 1) * 512
    n = (last - first + 1) * (4 * points + analog)
    vals = struct.unpack_from("<%df" % n, src, data)
    words = []
    for i, v in enumerate(vals):
        k = i % (4 * points + analog)
        if k >= 4 * points:
            w = round(v / 4)
        elif k % 4 == 3:
            w = int(v)
        else:
            w = round(v / -scale)
        assert -32768 <= w <= 32767, "value %r at word %d does not fit int16" % (v, i)
        words.append(w)
    body = struct.pack("<%dh" % n, *words)
    size = data + len(body)
    size += -size % 512
    return bytes(out[:data]) + body + bytes(size - data - len(body))


def make_and_check(src, src_name, out_dir, tag):
    """tag.c3d = src (Intel); tag_mips.c3d, tag_dec.c3d its re-encodings; each checked by the c3d reader."""
    open("%s/%s.c3d" % (out_dir, tag), "wb").write(src)
    for proc, name in ((MIPS, "mips"), (DEC, "dec")):
        img, frames, points, analog = encode(src, proc)
        open("%s/%s_%s.c3d" % (out_dir, tag, name), "wb").write(img)
        changed = len(img) - sum(x == y for x, y in zip(src, img))
        print("fixture %s/%s_%s.c3d: made from the Intel file %s (not recorded on a %s machine): %d frames of %d "
              "points and %d analog words re-encoded, %d of %d bytes changed" %
              (out_dir, tag, name, src_name, "SGI" if proc == MIPS else "DEC", frames, points, analog, changed,
               len(img)))
    try:
        import c3d
    except ImportError as e:
        print("c3d reader: cannot import the pure-Python c3d package (%s): the fixtures are NOT checked by an "
              "independent reader (mocart's own checks follow)" % e)
        return 0
    ref = read_all("%s/%s.c3d" % (out_dir, tag))
    print("c3d %s reads %s/%s.c3d: processor %s, %s data, %d frames, %d parameters, %d header events" %
          (getattr(c3d, "__version__", "(version unknown)"), out_dir, tag, ref[0],
           "float" if ref[1][5] < 0 else "int16", len(ref[4]), len(ref[3]), len(ref[2])))
    bad = 0
    for name, proc in (("mips", "MIPS"), ("dec", "DEC")):
        got = read_all("%s/%s_%s.c3d" % (out_dir, tag, name))
        why = same(ref, got) if got[0] == proc else "processor %s, expected %s" % (got[0], proc)
        if why:
            print("FAIL: the c3d reader reads %s/%s_%s.c3d differently from %s.c3d: %s" % (out_dir, tag, name, tag,
                                                                                         why))
            bad += 1
        else:
            print("ok: the c3d reader reads %s/%s_%s.c3d (processor %s) exactly as %s.c3d: header, %d header events, "
                  "%d parameters, %d frames of points and analog" % (out_dir, tag, name, got[0], tag, len(got[2]),
                                                                   len(got[3]), len(got[4])))
    return bad


def main(src_path, out_dir, int16=False):
    name = src_path.split("/")[-1]
    src = with_header_events(open(src_path, "rb").read())
    bad = make_and_check(src, name, out_dir, "intel")
    if int16:
        bad += make_and_check(with_int16_data(src), name + " (as int16 data)", out_dir, "int16")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2], "--int16" in sys.argv[3:]))
