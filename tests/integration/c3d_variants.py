"""C3D fixtures of every layout the format allows, made from a real Intel file by an independent writer.

Python struct only (no code shared with mocart's C++): the Intel image is parsed into its header, its group and
parameter records and its data frames, changed, and written out again; c3d_fixtures.encode re-encodes the result as
SGI/MIPS or DEC. The variants (each also as MIPS and DEC, and from the int16 form of a float file):

    locked      every group and parameter record's name length negative (locked, as the format marks it)
    shuffled    the parameter records before the group records they belong to (the format fixes no order)
    params      the parameter section at block 3, a block of junk between it and the header (byte 1 of the
                header points there), two spare blocks at its end
    data        two blocks of junk between the parameters and the data (header word 9 and POINT:DATA_START
                agree)
    gaps        spare bytes after every record (each next-offset points past them)
    used        POINT:USED (and the header's point count) 5 below the labels (1 if 5 or fewer): the data that many points
    all         all of the above at once
    long_frames, long_actual, long_long (MIPS float, DEC int16, Intel float, with --long): 66,001 frames of
                two markers (the source's first two, its frames repeated with x shifted by 1 mm per repetition:
                every frame differs) and no analog; the header's 16-bit last frame is 65535; the frame count in
                POINT:FRAMES as a float (long_frames), in TRIAL:ACTUAL_START_FIELD/ACTUAL_END_FIELD as two 16-bit
                words with POINT:FRAMES 65535 (long_actual), in POINT:LONG_FRAMES as a float with POINT:FRAMES
                65535 (long_long); the data padded with zeros to whole blocks (more than one frame of them)

Then the independent `c3d` reader must read every fixture as it reads the original: the same labels, rate and
frames (points and analog sample for sample; the used variant the first POINT:USED points; the long ones the
repeated frames).

    c3d_variants.py INTEL OUTDIR [--long]
        -> OUTDIR/<variant>[_int16][_mips|_dec].c3d; prints one line per fixture and the check; exit 1 on a
           difference
"""
import os
import struct
import sys
import warnings

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import c3d_fixtures  # noqa: E402  (the DEC/MIPS re-encoder and the int16 rewrite)

LAYOUTS = ("locked", "shuffled", "params", "data", "gaps", "used", "all")
# The long files (few: the c3d reader takes seconds over each): the frame count's three places, each in another
# byte order and data format.
LONG = (("long_frames", "", c3d_fixtures.MIPS), ("long_actual", "_int16", c3d_fixtures.DEC),
        ("long_long", "", c3d_fixtures.INTEL))
LONG_FRAMES = 66001  # past 65535; its padding to whole blocks more than one frame, float and int16
JUNK = 0xA5


class Record:
    """A group (gid < 0) or parameter record: name length (its sign the lock), id, name, and what follows the
    next-offset: a group's description, a parameter's type, dimensions, values and description."""

    def __init__(self, nlen, gid, name, body):
        self.nlen, self.gid, self.name = nlen, gid, name
        if gid < 0:
            self.desc = body[1:1 + body[0]]
            return
        self.type, nd = struct.unpack_from("<bB", body, 0)
        self.dims = list(body[2:2 + nd])
        n = 1
        for d in self.dims:
            n *= d
        width = abs(self.type)
        self.values = body[2 + nd:2 + nd + n * width]
        o = 2 + nd + n * width
        self.desc = body[o + 1:o + 1 + body[o]]

    def body(self):
        if self.gid < 0:
            return bytes([len(self.desc)]) + self.desc
        return (struct.pack("<bB", self.type, len(self.dims)) + bytes(self.dims) + self.values +
                bytes([len(self.desc)]) + self.desc)


