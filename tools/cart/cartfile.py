"""The cart file (docs/cart.md): a whole cart's computers and the processes each runs, read and checked.

Pure: no network, no processes. A bad file raises CartFileError naming the file, the key and what was expected,
before anything is started.
"""
import hashlib
import os
import re

import yaml

# The programs a cart runs and their place in the bring-up order: the recorder first (it must hear everything),
# then the estimator, then the drivers; down in the reverse order (recorder last).
PROGRAM_ORDER = {
    "mocart-record": 10,
    "mocart-estimator": 20,
    "mocart-encoders": 30,
    "mocart-gyro": 30,
    "mocart-mocap": 30,
}
RESTART_POLICIES = ("always", "unexpected", "never")  # mocart-respawn's --restart (docs/cart.md, Restarts)
# Every process runs under mocart-respawn (tools/respawn), which starts it again the moment it exits; supervisord
# runs the respawner. The respawner's exit status when it holds a crash loop back (policy.hpp's kExitHeldBack):
# an expected exit code for supervisord, so that it does not start it again.
RESPAWN = "mocart-respawn"
EXIT_HELD_BACK = 125
CRASH_LOOP_EXITS, CRASH_LOOP_WINDOW_S = 5, 10  # the defaults: 5 exits within 10 s are a crash loop
NAME_RE = re.compile(r"^[a-z][a-z0-9_]*$")  # a process name becomes STATUS_<NAME> and a supervisor program name


class CartFileError(ValueError):
    """A cart file that cannot be used: file, key, what was expected."""

    def __init__(self, path, key, expected, got=None):
        msg = f"{path}: {key}: expected {expected}"
        if got is not None:
            msg += f", got {got!r}"
        super().__init__(msg)
        self.path, self.key = path, key


class Process:
    def __init__(self, host, name, program, args, restart, order, env, config, finite, start_s, stop_timeout_s,
                 crash_loop_exits=CRASH_LOOP_EXITS, crash_loop_window_s=CRASH_LOOP_WINDOW_S):
        self.host, self.name, self.program, self.args = host, name, program, args
        self.restart, self.order, self.env, self.config = restart, order, env, config
        self.finite, self.start_s, self.stop_timeout_s = finite, start_s, stop_timeout_s
        self.crash_loop_exits, self.crash_loop_window_s = crash_loop_exits, crash_loop_window_s

    @property
    def status_channel(self):
        return "STATUS_" + self.name.upper()


class Host:
    def __init__(self, name, address, port, processes):
        self.name, self.address, self.port, self.processes = name, address, port, processes

    @property
    def url(self):
        return f"http://{self.address}:{self.port}/RPC2"


class Cart:
    """Everything the cart file says, paths made absolute (relative paths are relative to the file's folder)."""

    def __init__(self):
        self.path = ""
        self.name = ""
        self.lcm_url = ""
        self.bin_dir = ""
        self.config = ""
        self.state_dir = ""
        self.log_dir = ""
        self.recordings = ""
        self.workdir = ""
        self.clock_warn_us = 2000
        self.username = ""
        self.password = ""
        self.hosts = []

    def host(self, name):
        for h in self.hosts:
            if h.name == name:
                return h
        raise CartFileError(self.path, "hosts", f"a host named '{name}' (hosts: {', '.join(h.name for h in self.hosts)})")

    def processes(self):
        """Every process of the cart in bring-up order (order, then file order)."""
        allp = [p for h in self.hosts for p in h.processes]
        return sorted(allp, key=lambda p: p.order)

    def host_state_dir(self, host):
        return os.path.join(self.state_dir, host.name)

    def host_log_dir(self, host):
        return os.path.join(self.log_dir, host.name)


def _expect(path, key, value, types, what):
    if not isinstance(value, types) or isinstance(value, bool) and bool not in (types if isinstance(types, tuple) else (types,)):
        raise CartFileError(path, key, what, value)
    return value


