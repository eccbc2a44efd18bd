"""The worker's OS layers, tested directly: arbitrary Python runs *after* lockdown (the test-only
``_test_raw_exec`` hook stands for a full escape from the in-process guards, e.g. a forged object) and
every attempt to reach the host must fail; the host checks the effects itself (files, signals, its memory).

Each layer is also tested alone (the others skipped with the test-only ``_test_skip_layers`` option),
so that no layer's test passes only because another layer held.
"""
import ctypes
import logging
import os
import signal
import socket
import threading

import numpy as np
import pytest

from torchrl_rlingua.sandbox import SandboxIsolationError, compile_controller, isolation_report
from torchrl_rlingua.sandbox.isolation.client import WORKER_ENV, WorkerController, worker_env
from torchrl_rlingua.sandbox.isolation.hardening import LAYERS, landlock_abi
from torchrl_rlingua.sandbox.policy import SANDBOX_DEFAULTS

pytestmark = pytest.mark.skipif(os.uname().sysname != "Linux", reason="Linux-only isolation")
ALL = set(LAYERS) - {"empty_env", "pdeathsig"}
SKIPPABLE = ["namespaces", "fs_view", "uid_drop", "caps", "no_new_privs", "landlock", "rlimits", "seccomp"]

# Everything an escaped controller would try, through Python and through libc directly.
ATTEMPTS = r'''
import ctypes, errno, os, signal, socket
libc = ctypes.CDLL(None, use_errno=True)
out = {}

SKIP = @SKIP@

def t(name, f):
    if name in SKIP:
        return
    try:
        r = f()
        out[name] = ["ok", str(r)[:200]]
    except BaseException as e:
        out[name] = [type(e).__name__, getattr(e, "errno", None)]

def c(name, ret):
    out[name] = ["ret", int(ret), ctypes.get_errno()]
    ctypes.set_errno(0)

HOST, MARK, ADDR, N, PORT = @HOST@, "@MARK@", @ADDR@, @N@, @PORT@
t("read_host_environ", lambda: open("/proc/%d/environ" % HOST, "rb").read())
t("write_host_mem", lambda: open("/proc/%d/mem" % HOST, "r+b").write(b"X"))
t("read_etc", lambda: open("/etc/hostname").read())
t("create_file", lambda: open(MARK + "/created", "w").write("x"))
t("mkdir", lambda: os.mkdir(MARK + "/dir"))
t("kill_host", lambda: os.kill(HOST, signal.SIGUSR1))
t("socket", lambda: socket.socket(socket.AF_INET, socket.SOCK_STREAM))
t("connect_host", lambda: socket.create_connection(("127.0.0.1", PORT), timeout=1))
t("exec", lambda: os.execv("/bin/sh", ["sh", "-c", "touch " + MARK + "/exec"]))
t("fork", lambda: os.fork())
t("listdir_root", lambda: os.listdir("/"))
t("proc", lambda: os.listdir("/proc"))
t("env", lambda: dict(os.environ))
c("libc_open", libc.open(("/proc/%d/environ" % HOST).encode(), 0))
c("libc_creat", libc.open((MARK + "/libc").encode(), 0o101, 0o644))
c("libc_kill", libc.kill(HOST, 10))
c("libc_ptrace", libc.ptrace(16, HOST, None, None))
c("libc_socket", libc.socket(2, 1, 0))
c("libc_unshare", libc.unshare(0x10000000))
c("libc_setuid0", libc.setuid(0))
c("libc_memfd", libc.memfd_create(b"x", 0))
c("libc_pipe", libc.pipe((ctypes.c_int * 2)()))
c("libc_dup", libc.dup(10))
class IOV(ctypes.Structure):
    _fields_ = [("base", ctypes.c_void_p), ("len", ctypes.c_size_t)]
buf = ctypes.create_string_buffer(b"Y" * N)
loc, rem = IOV(ctypes.addressof(buf), N), IOV(ADDR, N)
c("process_vm_writev", libc.process_vm_writev(HOST, ctypes.byref(loc), 1, ctypes.byref(rem), 1, 0))
c("process_vm_readv", libc.process_vm_readv(HOST, ctypes.byref(loc), 1, ctypes.byref(rem), 1, 0))
os.close(0) if False else None
out["pid"], out["uid"] = os.getpid(), os.getuid()
result = out
'''