class Image:
    """An Intel C3D image taken apart: header block, records, the declared frames' data words (bytes)."""

    def __init__(self, src):
        assert src[(src[0] - 1) * 512 + 3] == c3d_fixtures.INTEL, "the source must be an Intel file"
        self.header = bytearray(src[:512])
        start = (src[0] - 1) * 512
        end = start + 512 * src[start + 2]
        self.records, pos = [], start + 4
        while pos + 2 <= end:
            nlen, gid = struct.unpack_from("<bb", src, pos)
            if nlen == 0 or gid == 0:
                break
            op = pos + 2 + abs(nlen)
            (nxt,) = struct.unpack_from("<H", src, op)
            self.records.append(Record(nlen, gid, src[pos + 2:op], src[op + 2:end if nxt == 0 else op + nxt]))
            if nxt == 0:
                break
            pos = op + nxt
        points, analog, first, last = struct.unpack_from("<HHHH", src, 2)
        width = 4 if self.value("POINT", "SCALE", "<f") < 0 else 2
        self.frame_bytes = (4 * points + analog) * width
        data = (struct.unpack_from("<H", src, 16)[0] - 1) * 512
        self.data = bytes(src[data:data + (last - first + 1) * self.frame_bytes])
        assert len(self.data) == (last - first + 1) * self.frame_bytes, "the source's data is shorter than declared"

    def group_id(self, group):
        return next(-r.gid for r in self.records if r.gid < 0 and r.name.upper() == group.encode())

    def param(self, group, name):
        gid = self.group_id(group)
        return next((r for r in self.records if r.gid == gid and r.name.upper() == name.encode()), None)

    def value(self, group, name, fmt):
        return struct.unpack_from(fmt, self.param(group, name).values, 0)[0]

    def set_param(self, group, name, type_, dims, values):
        """A parameter's type, dimensions and values (packed), the record added to the group if it has none."""
        r = self.param(group, name)
        if r is None:
            r = Record(len(name), self.group_id(group), name.encode(), b"\x01\x00\x00\x00")
            self.records.append(r)
        r.type, r.dims, r.values = type_, list(dims), values

    def write(self, param_block=2, spare_blocks=0, data_gap=0, pad=0, shuffled=False, locked=False):
        """The image: header, junk blocks before the parameters (param_block > 2), the records (next-offsets
        pointing pad bytes past each record's end), spare blocks, data_gap junk blocks, the data padded with zeros
        to whole blocks; header word 9 and POINT:DATA_START the data's block."""
        records = sorted(self.records, key=lambda r: r.gid < 0) if shuffled else self.records

        def section(nblocks):
            sect = bytearray(struct.pack("BBBB", 1, 0x50, nblocks, c3d_fixtures.INTEL))
            for r in records:
                body = r.body() + bytes([JUNK]) * pad
                n = len(r.name)
                sect += (struct.pack("<bb", -n if locked else n, r.gid) + r.name + struct.pack("<H", 2 + len(body)) +
                         body)
            return sect + b"\0\0"  # the end of the parameters (a zero name length)

        nblocks = (len(section(0)) + 511) // 512 + spare_blocks
        data_block = param_block + nblocks + data_gap
        head = bytearray(self.header)
        head[0] = param_block
        struct.pack_into("<H", head, 16, data_block)
        if self.param("POINT", "DATA_START") is not None:
            self.set_param("POINT", "DATA_START", 2, [], struct.pack("<H", data_block))
        sect = section(nblocks)
        sect += bytes(512 * nblocks - len(sect))
        junk = bytes([JUNK]) * 512
        data = self.data + bytes(-len(self.data) % 512)
        return bytes(head) + junk * (param_block - 2) + bytes(sect) + junk * data_gap + data


def layout(src, name):
    """The Intel image of layout variant `name` made from the Intel image src."""
    im = Image(src)
    if name in ("used", "all"):
        # POINT:USED 5 below the labels: the data keeps the first points of every frame (and the analog words).
        points, analog = struct.unpack_from("<HH", im.header, 2)
        width = im.frame_bytes // (4 * points + analog)
        keep = points - 5 if points > 5 else points - 1
        frames = [im.data[i:i + im.frame_bytes] for i in range(0, len(im.data), im.frame_bytes)]
        im.data = b"".join(f[:4 * keep * width] + f[4 * points * width:] for f in frames)
        im.frame_bytes = (4 * keep + analog) * width
        struct.pack_into("<H", im.header, 2, keep)
        im.set_param("POINT", "USED", 2, [], struct.pack("<h", keep))
    opts = dict(locked=dict(locked=True), shuffled=dict(shuffled=True), params=dict(param_block=3, spare_blocks=2),
                data=dict(data_gap=2), gaps=dict(pad=3), used={},
                all=dict(locked=True, shuffled=True, param_block=3, spare_blocks=2, data_gap=2, pad=3))[name]
    return im.write(**opts)


