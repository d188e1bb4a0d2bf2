"""mocart-view's checks from outside (tests/integration/view.sh, scripts/run_demo.sh):

  rrd FILE                      the recording read back with rerun's own reader (rerun.chunk.RrdReader): one line per
                                entity path with its rows, the view's last counts table (`count CHANNEL counted drawn
                                undecodable`) and the health log's lines (`health WALL_S LEVEL TEXT`, WALL_S when
                                mocart-view logged it: rerun's log_time)
  shot URL PNG [--wait-s S] [--need NAME] [--first-lag-s L] [--settle] [--profile DIR] [--console FILE]
                                the page in headless Chromium (Debian's, driven by Playwright): waits until the viewer
                                has drawn (each --need colour in the 3D view's part, or a board colour in the board's
                                region; the screenshot that shows them is kept), prints the pixel counts of the
                                colours asked for (--colour NAME=R,G,B, repeatable) over the whole page and over the
                                3D view's part,
                                and every request the page made that was not to this host (there must be none)
        [--then-after FILE --then-png PNG2 [--then-wait-s S] [--then-need NAME] [--then-draw-s D] [--then-min-pixels N]]
        [--board-region X0,Y0,X1,Y1 --board-colour NAME=R,G,B ...]
                                after the first screenshot (`first shot` said at once), wait up to S s for FILE to
                                appear, then until the viewer draws the --then-need colours in the board's region (N
                                pixels of each; at most D s; the page opened again if they have not shown R s after the
                                file, --then-reload-s R) and one more second, and take a second screenshot (`then shown
                                WALL live|after opening again`: when they first showed); the pixels of each
                                --board-colour in the board's region (fractions of the page) of each screenshot
                                (`board first|second NAME PIXELS`). At each screenshot, and twice a second while it
                                waits for FILE, the page's lag behind mocart-view: now minus the newest log_time the
                                viewer has taken in, read from its own state (`lag T S`; `lag after the first shot:
                                N samples, median M s, max X s`; none once the page was opened again)
"""
import argparse
import os
import sys
import time
import urllib.parse


def total(table):
    return sum(int(c[1]) for c in (r.strip().strip("|").split("|") for r in table.splitlines())
               if len(c) == 4 and c[1].strip().isdigit())


def cmd_rrd(a):
    from rerun.chunk import RrdReader
    rows, chunks = {}, {}
    last_counts = None
    health = []
    first = last = None  # the recording's log_time span, wall clock (s)
    for chunk in RrdReader(a.file).stream():
        path = chunk.entity_path
        rows[path] = rows.get(path, 0) + chunk.num_rows
        chunks[path] = chunks.get(path, 0) + 1
        if not path.startswith("/__"):  # not the recording's properties
            batch = chunk.to_record_batch()
            if "log_time" in batch.schema.names:
                ts = [t.timestamp() for t in batch.column("log_time").to_pylist() if t is not None]
                if ts:
                    first = min(ts) if first is None else min(first, min(ts))
                    last = max(ts) if last is None else max(last, max(ts))
        if path in ("/view/counts", "/health/log"):
            batch = chunk.to_record_batch()
            for name in batch.schema.names:
                if name.endswith(":text"):
                    texts = batch.column(name).to_pylist()
                    if path == "/view/counts":  # the last table is the one with the most messages counted
                        for t in texts:
                            t = t[0] if isinstance(t, list) else t
                            if t and (last_counts is None or total(t) >= total(last_counts)):
                                last_counts = t
                    else:
                        levels = None
                        for n2 in batch.schema.names:
                            if n2.endswith(":level"):
                                levels = batch.column(n2).to_pylist()
                        wall = batch.column("log_time").to_pylist() if "log_time" in batch.schema.names else None
                        for k, t in enumerate(texts):
                            lv = levels[k] if levels else None
                            at = wall[k].timestamp() if wall else 0.0  # when it was logged, wall clock (s)
                            health.append((at, (lv[0] if isinstance(lv, list) else lv) or "-",
                                           t[0] if isinstance(t, list) else t))
    for p in sorted(rows):
        print(f"entity {p} {rows[p]} {chunks[p]}")
    if first is not None:
        span = max(last - first, 1e-6)
        n = sum(chunks.values())
        print(f"chunks {n} rows {sum(rows.values())} over {span:.1f} s: {n / span:.1f} chunks/s")
    if last_counts:
        for line in last_counts.splitlines():
            c = [s.strip() for s in line.strip().strip("|").split("|")]
            if len(c) == 4 and c[1].isdigit():
                print(f"count {c[0]} {c[1]} {c[2]} {c[3]}")
    for at, lv, t in sorted(health):
        print(f"health {at:.3f} {lv} {t}")