def _keys(path, prefix, d, allowed):
    for k in d:
        if k not in allowed:
            raise CartFileError(path, f"{prefix}{k}", f"one of {', '.join(sorted(allowed))} (unknown key)")


def _abs(base, p):
    p = os.path.expanduser(p)
    return p if os.path.isabs(p) else os.path.normpath(os.path.join(base, p))


def load(path, repo_root):
    """Reads and checks a cart file. repo_root: where build/bin is (the default bin_dir)."""
    try:
        with open(path) as f:
            text = f.read()
    except OSError as e:
        raise CartFileError(path, "(file)", "a readable cart file", str(e)) from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise CartFileError(path, "(file)", "YAML", str(e).replace("\n", " ")) from None
    return parse(doc, path, repo_root)


def parse(doc, path, repo_root):
    base = os.path.dirname(os.path.abspath(path))
    if not isinstance(doc, dict):
        raise CartFileError(path, "(top level)", "a mapping with keys cart and hosts", type(doc).__name__)
    _keys(path, "", doc, {"cart", "hosts"})
    c = _expect(path, "cart", doc.get("cart"), dict, "a mapping")
    _keys(path, "cart.", c, {"name", "lcm_url", "bin_dir", "config", "state_dir", "log_dir", "recordings", "workdir",
                             "clock_warn_us", "supervisor"})
    cart = Cart()
    cart.path = os.path.abspath(path)
    cart.name = _expect(path, "cart.name", c.get("name"), str, "the cart's name (text)")
    if not NAME_RE.match(cart.name.replace("-", "_")):
        raise CartFileError(path, "cart.name", "letters, digits, - and _ starting with a letter", cart.name)
    cart.lcm_url = _expect(path, "cart.lcm_url", c.get("lcm_url", "udpm://239.255.76.67:7667?ttl=1"), str,
                           "an LCM URL")
    if not re.match(r"^(udpm|memq|file|tcpq)://", cart.lcm_url):
        raise CartFileError(path, "cart.lcm_url", "an LCM URL (udpm://group:port?ttl=N)", cart.lcm_url)
    cart.bin_dir = _abs(base, _expect(path, "cart.bin_dir", c.get("bin_dir", os.path.join(repo_root, "build", "bin")),
                                      str, "a folder"))
    cfg = c.get("config")
    cart.config = _abs(base, _expect(path, "cart.config", cfg, str, "a session config file")) if cfg else ""
    if cart.config and not os.path.isfile(cart.config):
        raise CartFileError(path, "cart.config", "an existing session config file", cart.config)
    cart.state_dir = _abs(base, _expect(path, "cart.state_dir", c.get("state_dir", "/var/lib/mocart/state"), str,
                                        "a folder"))
    cart.log_dir = _abs(base, _expect(path, "cart.log_dir", c.get("log_dir", "/var/log/mocart"), str, "a folder"))
    cart.recordings = _abs(base, _expect(path, "cart.recordings", c.get("recordings", "/var/lib/mocart/sessions"),
                                         str, "a folder"))
    cart.workdir = _abs(base, _expect(path, "cart.workdir", c.get("workdir", base), str, "a folder"))
    w = _expect(path, "cart.clock_warn_us", c.get("clock_warn_us", 2000), int, "an integer number of us (> 0)")
    if w <= 0:
        raise CartFileError(path, "cart.clock_warn_us", "an integer number of us (> 0)", w)
    cart.clock_warn_us = w
    s = _expect(path, "cart.supervisor", c.get("supervisor"), dict,
                "a mapping with port, username and password or password_file")
    _keys(path, "cart.supervisor.", s, {"port", "username", "password", "password_file"})
    port = _expect(path, "cart.supervisor.port", s.get("port", 9001), int, "a TCP port (1024..65535)")
    if not 1024 <= port <= 65535:
        raise CartFileError(path, "cart.supervisor.port", "a TCP port (1024..65535)", port)
    cart.username = _expect(path, "cart.supervisor.username", s.get("username"), str, "a user name (text)")
    if ("password" in s) == ("password_file" in s):
        raise CartFileError(path, "cart.supervisor", "exactly one of password and password_file")
    if "password" in s:
        cart.password = str(_expect(path, "cart.supervisor.password", s["password"], (str, int), "a password"))
    else:
        pf = _abs(base, _expect(path, "cart.supervisor.password_file", s["password_file"], str, "a file"))
        try:
            with open(pf) as f:
                cart.password = f.read().strip()
        except OSError as e:
            raise CartFileError(path, "cart.supervisor.password_file", "a readable file", str(e)) from None
    if len(cart.password) < 8:
        raise CartFileError(path, "cart.supervisor.password", "at least 8 characters")

    hosts = _expect(path, "hosts", doc.get("hosts"), list, "a list of hosts")
    if not hosts:
        raise CartFileError(path, "hosts", "at least one host")
    seen_names, seen_proc, seen_addr = set(), set(), set()
    for i, h in enumerate(hosts):
        k = f"hosts[{i}]"
        _expect(path, k, h, dict, "a mapping with name, address and processes")
        _keys(path, k + ".", h, {"name", "address", "port", "processes"})
        name = _expect(path, k + ".name", h.get("name"), str, "the host's name")
        if not NAME_RE.match(name.replace("-", "_")) or name in seen_names:
            raise CartFileError(path, k + ".name", "a unique name (letters, digits, -, _)", name)
        seen_names.add(name)
        addr = _expect(path, k + ".address", h.get("address"), str, "the address its supervisor listens on")
        hport = _expect(path, k + ".port", h.get("port", port), int, "a TCP port")
        if (addr, hport) in seen_addr:
            raise CartFileError(path, k + ".address", "a different address:port for every host", f"{addr}:{hport}")
        seen_addr.add((addr, hport))
        procs = []
        for j, p in enumerate(_expect(path, k + ".processes", h.get("processes", []), list, "a list of processes")):
            pk = f"{k}.processes[{j}]"
            _expect(path, pk, p, dict, "a mapping with name and program")
            _keys(path, pk + ".", p, {"name", "program", "args", "restart", "order", "env", "config", "finite",
                                      "start_s", "stop_timeout_s", "crash_loop_exits", "crash_loop_window_s"})
            pname = _expect(path, pk + ".name", p.get("name"), str, "a process name")
            if not NAME_RE.match(pname):
                raise CartFileError(path, pk + ".name", "lower-case letters, digits and _, starting with a letter",
                                    pname)
            if pname in seen_proc:
                raise CartFileError(path, pk + ".name", "a name unique over the whole cart (it names STATUS_<NAME>)",
                                    pname)
            seen_proc.add(pname)
            prog = _expect(path, pk + ".program", p.get("program"), str, "a program")
            if prog not in PROGRAM_ORDER and not os.path.isabs(prog):
                raise CartFileError(path, pk + ".program",
                                    f"one of {', '.join(PROGRAM_ORDER)} or an absolute path", prog)
            args = p.get("args", [])
            if not isinstance(args, list) or not all(isinstance(a, (str, int, float)) for a in args):
                raise CartFileError(path, pk + ".args", "a list of arguments", args)
            restart = p.get("restart", "unexpected")
            if restart not in RESTART_POLICIES:
                raise CartFileError(path, pk + ".restart", " or ".join(RESTART_POLICIES), restart)
            order = _expect(path, pk + ".order", p.get("order", PROGRAM_ORDER.get(prog, 40)), int, "an integer")
            env = _expect(path, pk + ".env", p.get("env", {}), dict, "a mapping of environment variables")
            for ek, ev in env.items():
                if not re.match(r"^[A-Z_][A-Z0-9_]*$", str(ek)) or not isinstance(ev, (str, int, float)):
                    raise CartFileError(path, f"{pk}.env.{ek}", "NAME: value", ev)
            pcfg = p.get("config")
            pcfg = _abs(base, _expect(path, pk + ".config", pcfg, str, "a session config file")) if pcfg else cart.config
            if pcfg and not os.path.isfile(pcfg):
                raise CartFileError(path, pk + ".config", "an existing session config file", pcfg)
            finite = _expect(path, pk + ".finite", p.get("finite", False), bool, "true or false")
            start_s = _expect(path, pk + ".start_s", p.get("start_s", 1), int, "whole seconds (0..60)")
            stop_s = _expect(path, pk + ".stop_timeout_s", p.get("stop_timeout_s", 10), int, "whole seconds (1..600)")
            if not 0 <= start_s <= 60:
                raise CartFileError(path, pk + ".start_s", "whole seconds (0..60)", start_s)
            if not 1 <= stop_s <= 600:
                raise CartFileError(path, pk + ".stop_timeout_s", "whole seconds (1..600)", stop_s)
            loop_n, loop_s = _crash_loop(path, pk, p)
            procs.append(Process(name, pname, prog, [str(a) for a in args], restart, order,
                                 {str(a): str(b) for a, b in env.items()}, pcfg, finite, start_s, stop_s,
                                 loop_n, loop_s))
        cart.hosts.append(Host(name, addr, hport, procs))
    if not any(p.program == "mocart-record" for p in cart.processes()):
        raise CartFileError(path, "hosts[].processes", "a mocart-record process (the cart records every session)")
    return cart