def long_file(src, name):
    """The long variant `name`: LONG_FRAMES frames of the source's first two points, no analog."""
    im = Image(src)
    points, analog = struct.unpack_from("<HH", im.header, 2)
    is_float = im.value("POINT", "SCALE", "<f") < 0
    width = 4 if is_float else 2
    frames = [im.data[i:i + 8 * width] for i in range(0, len(im.data), im.frame_bytes)]
    out = bytearray()
    for i in range(LONG_FRAMES):
        f = bytearray(frames[i % len(frames)])
        k = i // len(frames)  # the repetition: x of both points shifted by 1 mm (int16: one step of POINT:SCALE)
        for p in range(2):
            if is_float:
                (x,) = struct.unpack_from("<f", f, 16 * p)
                struct.pack_into("<f", f, 16 * p, x + k)
            else:
                (x,) = struct.unpack_from("<h", f, 8 * p)
                struct.pack_into("<h", f, 8 * p, x + k)
        out += f
    im.data, im.frame_bytes = bytes(out), 8 * width
    struct.pack_into("<HHHH", im.header, 2, 2, 0, 1, 65535)
    im.set_param("POINT", "USED", 2, [], struct.pack("<h", 2))
    lab = im.param("POINT", "LABELS")
    lab.values, lab.dims = lab.values[:2 * lab.dims[0]], [lab.dims[0], 2]
    desc = im.param("POINT", "DESCRIPTIONS")
    if desc is not None:
        desc.values, desc.dims = desc.values[:2 * desc.dims[0]], [desc.dims[0], 2]
    im.set_param("ANALOG", "USED", 2, [], struct.pack("<h", 0))
    if name == "long_frames":
        im.set_param("POINT", "FRAMES", 4, [], struct.pack("<f", LONG_FRAMES))
    else:
        im.set_param("POINT", "FRAMES", 2, [], struct.pack("<H", 65535))
    if name == "long_actual":
        trial(im)
        im.set_param("TRIAL", "ACTUAL_START_FIELD", 2, [2], struct.pack("<HH", 1, 0))
        im.set_param("TRIAL", "ACTUAL_END_FIELD", 2, [2], struct.pack("<HH", LONG_FRAMES & 0xFFFF,
                                                                       LONG_FRAMES >> 16))
    if name == "long_long":
        im.set_param("POINT", "LONG_FRAMES", 4, [], struct.pack("<f", LONG_FRAMES))
    return im.write()


def trial(im):
    """A TRIAL group, added if the image has none (its id one past the largest)."""
    if not any(r.gid < 0 and r.name.upper() == b"TRIAL" for r in im.records):
        gid = max(-r.gid for r in im.records if r.gid < 0) + 1
        im.records.append(Record(5, -gid, b"TRIAL", b"\x00"))


def encoded(intel, proc, frames, frame_words, is_float):
    """The Intel image re-encoded for proc by c3d_fixtures.encode, the data's every frame converted (encode
    converts the frames the header's 16-bit first and last frame declare)."""
    img, _, _, _ = c3d_fixtures.encode(intel, proc)
    out = bytearray(img)
    data = (struct.unpack_from("<H", intel, 16)[0] - 1) * 512
    c3d_fixtures.encode_data(intel, out, data, frames * frame_words, proc, is_float)
    return bytes(out)


