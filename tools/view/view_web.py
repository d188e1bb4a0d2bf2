"""The web page of mocart-view: rerun's web viewer (the HTML, JS and wasm inside the rerun-sdk wheel), served by a small
HTTP server of our own bound to the address the operator chose, with a Content-Security-Policy that lets the page talk
to this server and to mocart-view's gRPC port only: the viewer's own calls out (its analytics, a version check on
GitHub, the example manifest, web fonts) are refused by the browser, so nothing leaves the cart's network.

The files come from the wheel's own web server (`rerun --serve-web`, on loopback, once) into a cache folder
(`$XDG_CACHE_HOME/mocart-view/rerun-<version>`); rerun's analytics are off for every rerun process mocart-view
starts (`private_rerun_env`: a config folder of its own with `analytics_enabled: false`).
"""
import http.server
import os
import re
import socket
import socketserver
import subprocess
import threading
import time
import urllib.error
import urllib.parse
import urllib.request

ASSETS = ("index.html", "re_viewer.js", "re_viewer_bg.wasm")
TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript", ".wasm": "application/wasm"}


def state_dir():
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "mocart-view")


def private_rerun_env(env=None):
    """An environment for rerun (the SDK in this process, the CLI it starts) whose config says analytics off: rerun
    keeps its analytics switch in $XDG_CONFIG_HOME/rerun/analytics.json and sends nothing when it is false."""
    env = dict(os.environ if env is None else env)
    root = os.path.join(state_dir(), "rerun-home")
    cfg = os.path.join(root, "config", "rerun")
    os.makedirs(cfg, exist_ok=True)
    os.makedirs(os.path.join(root, "data"), exist_ok=True)
    path = os.path.join(cfg, "analytics.json")
    if not os.path.exists(path):
        with open(path + ".tmp", "w", encoding="utf-8") as f:
            f.write('{"analytics_enabled":false,"analytics_id":"mocart-view","metadata":{}}\n')
        os.replace(path + ".tmp", path)
    env["XDG_CONFIG_HOME"] = os.path.join(root, "config")
    env["XDG_DATA_HOME"] = os.path.join(root, "data")
    return env


def rerun_binary():
    """The rerun CLI binary of the wheel itself (rerun_cli/rerun), not the venv's Python wrapper `bin/rerun`: a
    terminated wrapper would leave the binary running."""
    import rerun_cli
    path = os.path.join(os.path.dirname(os.path.abspath(rerun_cli.__file__)), "rerun")
    if not os.access(path, os.X_OK):
        raise RuntimeError(f"{path}: rerun-sdk's viewer binary is missing (scripts/setup.sh installs rerun-sdk)")
    return path


def check_port(host, port):
    """Raises OSError naming host:port when it cannot be listened on (taken, or not this computer's address): rerun's
    gRPC server would only log it from a thread of its own and serve nothing."""
    with socket.socket() as s:
        try:
            s.bind((host, port))
        except OSError as e:
            raise OSError(f"{host}:{port}: {e.strerror or e}") from e


def free_port(host="127.0.0.1"):
    with socket.socket() as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def cached_assets(rerun_cli, version, timeout_s=60.0):
    """The viewer's files: {name: bytes}, from the cache, else fetched once from `rerun --serve-web` on loopback (the
    CLI is stopped by its PID afterwards). Raises RuntimeError when they cannot be had."""
    folder = os.path.join(state_dir(), f"rerun-{version}")
    if all(os.path.isfile(os.path.join(folder, a)) for a in ASSETS):
        return {a: open(os.path.join(folder, a), "rb").read() for a in ASSETS}
    web, grpc = free_port(), free_port()
    proc = subprocess.Popen([rerun_cli, "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(web),
                             "--port", str(grpc)], env=private_rerun_env(), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        out = {}
        deadline = time.monotonic() + timeout_s
        for a in ASSETS:
            url = f"http://127.0.0.1:{web}/" + ("" if a == "index.html" else a)
            while True:
                try:
                    with urllib.request.urlopen(url, timeout=10) as r:
                        out[a] = r.read()
                    break
                except (urllib.error.URLError, ConnectionError, OSError):
                    if proc.poll() is not None or time.monotonic() > deadline:
                        raise RuntimeError(f"rerun's web viewer ({rerun_cli} --serve-web) did not serve {url}")
                    time.sleep(0.2)
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
    if len(out["re_viewer_bg.wasm"]) < 1_000_000 or b"re_viewer" not in out["index.html"]:
        raise RuntimeError("rerun's web viewer files look wrong (no wasm, or not the viewer's page)")
    os.makedirs(folder, exist_ok=True)
    for a, data in out.items():
        with open(os.path.join(folder, a + ".tmp"), "wb") as f:
            f.write(data)
        os.replace(os.path.join(folder, a + ".tmp"), os.path.join(folder, a))
    return out


def csp(host, grpc_port):
    """The page may load its own files and talk to this host's gRPC port, nothing else."""
    grpc = f"http://{host}:{grpc_port}"
    return ("default-src 'self'; script-src 'self' 'unsafe-inline' 'wasm-unsafe-eval'; "
            "style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; font-src 'self' data:; "
            f"connect-src 'self' {grpc}; worker-src 'self' blob:; frame-src 'none'")


def host_of(header, fallback):
    """The host the browser used (the Host header, without its port), or fallback."""
    if not header:
        return fallback
    m = re.match(r"^\[?([^\]]+?)\]?(:\d+)?$", header.strip())
    return m.group(1) if m else fallback


def viewer_url(host, web_port, grpc_port):
    proxy = f"rerun+http://{host}:{grpc_port}/proxy"
    return f"http://{host}:{web_port}/?url={urllib.parse.quote(proxy, safe='')}"


class _Server(socketserver.ThreadingMixIn, http.server.HTTPServer):
    daemon_threads = True
    allow_reuse_address = True


def serve(bind, port, grpc_port, assets):
    """Serves the viewer on bind:port in a thread; returns the server (shutdown() stops it). '/' without ?url= is sent
    to the page with this host's gRPC proxy as its data source."""

    import hashlib
    etags = {n: '"' + hashlib.sha1(d).hexdigest()[:16] + '"' for n, d in assets.items()}

    class Handler(http.server.BaseHTTPRequestHandler):
        def log_message(self, *args):  # no line per request on stderr
            pass

        def do_GET(self):
            path, _, query = self.path.partition("?")
            host = host_of(self.headers.get("Host"), bind)
            if path in ("/", "/index.html") and "url=" not in query:
                self.send_response(302)
                self.send_header("Location", viewer_url(host, port, grpc_port)[len(f"http://{host}:{port}"):])
                self.end_headers()
                return
            name = "index.html" if path in ("/", "/index.html") else path.lstrip("/")
            data = assets.get(name)
            if data is None:
                self.send_error(404)
                return
            tag = etags[name]
            if self.headers.get("If-None-Match") == tag:
                self.send_response(304)
                self.send_header("ETag", tag)
                self.end_headers()
                return
            self.send_response(200)
            self.send_header("Content-Type", TYPES.get(os.path.splitext(name)[1], "application/octet-stream"))
            self.send_header("Content-Length", str(len(data)))
            self.send_header("Content-Security-Policy", csp(host, grpc_port))
            # The page is asked again each time (its CSP names this host); the script and the wasm are cached by the
            # browser, with the compiled wasm (they change only with rerun-sdk's version: the ETag)
            self.send_header("Cache-Control", "no-cache" if name == "index.html" else "public, max-age=86400")
            self.send_header("ETag", tag)
            self.end_headers()
            self.wfile.write(data)

    srv = _Server((bind, port), Handler)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    return srv