def varint(b, i):
    """A protobuf varint of b at i: (value, next index)."""
    v = shift = 0
    while True:
        c = b[i]
        v |= (c & 0x7F) << shift
        i += 1
        shift += 7
        if not c & 0x80:
            return v, i


def timeline_range(state, name):
    """(min, max) of a timeline in the viewer's own state (its WebHandle.viewer_state(), the Viewer Control API's
    GetStateResponse, protobuf): the timeline's name, then a message of two varints, field 1 the first and field 2 the
    last time it has data for (nanoseconds; log_time: wall clock since the epoch). None if it has none yet."""
    key = bytes([0x0A, len(name)]) + name.encode()
    at = state.find(key + b"\x10\x03\x1a")
    if at < 0:
        return None
    i = at + len(key) + 3
    n, i = varint(state, i)
    end, lo, hi = i + n, None, None
    while i < end:
        tag, i = varint(state, i)
        v, i = varint(state, i)
        if tag == 0x08:
            lo = v
        elif tag == 0x10:
            hi = v
    return (lo, hi) if hi is not None else None


LAGS = {"samples": [], "first": 0}  # (s after the page was asked for, s behind), each screenshot's or wait's


def note_lag(page, t0):
    lag = page_lag(page)
    if lag is not None:
        LAGS["samples"].append((time.monotonic() - t0, lag))


def page_lag(page):
    """Seconds the page is behind now: now minus the newest log_time the viewer has taken in (wall clock when
    mocart-view logged it); None before it has any."""
    try:
        b = page.evaluate("window._handle ? Array.from(window._handle.viewer_state()) : null")
    except Exception:
        return None
    r = timeline_range(bytes(b), "log_time") if b else None
    return time.time() - r[1] / 1e9 if r else None


def parse_colour(s):
    name, _, rgb = s.partition("=")
    r, g, b = (int(v) for v in rgb.split(","))
    return name, (r, g, b)


def count_colours(png, colours, tol, region=None):
    """Pixels within `tol` (each channel) of each colour, in region (x0, y0, x1, y1) or the whole image."""
    from PIL import Image
    import numpy as np
    img = np.asarray(Image.open(png).convert("RGB")).astype(int)
    if region:
        x0, y0, x1, y1 = region
        img = img[y0:y1, x0:x1]
    out = {}
    for name, (r, g, b) in colours:
        d = np.abs(img - np.array([r, g, b])).max(axis=2)
        out[name] = int((d <= tol).sum())
    distinct = len({tuple(p) for p in img.reshape(-1, 3)[::7]})
    return out, distinct


def parse_region(s, w, h):
    x0, y0, x1, y1 = (float(v) for v in s.split(","))
    return int(x0 * w), int(y0 * h), int(x1 * w), int(y1 * h)


def board_pixels(png, a):
    if not a.board_colour:
        return {}
    return count_colours(png, [parse_colour(c) for c in a.board_colour], a.tol,
                         region=parse_region(a.board_region, a.width, a.height) if a.board_region else None)[0]