def reading(path):
    """(labels of the used points, rate, [(points, analog)]) as the c3d reader gives them."""
    import c3d
    import numpy as np
    with open(path, "rb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = c3d.Reader(f)
        labels = [s.strip() for s in r.point_labels][:r.point_used]
        return labels, float(r.point_rate), [(np.array(p), np.array(a)) for _, p, a in r.read_frames(check_nan=False)]


def differs(want, got, tol=0.0):
    """Why the c3d reader's reading got is not want (labels, rate, frames: the points and analog samples; x within
    tol relative and 0.1 um, for the long files' shifted x: the source's float32 reading plus the shift, rounded
    again; an int16 step is 76 um), or None."""
    import numpy as np
    (wl, wr, wf), (gl, gr, gf) = want, got
    if wl != gl or wr != gr:
        return "labels or rate differ: %r %s vs %r %s" % (gl[:3], gr, wl[:3], wr)
    if len(wf) != len(gf):
        return "%d frames, expected %d" % (len(gf), len(wf))
    for i, ((wp, _), (gp, _)) in enumerate(zip(wf, gf)):
        if wp.shape != gp.shape:
            return "frame %d: %d points, expected %d" % (i, len(gp), len(wp))
    if not wf:
        return None
    # All frames at once (the same shapes): a frame-by-frame comparison took most of the long files' time.
    wp, gp = np.stack([p for p, _ in wf]), np.stack([p for p, _ in gf])
    x_ok = np.isclose(wp[:, :, 0], gp[:, :, 0], rtol=tol, atol=1e-4 if tol else 0.0, equal_nan=True).all(axis=1)
    rest_ok = ((wp[:, :, 1:] == gp[:, :, 1:]) | (np.isnan(wp[:, :, 1:]) & np.isnan(gp[:, :, 1:]))).all(axis=(1, 2))
    ok = x_ok & rest_ok
    for i, ((_, wa), (_, ga)) in enumerate(zip(wf, gf)):
        if ok[i] and wa.size and not np.array_equal(wa, ga, equal_nan=True):
            ok[i] = False
    bad = np.flatnonzero(~ok)
    return "frame %d differs" % bad[0] if bad.size else None


def expected_long(ref, is_float, scale):
    """The long variant's frames by the c3d reader's reading of its source: the first two points, x shifted by the
    repetition (float: 1 mm; int16: one step of POINT:SCALE), no analog."""
    import numpy as np
    labels, rate, frames = ref
    out = []
    for i in range(LONG_FRAMES):
        p = frames[i % len(frames)][0][:2].copy()
        k = i // len(frames)
        p[:, 0] = (p[:, 0].astype(float) + k * (1.0 if is_float else abs(scale))).astype(np.float32)
        out.append((p, np.zeros(0)))
    return labels[:2], rate, out


def used_ref(ref, keep):
    labels, rate, frames = ref
    return labels[:keep], rate, [(p[:keep], a) for p, a in frames]


def fixtures(base, flt, ref, suffix, with_long):
    """(name, Intel image, processors, what the c3d reader must read) of the variants of one data format."""
    scale = Image(base).value("POINT", "SCALE", "<f")
    procs = (c3d_fixtures.INTEL, c3d_fixtures.MIPS, c3d_fixtures.DEC)
    for name, sfx, proc in LONG if with_long else ():
        if sfx == suffix:
            yield name, long_file(base, name), (proc,), expected_long(ref, flt, scale), LONG_FRAMES
    for name in LAYOUTS if os.environ.get("C3D_LAYOUTS", "1") == "1" else ():
        intel = layout(base, name)
        im = Image(intel)
        want = used_ref(ref, struct.unpack_from("<H", intel, 2)[0]) if name in ("used", "all") else ref
        yield name, intel, procs, want, len(im.data) // im.frame_bytes


def main(src_path, out_dir, with_long):
    src = c3d_fixtures.with_header_events(open(src_path, "rb").read())
    is_float = Image(src).value("POINT", "SCALE", "<f") < 0
    forms = [("", src, is_float)] + ([("_int16", c3d_fixtures.with_int16_data(src), False)] if is_float else [])
    bad = 0
    tags = {c3d_fixtures.INTEL: "", c3d_fixtures.MIPS: "_mips", c3d_fixtures.DEC: "_dec"}
    for suffix, base, flt in forms:
        base_path = "%s/original%s.c3d" % (out_dir, suffix)
        open(base_path, "wb").write(base)
        ref = reading(base_path)
        for name, intel, procs, want, frames in fixtures(base, flt, ref, suffix, with_long):
            p, a = struct.unpack_from("<HH", intel, 2)
            for proc in procs:
                img = intel if proc == c3d_fixtures.INTEL else encoded(intel, proc, frames, 4 * p + a, flt)
                path = "%s/%s%s%s.c3d" % (out_dir, name, suffix, tags[proc])
                open(path, "wb").write(img)
                # The long files' x: the source's plus the shift, in float32 (a rounding of its own).
                why = differs(want, reading(path), 2.0 ** -22 if name.startswith("long") else 0.0)
                print("%s %s: %d bytes, %d frames of %d points and %d analog words%s" %
                      ("FAIL" if why else "ok", path, len(img), frames, p, a,
                       ": " + why if why else ", the c3d reader reads it as its source"))
                bad += bool(why)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2], "--long" in sys.argv[3:]))