def _crash_loop(path, pk, p):
    """A process's crash loop: crash_loop_exits exits within crash_loop_window_s seconds hold it back."""
    n = _expect(path, pk + ".crash_loop_exits", p.get("crash_loop_exits", CRASH_LOOP_EXITS), int,
                "a number of exits (1..1000)")
    if not 1 <= n <= 1000:
        raise CartFileError(path, pk + ".crash_loop_exits", "a number of exits (1..1000)", n)
    w = _expect(path, pk + ".crash_loop_window_s", p.get("crash_loop_window_s", CRASH_LOOP_WINDOW_S), (int, float),
                "seconds (0.1..3600)")
    if not 0.1 <= w <= 3600:
        raise CartFileError(path, pk + ".crash_loop_window_s", "seconds (0.1..3600)", w)
    return n, w


def held_back_text(p):
    """What the status table and mocart-cart's errors say of a process its respawner held back (the same words as
    the respawner's own record, tools/respawn's heldBackText)."""
    return f"held back: crash loop ({p.crash_loop_exits} exits in {p.crash_loop_window_s:g} s)"


def supervisor_state(p, info):
    """A process's state for the status table, from supervisord's getProcessInfo: its state name, or the hold-back
    (the respawner exited with EXIT_HELD_BACK)."""
    st = info.get("statename", "?")
    if st == "EXITED" and info.get("exitstatus") == EXIT_HELD_BACK:
        return held_back_text(p)
    return st