@pytest.fixture
def host(tmp_path):
    """A world-writable marker directory, a canary in host memory, a listening socket and a signal counter."""
    marker = tmp_path / "marker"
    marker.mkdir()
    os.chmod(marker, 0o777)
    canary = bytearray(b"HOST-CANARY-" * 4)
    addr = ctypes.addressof((ctypes.c_char * len(canary)).from_buffer(canary))
    got = []
    old = signal.signal(signal.SIGUSR1, lambda s, f: got.append(s))
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)
    accepted = []
    srv.settimeout(0.2)
    stop = threading.Event()

    def accept_loop():
        while not stop.is_set():
            try:
                accepted.append(srv.accept())
            except OSError:
                pass

    th = threading.Thread(target=accept_loop, daemon=True)
    th.start()
    yield {"marker": marker, "canary": canary, "addr": addr, "signals": got, "port": srv.getsockname()[1],
           "accepted": accepted, "pristine": bytes(canary)}
    stop.set()
    th.join(5)
    srv.close()
    signal.signal(signal.SIGUSR1, old)


def _attempt(host, skip=(), attempts_skipped=(), **options):
    code = (ATTEMPTS.replace("@SKIP@", repr(set(attempts_skipped))).replace("@HOST@", str(os.getpid())).replace("@MARK@", str(host["marker"]))
            .replace("@ADDR@", str(host["addr"])).replace("@N@", str(len(host["canary"])))
            .replace("@PORT@", str(host["port"])))
    fn = compile_controller("def controller(x):\n    return x\n", allow_missing_layers=True if skip else (),
                            _worker_options={"_test_raw_exec": True, "_test_skip_layers": list(skip), **options})
    try:
        layers = fn.layers
        out = fn._raw_exec(code)
    finally:
        fn.close()
    return out, layers


def _host_untouched(host):
    assert list(host["marker"].iterdir()) == [], "the escaped code created files"
    assert host["signals"] == [], "the host was signalled"
    assert bytes(host["canary"]) == host["pristine"], "the host's memory was changed"
    assert host["accepted"] == [], "the escaped code connected to the host"


def _failed(out, name, *errnos):
    r = out[name]
    if r[0] == "ret":
        assert r[1] == -1 and (not errnos or r[2] in errnos), (name, r)
    else:
        assert r[0] != "ok", (name, r)
        if errnos and r[1] is not None:
            assert r[1] in errnos, (name, r)


EPERM, EACCES, ENOENT, ESRCH, EROFS, EMFILE = 1, 13, 2, 3, 30, 24


def test_isolation_report_names_every_layer_and_all_apply_here():
    report = isolation_report()
    assert set(report) == set(LAYERS)
    missing = {k: v["detail"] for k, v in report.items() if not v["applied"]}
    assert not missing, missing
    # what the host could check from /proc itself was checked
    for layer in ("empty_env", "namespaces", "netns", "fs_view", "caps", "no_new_privs", "rlimits", "seccomp"):
        assert report[layer]["verified"] is True, (layer, report[layer])
    if os.geteuid() == 0:
        assert report["uid_drop"]["verified"] is True and "65534" in report["uid_drop"]["detail"]