def second_shot(a, page, t0):
    """Once the file --then-after is there: the screenshot when the board shows the --then-need colours (or D s
    later), one second after."""
    deadline = time.monotonic() + a.then_wait_s
    while not os.path.exists(a.then_after):
        if time.monotonic() > deadline:
            print(f"then: no {a.then_after} after {a.then_wait_s:.0f} s", flush=True)
            return None
        note_lag(page, t0)
        time.sleep(0.5)
    seen = time.monotonic()
    deadline = seen + a.then_draw_s
    reloaded = None
    shown = None
    while a.then_need:
        if reloaded is None and shown is None and a.then_reload_s is not None and \
                time.monotonic() > seen + a.then_reload_s:
            # A viewer short of CPU takes the live stream in behind the bus; opened again, it is sent the newest first.
            page.reload(wait_until="load", timeout=max(5000, (deadline - time.monotonic()) * 1000))
            reloaded = time.monotonic() - seen
        try:
            page.screenshot(path=a.then_png, timeout=max(5000, (deadline - time.monotonic()) * 1000))
        except Exception:  # too busy to draw a frame: try again until the time is up
            if time.monotonic() > deadline:
                break
            continue
        found = board_pixels(a.then_png, a)
        if reloaded is None:
            note_lag(page, t0)
        if a.verbose:
            print(f"  then {time.monotonic() - seen:.1f} s: {found}", file=sys.stderr, flush=True)
        if shown is None and all(found[n] >= a.min_pixels for n in a.then_need):
            # Wall clock once the screenshot that shows them is back: the test takes from it when mocart-view logged
            # the change (the recording's log_time), the page's lag behind the bus (an upper bound: the frame is older)
            shown = time.time()
            print(f"then shown {shown:.3f} {'after opening again' if reloaded is not None else 'live'}", flush=True)
        if all(found[n] >= a.then_min_pixels for n in a.then_need):
            break
        if time.monotonic() > deadline:
            break
        time.sleep(0.5)
    time.sleep(1.0)
    page.screenshot(path=a.then_png, timeout=60000)
    print(f"second shot {time.monotonic() - seen:.1f} s after {os.path.basename(a.then_after)}"
          + (f" (the page opened again {reloaded:.1f} s after it)" if reloaded is not None else " (the page as it was)")
          + f", {time.monotonic() - t0:.1f} s after the page was first asked for", flush=True)
    return board_pixels(a.then_png, a)


def cmd_shot(a):
    from playwright.sync_api import sync_playwright
    host = urllib.parse.urlparse(a.url).hostname
    outside, blocked = [], []
    with sync_playwright() as p:
        args = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--no-first-run", "--disable-quic", "--disable-dev-shm-usage"]
        # A profile kept between runs (--profile DIR) keeps the compiled 43 MB wasm and the software renderer's
        # compiled shaders: on a loaded machine those cost more CPU than the rest of the page.
        if a.profile:
            os.makedirs(a.profile, exist_ok=True)
            ctx = p.chromium.launch_persistent_context(a.profile, executable_path=a.chromium, headless=True,
                                                       args=args, viewport={"width": a.width, "height": a.height})
            page = ctx.pages[0] if ctx.pages else ctx.new_page()
            browser = ctx
        else:
            browser = p.chromium.launch(executable_path=a.chromium, headless=True, args=args)
            page = browser.new_page(viewport={"width": a.width, "height": a.height})

        def on_response(resp):  # a request that was answered: it left the browser
            h = urllib.parse.urlparse(resp.url).hostname
            if h and h != host:
                outside.append(resp.url)

        def on_failed(req):
            h = urllib.parse.urlparse(req.url).hostname
            if h and h != host:
                blocked.append(f"{req.url} ({req.failure})")
        page.on("response", on_response)
        page.on("requestfailed", on_failed)
        if a.console:  # the page's console (the viewer's own warnings), for a look
            con = open(a.console, "w", encoding="utf-8")
            page.on("console", lambda m: (con.write(f"{time.monotonic() - t0:.1f} {m.type} {m.text[:500]}\n"),
                                          con.flush()))
        t0 = time.monotonic()
        page.goto(a.url, wait_until="load", timeout=a.wait_s * 1000)
        loaded = time.monotonic() - t0
        # The viewer is a canvas: wait until what it draws stops being the loading screen, i.e. until the colours
        # asked for show where the test looks for them (a method's or the markers' colour in the 3D view, a board
        # colour in the board's region), or the time is up. The counts printed are that screenshot's: a later one may
        # draw the moving markers over fewer pixels (labels over them, the walk further off).
        colours = [parse_colour(c) for c in a.colour or []]
        w, h = a.width, a.height
        scene_region = (0, 40, int(w * 0.6), int(h * 0.7))
        deadline = t0 + a.wait_s
        previous = None
        while True:
            try:
                page.screenshot(path=a.png, timeout=max(5000, (deadline - time.monotonic()) * 1000))
            except Exception:  # Playwright's TimeoutError: the page too busy to draw a frame by the deadline
                if time.monotonic() > deadline:
                    page.screenshot(path=a.png, timeout=60000)  # the page as it is, for the counts
                    break
                continue
            scene = count_colours(a.png, colours, a.tol, region=scene_region)[0]
            where = {**scene, **board_pixels(a.png, a)}
            lag = page_lag(page)
            if lag is not None:
                LAGS["samples"].append((time.monotonic() - t0, lag))
            ready = all(where[n] >= a.min_pixels for n in a.need or [])
            if a.first_lag_s is not None:  # and the page caught up with the stream (loading the viewer, it fell behind)
                ready = ready and lag is not None and lag <= a.first_lag_s
            if a.verbose:
                print(f"  {time.monotonic() - t0:.1f} s: {where}", file=sys.stderr, flush=True)
            if ready and a.settle:
                # A recording still streaming in: wait until two screenshots in a row draw the same (every colour's
                # pixels within 3 %), i.e. the viewer has taken in all of it.
                same = previous is not None and all(abs(where[n] - previous[n]) <= max(10, 0.03 * previous[n])
                                                    for n in where)
                previous = where
                ready = same
            if ready or time.monotonic() > deadline:
                break
            time.sleep(1.0)
        found, distinct = count_colours(a.png, colours, a.tol)
        scene, sdistinct = count_colours(a.png, colours, a.tol, region=scene_region)
        print(f"loaded {loaded:.1f} s, shot after {time.monotonic() - t0:.1f} s, "
              f"the page {LAGS['samples'][-1][1] if LAGS['samples'] else float('nan'):.2f} s behind")
        print(f"distinct colours: page {distinct} scene {sdistinct}")
        for name, _ in colours:
            print(f"pixels {name} page {found[name]} scene {scene[name]}")
        for name, n in board_pixels(a.png, a).items():
            print(f"board first {name} {n}")
        note_lag(page, t0)
        LAGS["first"] = len(LAGS["samples"])
        print("first shot", flush=True)  # the test waits for this line to go on (--then-after)
        second = second_shot(a, page, t0) if a.then_after else None
        browser.close()
    for name, n in (second or {}).items():
        print(f"board second {name} {n}")
    for k, (t, lag) in enumerate(LAGS["samples"]):
        print(f"lag {t:.1f} {lag:.2f}")  # s after the page was asked for, s behind
    after = [lag for _, lag in LAGS["samples"][LAGS["first"]:]]
    if after:
        after.sort()
        print(f"lag after the first shot: {len(after)} samples, median {after[len(after) // 2]:.2f} s, "
              f"max {after[-1]:.2f} s")
    for u in outside:
        print(f"outside {u}")
    for u in blocked:
        print(f"blocked {u}")