def command(cart, p):
    """The command line supervisord runs for a process: program, --config, --lcm-url, its args; the recorder records
    into cart.recordings, one folder per session (--session bus); the estimator checkpoints into the state folder
    (MOCART_STATE_DIR, by default)."""
    exe = p.program if os.path.isabs(p.program) else os.path.join(cart.bin_dir, p.program)
    cmd = [exe]
    if p.program == "mocart-record":
        cmd += [cart.recordings, "--session", "bus"]
    if p.config:
        cmd += ["--config", p.config]
    if p.program in PROGRAM_ORDER:
        cmd += ["--lcm-url", cart.lcm_url]
    return cmd + p.args


def respawn_command(cart, p):
    """What supervisord runs for a process: mocart-respawn (from cart.bin_dir) with the process's restart policy and
    crash loop, then the process's command (docs/cart.md, Restarts)."""
    return [os.path.join(cart.bin_dir, RESPAWN), "--restart", p.restart, "--crash-loop-exits", str(p.crash_loop_exits),
            "--crash-loop-window-s", f"{p.crash_loop_window_s:g}", "--"] + command(cart, p)


def _quote(a):
    # supervisord splits command= with shlex and expands %(...)s: quote and escape % for it.
    a = a.replace("%", "%%")
    return a if re.match(r"^[A-Za-z0-9_./:=@,+?&%-]+$", a) else "'" + a.replace("'", "'\"'\"'") + "'"