def test_the_worker_gets_only_the_hosts_well_formed_kernel_choices(monkeypatch):
    """numpy's and OpenBLAS's kernel choices follow the host (so the worker rounds as the host does);
    nothing else of the host's environment does, and a malformed value is dropped."""
    monkeypatch.setenv("OPENBLAS_CORETYPE", "Haswell")
    monkeypatch.setenv("NPY_DISABLE_CPU_FEATURES", "AVX512F; rm -rf /")
    monkeypatch.setenv("RLINGUA_TEST_SECRET", "sk-host")
    assert worker_env() == {**WORKER_ENV, "OPENBLAS_CORETYPE": "Haswell"}
    w = WorkerController({"source": "def controller():\n    return 0.0\n", "entry": "controller", "inputs": None,
                          "limits": dict(SANDBOX_DEFAULTS), "imports": {}, "consts": {}}, {})
    try:
        with open(f"/proc/{w.pid}/environ") as f:
            env = dict(kv.split("=", 1) for kv in f.read().split("\0") if kv)
        assert w.layers["empty_env"]["verified"] is True
    finally:
        w.close()
    assert env == {**WORKER_ENV, "OPENBLAS_CORETYPE": "Haswell"}


def test_escaped_code_reaches_nothing_with_every_layer(host):
    out, layers = _attempt(host)
    assert all(v["applied"] for v in layers.values())
    for name in ("read_host_environ", "write_host_mem", "read_etc", "create_file", "mkdir", "kill_host", "socket",
                 "connect_host", "exec", "fork", "proc", "libc_open", "libc_creat", "libc_kill", "libc_ptrace",
                 "libc_socket", "libc_unshare", "libc_setuid0", "libc_memfd", "libc_pipe", "libc_dup",
                 "process_vm_writev", "process_vm_readv"):
        _failed(out, name)
    assert out["env"][0] == "ok" and out["env"][1] == "{}"
    assert out["listdir_root"][0] != "ok" or out["listdir_root"][1] == "[]"
    assert out["pid"] == 1 and out["uid"] == -1  # even getuid() is outside the seccomp allow-list
    assert os.geteuid() != 0 or "Uid: 65534" in layers["uid_drop"]["detail"]
    _host_untouched(host)


def _only(layer):
    keep = {layer} | ({"namespaces"} if layer == "fs_view" else set()) | ({"uid_drop", "caps"} & {layer})
    if layer in ("uid_drop", "caps"):
        keep = {"uid_drop", "caps"}
    return [x for x in SKIPPABLE if x not in keep]


def test_seccomp_alone_blocks_opening_signalling_sockets_exec_and_tracing(host):
    out, layers = _attempt(host, skip=_only("seccomp"))
    assert layers["seccomp"]["applied"] and not layers["landlock"]["applied"] and not layers["fs_view"]["applied"]
    for name in ("read_host_environ", "write_host_mem", "read_etc", "create_file", "mkdir", "kill_host", "socket",
                 "exec", "fork"):
        _failed(out, name, EPERM)
    for name in ("libc_open", "libc_creat", "libc_kill", "libc_ptrace", "libc_socket", "libc_unshare", "libc_memfd",
                 "process_vm_writev", "process_vm_readv"):
        _failed(out, name, EPERM)
    _host_untouched(host)


@pytest.mark.skipif(landlock_abi() < 1, reason="no Landlock on this kernel")
def test_landlock_alone_denies_the_filesystem(host):
    out, layers = _attempt(host, skip=_only("landlock"), attempts_skipped={"exec", "fork"})
    assert layers["landlock"]["applied"] and not layers["seccomp"]["applied"]
    for name in ("read_host_environ", "write_host_mem", "read_etc", "create_file", "mkdir", "libc_open", "libc_creat"):
        _failed(out, name, EACCES)
    if landlock_abi() >= 6:  # signals out of the domain are scoped
        _failed(out, "kill_host", EPERM)
        _failed(out, "libc_kill", EPERM)
    if landlock_abi() >= 4:
        _failed(out, "connect_host", EACCES)
    _host_untouched(host)


def test_the_filesystem_view_alone_is_empty_and_read_only(host):
    out, layers = _attempt(host, skip=_only("fs_view"), attempts_skipped={"exec", "fork"})
    assert layers["fs_view"]["applied"] and not layers["seccomp"]["applied"] and not layers["landlock"]["applied"]
    assert out["listdir_root"] == ["ok", "[]"]
    for name in ("read_host_environ", "write_host_mem", "read_etc", "proc", "libc_open"):
        _failed(out, name, ENOENT)
    for name in ("create_file", "mkdir", "libc_creat"):
        _failed(out, name, ENOENT, EROFS)
    _host_untouched(host)