def main():
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("rrd")
    r.add_argument("file")
    s = sub.add_parser("shot")
    s.add_argument("url")
    s.add_argument("png")
    s.add_argument("--wait-s", type=float, default=40.0)
    s.add_argument("--colour", action="append")
    s.add_argument("--need", action="append", help="colour names that must show before the shot (else: time up)")
    s.add_argument("--min-pixels", type=int, default=20)
    s.add_argument("--tol", type=int, default=12)
    s.add_argument("--width", type=int, default=1400)
    s.add_argument("--height", type=int, default=900)
    s.add_argument("--verbose", action="store_true")
    s.add_argument("--settle", action="store_true", help="once ready, wait until the picture stops changing")
    s.add_argument("--profile", help="a Chromium profile folder kept between runs (its caches)")
    s.add_argument("--console", help="write the page's console messages to this file")
    s.add_argument("--first-lag-s", type=float, help="the first shot also waits until the page is at most this far "
                                                     "behind mocart-view (its lag, below)")
    s.add_argument("--chromium", default=os.environ.get("MOCART_CHROMIUM", "/usr/bin/chromium"))
    s.add_argument("--then-after", help="after the first screenshot, wait for this file, then take a second one")
    s.add_argument("--then-png", help="the second screenshot")
    s.add_argument("--then-wait-s", type=float, default=60.0, help="how long to wait for --then-after")
    s.add_argument("--then-need", action="append", help="board colours that must show before the second shot")
    s.add_argument("--then-draw-s", type=float, default=10.0, help="how long to wait for --then-need")
    s.add_argument("--then-min-pixels", type=int, default=20, help="the --then-need colours' pixels for the second "
                                                                   "shot (`then shown` is said at --min-pixels)")
    s.add_argument("--then-reload-s", type=float, help="open the page again if --then-need has not shown this long "
                                                       "after --then-after")
    s.add_argument("--board-colour", action="append", help="NAME=R,G,B counted in the board's region of both shots")
    s.add_argument("--board-region", help="X0,Y0,X1,Y1: the board's part of the page, fractions of its size")
    a = ap.parse_args()
    if a.cmd == "shot" and a.then_after and not a.then_png:
        ap.error("--then-after needs --then-png")
    return cmd_rrd(a) if a.cmd == "rrd" else cmd_shot(a)


if __name__ == "__main__":
    sys.exit(main())