def supervisor_conf(cart, host, tool):
    """The supervisord configuration of one host: its control port on the address the cart file gives, behind the
    cart's credentials; one program per process, started only on request (mocart-cart up), each under mocart-respawn,
    which restarts it at once as its policy says; a program that clears the host's state folder before a session.

    supervisord sees only the respawner: it is RUNNING from its spawn (startsecs=0: `start_s` is mocart-cart up's to
    wait for), its exit 0 or EXIT_HELD_BACK is expected (not started again; restart `never`: nothing is), any other
    exit (the respawner itself died) is started again. A stop is SIGINT to the respawner alone, which passes it to
    the process and waits for it (so the process is not signalled twice); after stop_timeout_s supervisord kills
    the whole process group, the process with its respawner."""
    state = cart.host_state_dir(host)
    logs = cart.host_log_dir(host)
    sha = hashlib.sha1(cart.password.encode()).hexdigest()
    lines = [
        f"; generated by mocart-cart from {cart.path} for host {host.name}: do not edit, regenerate",
        "[inet_http_server]",
        f"port={host.address}:{host.port}",
        f"username={cart.username}",
        f"password={{SHA}}{sha}",
        "",
        "[supervisord]",
        f"logfile={logs}/supervisord.log",
        "logfile_maxbytes=10MB",
        f"pidfile={logs}/supervisord.pid",
        f"childlogdir={logs}",
        f"identifier=mocart-{cart.name}-{host.name}",
        "nodaemon=true",
        "",
        "[rpcinterface:supervisor]",
        "supervisor.rpcinterface_factory = supervisor.rpcinterface:make_main_rpcinterface",
        "",
        "[supervisorctl]",
        f"serverurl=http://{host.address}:{host.port}",
        f"username={cart.username}",
        "",
        "[program:mocart-prepare]",
        f"command={_quote(tool)} clear-state {_quote(state)}",
        "autostart=false",
        "autorestart=false",
        "startsecs=0",
        "exitcodes=0",
        "redirect_stderr=true",
        f"stdout_logfile={logs}/mocart-prepare.log",
        "",
    ]
    for p in host.processes:
        env = {"MOCART_PROCESS_NAME": p.name, "MOCART_STATE_DIR": state, "LCM_DEFAULT_URL": cart.lcm_url}
        env.update(p.env)
        env_s = ",".join(f'{k}="{v}"'.replace("%", "%%") for k, v in env.items())
        lines += [
            f"[program:{p.name}]",
            "command=" + " ".join(_quote(a) for a in respawn_command(cart, p)),
            f"directory={cart.workdir}",
            "autostart=false",
            "autorestart=" + ("false" if p.restart == "never" else "unexpected"),
            f"exitcodes=0,{EXIT_HELD_BACK}",
            "startsecs=0",
            "startretries=3",
            "stopsignal=INT",
            f"stopwaitsecs={p.stop_timeout_s}",
            "stopasgroup=false",
            "killasgroup=true",
            "redirect_stderr=true",
            f"stdout_logfile={logs}/{p.name}.log",
            "stdout_logfile_maxbytes=50MB",
            "stdout_logfile_backups=5",
            f"environment={env_s}",
            "",
        ]
    return "\n".join(lines)