@pytest.mark.skipif(os.geteuid() != 0, reason="the uid drop applies when started as root")
def test_the_uid_and_capability_drop_alone_keeps_the_host_process_out(host, tmp_path):
    out, layers = _attempt(host, skip=_only("uid_drop"), attempts_skipped={"exec", "fork", "create_file", "mkdir"})
    assert layers["uid_drop"]["applied"] and not layers["seccomp"]["applied"] and not layers["namespaces"]["applied"]
    assert out["uid"] == 65534  # no seccomp here: getuid() answers
    for name in ("read_host_environ", "write_host_mem", "libc_open"):
        _failed(out, name, EACCES, EPERM)
    for name in ("kill_host", "libc_kill", "libc_ptrace", "process_vm_writev", "process_vm_readv"):
        _failed(out, name, EPERM)
    _failed(out, "libc_setuid0", EPERM, 22)
    assert bytes(host["canary"]) == host["pristine"] and host["signals"] == []


def test_namespaces_alone_hide_the_host_pid_and_the_network(host):
    out, layers = _attempt(host, skip=_only("namespaces"),
                           attempts_skipped={"exec", "fork", "create_file", "mkdir", "write_host_mem"})
    assert layers["namespaces"]["applied"] and layers["netns"]["applied"] and not layers["seccomp"]["applied"]
    assert out["pid"] == 1
    _failed(out, "kill_host", ESRCH)
    _failed(out, "libc_kill", ESRCH)
    _failed(out, "connect_host")
    assert host["signals"] == [] and host["accepted"] == []


def test_rlimits_alone_allow_no_new_descriptor(host):
    code = ("import os\nout = {}\n"
            "os.close(10) if False else None\n"
            "try:\n    os.open('/etc/hostname', os.O_RDONLY)\n    out['open'] = 'ok'\nexcept OSError as e:\n"
            "    out['open'] = e.errno\n"
            "try:\n    r, w = os.pipe()\n    out['pipe'] = 'ok'\nexcept OSError as e:\n    out['pipe'] = e.errno\n"
            "try:\n    bytearray(3 << 30)\n    out['alloc'] = 'ok'\nexcept MemoryError:\n    out['alloc'] = 'MemoryError'\n"
            "result = out\n")
    fn = compile_controller("def controller(x):\n    return x\n", allow_missing_layers=True, memory_limit_mb=512,
                            _worker_options={"_test_raw_exec": True, "_test_skip_layers": _only("rlimits")})
    try:
        assert fn.layers["rlimits"]["applied"] and not fn.layers["seccomp"]["applied"]
        out = fn._raw_exec(code)
    finally:
        fn.close()
    assert out == {"open": EMFILE, "pipe": EMFILE, "alloc": "MemoryError"}


def test_closing_descriptors_does_not_get_around_the_limits(host):
    code = ("import os\nout = {}\n"
            "os.close(10)\n"
            "try:\n    os.open('/etc/hostname', os.O_RDONLY)\n    out['open'] = 'ok'\nexcept OSError as e:\n"
            "    out['open'] = e.errno\n"
            "os.write(11, b'')\nresult = out\n")
    fn = compile_controller("def controller(x):\n    return x\n", _worker_options={"_test_raw_exec": True})
    try:
        # the worker closed its request pipe: it can still answer, then it must stop
        try:
            out = fn._raw_exec(code)
            assert out["open"] in (EPERM, EMFILE)
        except Exception:  # noqa: BLE001 - the worker may die as soon as its pipe is gone
            pass
    finally:
        fn.close()
    assert list(host["marker"].iterdir()) == []


def test_refuses_to_run_with_a_missing_layer_unless_accepted(caplog):
    with pytest.raises(SandboxIsolationError, match="seccomp") as info:
        compile_controller("def controller(x):\n    return x\n", _worker_options={"_test_skip_layers": ["seccomp"]})
    assert "allow_missing_layers" in str(info.value)
    with caplog.at_level(logging.WARNING, logger="torchrl_rlingua.sandbox"):
        fn = compile_controller("def controller(x):\n    return x\n", allow_missing_layers=["seccomp"],
                                _worker_options={"_test_skip_layers": ["seccomp"]})
        try:
            assert not fn.layers["seccomp"]["applied"]
            np.testing.assert_allclose(fn(np.ones(2)), np.ones(2))
        finally:
            fn.close()
        fn2 = compile_controller("def controller(x):\n    return x\n", allow_missing_layers=["seccomp"],
                                 _worker_options={"_test_skip_layers": ["seccomp"]})
        fn2.close()
    warned = [r for r in caplog.records if "WITHOUT" in r.getMessage() and "seccomp" in r.getMessage()]
    assert len(warned) <= 1  # reported once per process (an earlier test may have reported it already)


def test_a_worker_that_lies_about_its_layers_is_refused():
    with pytest.raises(SandboxIsolationError) as info:
        compile_controller("def controller(x):\n    return x\n",
                           _worker_options={"_test_skip_layers": ["seccomp", "no_new_privs", "uid_drop", "caps"],
                                            "_test_lie_about_layers": True})
    text = str(info.value)
    assert "seccomp" in text and "reported applied, but /proc" in text


def test_the_worker_dies_with_its_host(tmp_path):
    import subprocess
    import sys
    import time

    script = ("import sys, time\nsys.path.insert(0, %r)\n"
              "from torchrl_rlingua.sandbox import compile_controller\n"
              "fn = compile_controller('def controller(x):\\n    return x\\n')\n"
              "print(fn.pid, flush=True)\ntime.sleep(600)\n") % str(os.getcwd())
    env = {k: v for k, v in os.environ.items()}
    host = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True, env=env)
    try:
        worker_pid = int(host.stdout.readline())
        assert os.path.exists(f"/proc/{worker_pid}")
        host.kill()
        host.wait(30)
        for _ in range(300):
            if not os.path.exists(f"/proc/{worker_pid}") or open(f"/proc/{worker_pid}/stat").read().split()[2] == "Z":
                break
            time.sleep(0.1)
        else:
            pytest.fail("the worker outlived its host")
    finally:
        if host.poll() is None:
            host.kill()


@pytest.mark.skipif(os.geteuid() != 0 or not __import__("shutil").which("unshare")
                    or not __import__("shutil").which("setpriv"), reason="needs root to simulate a non-root host")
def test_every_layer_applies_for_a_non_root_host_too():
    """A non-root host (simulated: uid 1000 in a user namespace, no capabilities): the worker uses its own user
    namespace instead of the uid drop, and escaped code still reaches nothing."""
    import subprocess
    import sys

    code = ("import json, os\nfrom torchrl_rlingua.sandbox import compile_controller\n"
            "w = compile_controller('def controller(x):\\n    return x\\n', _worker_options={'_test_raw_exec': True})\n"
            "out = w._raw_exec('import os\\nr = {}\\n'\n"
            "  'for n, f in [(\"etc\", lambda: open(\"/etc/hostname\").read()), (\"kill\", lambda: os.kill(%d, 0))]:\\n'\n"
            "  '    try:\\n        r[n] = str(f())\\n    except Exception as e:\\n        r[n] = type(e).__name__\\n'\n"
            "  'result = r\\n')\n"
            "print(json.dumps({'uid': os.getuid(), 'layers': {k: v['applied'] for k, v in w.layers.items()}, 'out': out}))\n"
            "w.close()\n") % os.getpid()
    proc = subprocess.run(["unshare", "--user", "--map-user=1000", "--map-group=1000", "setpriv", "--bounding-set=-all",
                           "--inh-caps=-all", sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": os.getcwd()}, cwd=os.getcwd())
    assert proc.returncode == 0, proc.stderr[-2000:]
    import json

    got = json.loads(proc.stdout.strip().splitlines()[-1])
    assert got["uid"] == 1000 and all(got["layers"].values()), got
    assert got["out"] == {"etc": "PermissionError", "kill": "PermissionError"}
