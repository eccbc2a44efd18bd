"""The host side of subprocess isolation: start, verify, talk to, time and kill the worker.

:class:`WorkerController` is what ``compile_controller(..., isolation="subprocess")`` returns. It

* starts the worker (``bootstrap.py``) with an environment that holds no host variable, from a
  long-lived thread (the worker's parent-death signal follows the thread that started it);
* checks the layer report the worker sends against what ``/proc/<worker pid>/`` shows (uid,
  groups, capabilities, ``NoNewPrivs``, ``Seccomp``, namespaces, an empty root, two descriptors,
  the environment, the rlimits) and **refuses to run** when a required layer is missing, unless
  the caller accepted that layer with ``allow_missing_layers``; missing layers are logged once;
* sends the code, and the calls, as bounded JSON frames; any protocol error (an oversized reply,
  a malformed frame, a closed pipe) or a timeout kills the worker, which is started again (and
  the code recompiled, so module-level state starts afresh) at the next call;
* enforces time from outside in CPU seconds of the worker: past the in-worker limit plus a grace
  it is killed (``ControllerTimeoutError``); a wall-clock cap catches a worker that stopped; a call
  answered after more than twice its limit of worker CPU fails as a timeout too;
* disables the controller once its lost calls (a dead worker, a timeout) come three in a row, or
  ten or more make up 1 % of its calls;
* pickles by its spec: the receiving process starts its own worker at the first call.
"""
from __future__ import annotations

import inspect
import logging
import os
import queue
import re
import signal
import subprocess
import sys
import threading
import time
from collections import deque
from pathlib import Path
from typing import Iterable, Optional

import numpy as np

from ..errors import (ControllerTimeoutError, SandboxIsolationError, SandboxResourceError, UnsafeCodeError, Violation,
                      bounded_text, exception_from_description)
from . import protocol
from .hardening import DEFAULT_GID, DEFAULT_UID, LAYERS

__all__ = ["WorkerController", "isolation_report", "REQUIRED_LAYERS", "WORKER_ENV"]

logger = logging.getLogger("torchrl_rlingua.sandbox")

#: every layer is required unless the caller accepts its absence
REQUIRED_LAYERS = frozenset(LAYERS)
#: the worker's environment (one BLAS/OpenMP thread so it can lock down), plus :data:`KERNEL_ENV_KEYS`
WORKER_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
#: the only host variables the worker gets: they choose numpy's and OpenBLAS's kernels, so that a
#: controller computes bit for bit what it computes in the host (a host with ``OPENBLAS_CORETYPE=Haswell``
#: on an AVX-512 CPU rounds a dot product differently from the auto-detected kernel)
KERNEL_ENV_KEYS = ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES")
_KERNEL_ENV_VALUE = re.compile(r"[A-Za-z0-9_, -]{1,64}")


def worker_env(host_env=None) -> dict:
    """The worker's whole environment: :data:`WORKER_ENV` and the host's kernel choices, where well-formed."""
    host_env = os.environ if host_env is None else host_env
    env = dict(WORKER_ENV)
    for key in KERNEL_ENV_KEYS:
        value = host_env.get(key)
        if value is not None and _KERNEL_ENV_VALUE.fullmatch(value):
            env[key] = value
    return env


_NOT_PLAIN = object()


def _plain_global(v):
    """A global as the host keeps it: None, a bool or number, or a short string escaped; else ``_NOT_PLAIN``."""
    if v is None or isinstance(v, (bool, int, float)):
        return v
    if isinstance(v, str) and len(v) <= 64:
        return bounded_text(v, 64)
    return _NOT_PLAIN


_BOOTSTRAP = Path(__file__).resolve().with_name("bootstrap.py")
_PACKAGE_ROOT = str(Path(__file__).resolve().parents[3])
_CLK_TCK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100

STARTUP_WALL_S = 120.0     # imports + lockdown (host code only), generous for loaded machines
GRACE_CPU_S = 1.0          # CPU seconds past the in-worker limit before the worker is killed
WALL_FACTOR = 30.0         # wall-clock cap = max(WALL_MIN_S, WALL_FACTOR * CPU budget)
WALL_MIN_S = 30.0
MAX_CONSECUTIVE_DEATHS = 3
#: workers a controller may lose over its life with successes in between (each loss costs ~1 s of the
#: host's time), once they are more than ``MAX_DEATH_RATE`` of its calls
MAX_TOTAL_DEATHS = 10
MAX_DEATH_RATE = 0.01
#: a call answered after more than this many times its CPU limit in the worker (plus two clock ticks)
#: fails as a timeout, whatever the worker says: the host's own check, from /proc
OVERRUN_FACTOR = 2.0


class _Default:
    def __repr__(self) -> str:
        return "<worker default>"


WORKER_DEFAULT = _Default()


# --------------------------------------------------------------------------------------------
# starting processes from one long-lived thread
# --------------------------------------------------------------------------------------------
class _Spawner:
    def __init__(self):
        self._lock = threading.Lock()
        self._q: Optional[queue.Queue] = None
        self._pid = None

    def _loop(self, q):
        while True:
            fn, box, done = q.get()
            try:
                box["r"] = fn()
            except BaseException as err:  # noqa: BLE001 - handed back to the caller
                box["e"] = err
            done.set()

    def run(self, fn):
        with self._lock:
            if self._q is None or self._pid != os.getpid():
                self._q, self._pid = queue.Queue(), os.getpid()
                threading.Thread(target=self._loop, args=(self._q,), name="rlingua-sandbox-spawner", daemon=True).start()
            q = self._q
        box, done = {}, threading.Event()
        q.put((fn, box, done))
        done.wait()
        if "e" in box:
            raise box["e"]
        return box["r"]


_SPAWNER = _Spawner()


# --------------------------------------------------------------------------------------------
# verification from /proc
# --------------------------------------------------------------------------------------------
def _read(path: str) -> Optional[str]:
    try:
        with open(path, "rb") as f:
            return f.read(1 << 16).decode("utf-8", "replace")
    except OSError:
        return None


def _status(pid: int) -> dict:
    text = _read(f"/proc/{pid}/status") or ""
    out = {}
    for line in text.splitlines():
        k, _, v = line.partition(":")
        out[k.strip()] = v.strip()
    return out


def verify_layers(pid: int, reported: dict, *, uid: int, gid: int) -> dict:
    """The worker's report, each layer marked ``verified`` True/False (or None where ``/proc``
    cannot tell); a layer is ``applied`` only if reported applied and not contradicted."""
    host_root = os.geteuid() == 0
    st = _status(pid)
    checks: dict = {}
    if st:
        checks["no_new_privs"] = (st.get("NoNewPrivs") == "1", f"NoNewPrivs: {st.get('NoNewPrivs')}")
        checks["seccomp"] = (st.get("Seccomp") == "2", f"Seccomp: {st.get('Seccomp')}")
        caps = {k: st.get(k) for k in ("CapInh", "CapPrm", "CapEff", "CapBnd", "CapAmb")}
        checks["caps"] = (all(v is not None and int(v, 16) == 0 for v in caps.values()),
                          " ".join(f"{k}={v}" for k, v in caps.items()))
        uids, gids = st.get("Uid", "").split(), st.get("Gid", "").split()
        want_u, want_g = (uid, gid) if host_root else (os.getuid(), os.getgid())
        ok = (len(uids) == 4 and set(map(int, uids)) == {want_u} and len(gids) == 4 and set(map(int, gids)) == {want_g}
              and not st.get("Groups"))
        checks["uid_drop"] = (ok and (not host_root or want_u != 0), f"Uid: {st.get('Uid')} Gid: {st.get('Gid')} "
                                                                     f"Groups: {st.get('Groups') or '-'}")
    ns_diff = {}
    for name in ("pid", "mnt", "net", "ipc", "uts"):
        try:
            ns_diff[name] = os.readlink(f"/proc/{pid}/ns/{name}") != os.readlink(f"/proc/self/ns/{name}")
        except OSError:
            ns_diff[name] = None
    if all(v is not None for v in ns_diff.values()):
        checks["namespaces"] = (all(ns_diff[n] for n in ("pid", "mnt", "ipc", "uts")),
                                "own " + ", ".join(n for n in ("pid", "mnt", "ipc", "uts") if ns_diff[n]))
        checks["netns"] = (bool(ns_diff["net"]), "own net namespace" if ns_diff["net"] else "host network namespace")
    try:
        root = os.listdir(f"/proc/{pid}/root")
        fds = sorted(int(x) for x in os.listdir(f"/proc/{pid}/fd"))
        checks["fs_view"] = (root == [] and len(fds) == 2, f"root holds {len(root)} entries; descriptors {fds}")
    except (OSError, ValueError):
        pass
    env = _read(f"/proc/{pid}/environ")
    if env is not None:
        keys = sorted({kv.split("=", 1)[0] for kv in env.split("\0") if kv})
        checks["empty_env"] = (set(keys) <= {*WORKER_ENV, *KERNEL_ENV_KEYS},
                               "environment keys: " + (", ".join(keys) or "none"))
    limits = _read(f"/proc/{pid}/limits")
    if limits:
        want = {"Max file size": "0", "Max open files": "0", "Max processes": "0", "Max core file size": "0"}
        got = {}
        for line in limits.splitlines():
            for k in list(want) + ["Max address space", "Max cpu time"]:
                if line.startswith(k):
                    got[k] = line[len(k):].split()[:2]
        ok = all(got.get(k) == [v, v] for k, v in want.items()) and got.get("Max address space", ["unlimited"])[0] != "unlimited" \
            and got.get("Max cpu time", ["unlimited"])[0] != "unlimited"
        checks["rlimits"] = (ok, "; ".join(f"{k}: {' '.join(v)}" for k, v in got.items()))
    out = {}
    for layer in LAYERS:
        r = reported.get(layer) if isinstance(reported, dict) else None
        applied = bool(isinstance(r, dict) and r.get("applied") is True)
        detail = bounded_text(str(r.get("detail", "")) if isinstance(r, dict) else "not reported", 400)
        verified = None
        if layer in checks:
            verified, seen = checks[layer]
            if applied and not verified:
                detail = f"reported applied, but /proc/{pid} shows: {seen}"
                applied = False
            elif verified:
                detail += f" [verified: {bounded_text(seen, 200)}]"
        out[layer] = {"applied": applied, "verified": verified, "detail": detail}
    return out


_WARNED: set = set()


def _log_missing_once(missing: dict, accepted: bool) -> None:
    key = (tuple(sorted(missing)), accepted)
    if key in _WARNED:
        return
    _WARNED.add(key)
    text = "; ".join(f"{k}: {v}" for k, v in sorted(missing.items()))
    if accepted:
        logger.warning("sandbox worker runs WITHOUT these isolation layers (accepted by the caller): %s", text)
    else:
        logger.error("sandbox worker refused: these isolation layers could not be applied: %s", text)


# --------------------------------------------------------------------------------------------
# the controller
# --------------------------------------------------------------------------------------------
class WorkerController:
    """A controller running in an isolated worker process; call it like the controller function.

    Attributes: ``source``, ``entry``, ``input_names``, ``limits``, ``printed`` (the code's last
    printed lines), ``layers`` (the verified isolation report), ``isolation = "subprocess"``;
    ``get_global(name)``, ``call_batch(list of kwargs)``, ``close()``.
    """

    isolation = "subprocess"

    def __init__(self, spec: dict, options: dict, params=None, start: bool = True):
        self._spec, self._options = spec, dict(options)
        self.source, self.entry = spec["source"], spec["entry"]
        self.limits = dict(spec["limits"])
        self.printed = deque(maxlen=50)
        self.layers: Optional[dict] = None
        self._lock = threading.RLock()
        self._proc = None
        self._owner = os.getpid()
        self._globals: dict = {}
        self._deaths = 0
        self._total_deaths = 0
        self._answered = 0
        self._disabled: Optional[str] = None
        self.pid: Optional[int] = None
        self._stat_fd: Optional[int] = None
        #: the worker's CPU seconds when its last call was answered (it idles in between), or None
        self._cpu_mark: Optional[float] = None
        self._set_params(params)
        if start:
            with self._lock:
                self._start()

    # -- signature ----------------------------------------------------------------------------
    def _set_params(self, params) -> None:
        self._params = [tuple(p) for p in params] if params is not None else None  # [] : an entry without inputs
        if self._params is None:
            return
        ps = [inspect.Parameter(n, inspect.Parameter.POSITIONAL_OR_KEYWORD,
                                default=WORKER_DEFAULT if has_default else inspect.Parameter.empty)
              for n, has_default in self._params]
        self.__signature__ = inspect.Signature(ps)
        self.input_names = tuple(n for n, _ in self._params)
        self.__name__ = self.entry
        self.__qualname__ = f"sandboxed[{self.entry}]"

    # -- process ------------------------------------------------------------------------------
    def _popen(self):
        opts = {"package_root": _PACKAGE_ROOT, "host_pid": os.getpid(), "imports": self._spec.get("imports", {}),
                "memory_mb": int(self._options.get("memory_limit_mb", 1024)),
                "cpu_s": int(self._options.get("worker_cpu_s", 6 * 3600)),
                "uid": int(self._options.get("uid", DEFAULT_UID)), "gid": int(self._options.get("gid", DEFAULT_GID)),
                "skip": sorted(self._options.get("_test_skip_layers", ())),
                "test_raw_exec": bool(self._options.get("_test_raw_exec", False)),
                "test_lie": bool(self._options.get("_test_lie_about_layers", False))}
        cmd = list(self._options.get("subprocess_prefix", ())) + [sys.executable, "-I", str(_BOOTSTRAP),
                                                                 protocol.dumps(opts).decode()]
        return subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                env=worker_env(), cwd="/", close_fds=True, start_new_session=True, bufsize=0)

    def _start(self) -> None:
        if self._disabled:
            raise SandboxResourceError(self._disabled)
        proc = _SPAWNER.run(self._popen)
        self._proc, self._owner = proc, os.getpid()
        self._rfd, self._wfd = proc.stdout.fileno(), proc.stdin.fileno()
        self._reader = protocol.FrameReader(self._rfd, protocol.MAX_REPLY_BYTES)
        try:
            hello = self._reader.read(time.monotonic() + STARTUP_WALL_S)
            pid = protocol.get(hello, "pid", int)
            self.pid = pid
            ready = self._reader.read(time.monotonic() + STARTUP_WALL_S)
            if ready.get("setup_error"):
                d = ready["setup_error"]
                raise SandboxIsolationError("the sandbox worker failed to set up: "
                                            + bounded_text(f"{d.get('type')}: {d.get('message')}", 400))
            reported = protocol.get(ready, "layers", dict)
        except (EOFError, TimeoutError, protocol.ProtocolError, OSError) as err:
            self._kill()
            raise SandboxIsolationError(f"the sandbox worker did not start ({type(err).__name__}: {err})") from None
        except BaseException:
            self._kill()
            raise
        self.layers = verify_layers(pid, reported, uid=int(self._options.get("uid", DEFAULT_UID)),
                                    gid=int(self._options.get("gid", DEFAULT_GID)))
        missing = {k: v["detail"] for k, v in self.layers.items() if not v["applied"]}
        accept = self._options.get("allow_missing_layers", ())
        accepted = accept is True or set(missing) <= set(accept or ())
        if missing:
            _log_missing_once(missing, accepted)
            if not accepted:
                self._kill()
                raise SandboxIsolationError(
                    "the sandbox worker could not apply these isolation layers, so it was not used: "
                    + "; ".join(f"{k} ({bounded_text(v, 160)})" for k, v in sorted(missing.items()))
                    + f". Pass allow_missing_layers={sorted(missing)!r} to accept a weaker sandbox.")
        # the code: module body under the module time limit
        req = {"op": "compile", "source": self._spec["source"], "entry": self._spec["entry"],
               "inputs": self._spec.get("inputs"), "limits": self._spec["limits"],
               "consts": self._spec.get("consts", {}), "watch": list(self._spec.get("watch", ()))}
        reply = self._exchange(req, cpu_budget=float(self._spec["limits"]["module_time_limit"]) + GRACE_CPU_S,
                               during="while running the module body")
        if not reply.get("ok"):
            self._kill()
            if reply.get("kind") == "unsafe":
                vs = reply.get("violations")
                if not isinstance(vs, list):
                    raise protocol.ProtocolError("malformed refusal")
                raise UnsafeCodeError([Violation(str(v.get("rule", "")), str(v.get("message", "")), v.get("lineno"),
                                                 v.get("col")) for v in vs[:50] if isinstance(v, dict)])
            err = exception_from_description(reply)
            text = str(err)
            raise type(err)(text if text.startswith("while running the module body") else
                            f"while running the module body: {text}") from None
        params = protocol.get(reply, "params", list)
        clean = []
        for p in params:
            if not (isinstance(p, list) and len(p) == 2 and isinstance(p[0], str) and isinstance(p[1], bool)):
                self._kill()
                raise protocol.ProtocolError("malformed parameter list")
            clean.append((bounded_text(p[0], 80), p[1]))
        if self._params is not None and clean != self._params:
            self._kill()
            raise protocol.ProtocolError("the recompiled controller has other parameters")
        self._set_params(clean)

    def _cpu_seconds(self) -> Optional[float]:
        """The worker's CPU seconds so far (``/proc/<pid>/stat``, kept open: one read per call costs ~13 µs)."""
        if self._stat_fd is None and self.pid is not None and self._proc is not None:
            try:
                self._stat_fd = os.open(f"/proc/{self.pid}/stat", os.O_RDONLY | os.O_CLOEXEC)
            except OSError:
                return None
        try:
            text = os.pread(self._stat_fd, 4096, 0).decode("ascii", "replace") if self._stat_fd is not None else ""
        except OSError:
            return None
        if ")" not in text:
            return None
        rest = text[text.rindex(")") + 2:].split()
        return (int(rest[11]) + int(rest[12])) / _CLK_TCK

    def _close_stat(self) -> None:
        fd, self._stat_fd, self._cpu_mark = self._stat_fd, None, None
        if fd is not None:
            try:
                os.close(fd)
            except OSError:
                pass

    def _kill(self) -> None:
        self._close_stat()
        proc, self._proc = self._proc, None
        if proc is None:
            return
        if proc.returncode is None:  # not reaped yet, so its pid and process group cannot have been reused
            try:
                os.killpg(proc.pid, signal.SIGKILL)  # the bootstrap's process group: it and the worker
            except OSError:
                pass
            try:
                proc.kill()
            except OSError:
                pass
        for f in (proc.stdin, proc.stdout):
            try:
                f.close()
            except OSError:
                pass
        try:
            proc.wait(timeout=10)
        except Exception:  # noqa: BLE001
            pass

    def close(self) -> None:
        """Stop the worker (a later call starts a new one)."""
        with self._lock:
            if self._proc is not None and self._owner == os.getpid():
                self._kill()
            self._proc = None

    def __del__(self):
        try:
            if self._proc is not None and self._owner == os.getpid():
                self._kill()
        except Exception:  # noqa: BLE001
            pass

    # -- exchanges ----------------------------------------------------------------------------
    def _exchange(self, req: dict, *, cpu_budget: float, during: str) -> dict:
        """Send ``req``, wait for the reply under the CPU budget; kill the worker on any failure."""
        self._cpu_mark = None
        try:
            payload = protocol.dumps(req)
        except (TypeError, ValueError) as err:
            raise TypeError(f"cannot send this to the sandbox worker: {err}") from None
        if len(payload) > protocol.MAX_REQUEST_BYTES:
            raise ValueError(f"request of {len(payload)} bytes is too large for the sandbox worker")
        try:
            protocol.write_frame(self._wfd, payload)
        except OSError:
            self._died()
            raise SandboxResourceError(f"the sandbox worker had exited {during}; it will be restarted") from None
        t0 = time.monotonic()
        wall_cap = max(float(self._options.get("wall_min_s", WALL_MIN_S)), WALL_FACTOR * cpu_budget)
        first = max(0.05, 0.25 * cpu_budget)
        deadline, cpu0 = t0 + first, None
        while True:
            try:
                return self._reader.read(deadline)
            except TimeoutError:
                pass
            except EOFError:
                self._died()
                raise SandboxResourceError(f"the sandbox worker died {during} (memory limit, crash or kill); "
                                           "it will be restarted") from None
            except protocol.ProtocolError as err:
                self._died()
                raise protocol.ProtocolError(f"the sandbox worker broke the protocol {during} ({err}); it was killed "
                                             "and will be restarted") from None
            now = time.monotonic()
            cpu = self._cpu_seconds()
            if cpu is None:
                deadline = now + 0.05
                if now - t0 > wall_cap:
                    self._died()
                    raise ControllerTimeoutError(f"the sandbox worker stopped answering {during}")
                continue
            if cpu0 is None:
                cpu0, used = cpu - first, first  # the first interval counts as fully used (conservative)
            else:
                used = cpu - cpu0
            if used >= cpu_budget or now - t0 >= wall_cap:
                self._died()
                what = f"{used:.2f} CPU s" if used >= cpu_budget else f"{now - t0:.0f} s"
                raise ControllerTimeoutError(f"the controller ran past its time limit {during} ({what}); its worker "
                                             "was killed and will be restarted") from None
            deadline = now + max(0.02, min(cpu_budget - used, wall_cap - (now - t0)))

    def _died(self) -> None:
        self._kill()
        self._lost("its worker was lost")

    def _lost(self, how: str) -> None:
        """Count a lost call (a dead worker, or a call past its time limit) and disable the controller
        once they come in a row or make up ``MAX_DEATH_RATE`` of its calls: each costs the host up to
        a second or more (a restart and the module body, or the worker's CPU until the limit showed)."""
        self._deaths += 1
        self._total_deaths += 1
        if self._deaths >= int(self._options.get("max_consecutive_deaths", MAX_CONSECUTIVE_DEATHS)):
            self._disabled = (f"the sandbox worker of this controller lost {self._deaths} calls in a row (the last: "
                              f"{how}); the controller is disabled")
        elif self._total_deaths >= int(self._options.get("max_total_deaths", MAX_TOTAL_DEATHS)) \
                and self._total_deaths >= MAX_DEATH_RATE * (self._answered + self._total_deaths):
            self._disabled = (f"the sandbox worker of this controller lost {self._total_deaths} of "
                              f"{self._answered + self._total_deaths} calls (worker lost or time limit); "
                              "the controller is disabled")

    def _settle(self, outcomes: list) -> None:
        """Account for answered calls: a timeout counts as a lost call, anything else clears the run."""
        for out in outcomes:
            if isinstance(out, ControllerTimeoutError):
                self._lost("past its time limit")
            else:
                self._deaths = 0
                self._answered += 1

    def _ensure(self) -> None:
        if self._disabled:
            raise SandboxResourceError(self._disabled)
        if self._owner != os.getpid():  # a forked copy: the parent's worker is not ours
            self._close_stat()
            self._proc = None
            self._owner = os.getpid()
        if self._proc is None or self._proc.poll() is not None:
            if self._proc is not None:
                self._kill()
            self._start()

    def _encode_kwargs(self, args, kwargs) -> dict:
        if self._params is None:
            raise RuntimeError("the controller has not been compiled yet")
        names = [n for n, _ in self._params]
        if len(args) > len(names):
            raise TypeError(f"{self.entry}() takes {len(names)} positional arguments but {len(args)} were given")
        kw = dict(zip(names, args))
        for k, v in kwargs.items():
            if k in kw:
                raise TypeError(f"{self.entry}() got multiple values for argument {k!r}")
            if k not in names:
                raise TypeError(f"{self.entry}() got an unexpected keyword argument {k!r}")
            kw[k] = v
        missing = [n for n, d in self._params if not d and n not in kw]
        if missing:
            raise TypeError(f"{self.entry}() missing required arguments: {missing}")
        return {k: protocol.encode_value(v) for k, v in kw.items() if v is not WORKER_DEFAULT}

    def _outcome(self, item: dict):
        ok = item.get("ok")
        if ok is True:
            r = protocol.decode_value(item.get("r"))
            return np.array(r, dtype=np.float64) if not isinstance(r, np.ndarray) else r.astype(np.float64)
        if ok is False:
            return exception_from_description(item)
        raise protocol.ProtocolError("reply without a valid 'ok'")

    def _absorb(self, reply: dict) -> None:
        g = reply.get("g")
        if isinstance(g, dict):
            for k, v in list(g.items())[:8]:
                v = _plain_global(v)
                if v is not _NOT_PLAIN:
                    self._globals[k] = v
        p = reply.get("p")
        if isinstance(p, list):
            for line in p[:5]:
                self.printed.append(bounded_text(line, 300) if isinstance(line, str) else "")

    def _overrun(self, cpu_before: Optional[float], calls: int) -> Optional[ControllerTimeoutError]:
        """A timeout if the worker spent more CPU on the last exchange than ``calls`` calls may, as the
        host reads it from /proc (the worker's own clock checks run before each guarded operation)."""
        cpu_after = self._cpu_mark = self._cpu_seconds()
        if cpu_before is None or cpu_after is None:
            return None
        limit = calls * float(self.limits["time_limit"])
        used = cpu_after - cpu_before
        if used <= OVERRUN_FACTOR * limit + 2.0 / _CLK_TCK:
            return None
        what = "call" if calls == 1 else f"batch of {calls} calls"
        return ControllerTimeoutError(f"the controller's {what} used {used:.2f} CPU s in its worker, past its "
                                      f"{limit:g} s time limit")

    def __call__(self, *args, **kwargs):
        with self._lock:
            self._ensure()
            kw = self._encode_kwargs(args, kwargs)
            cpu_before = self._cpu_mark if self._cpu_mark is not None else self._cpu_seconds()
            reply = self._exchange({"op": "call", "kw": kw}, cpu_budget=float(self.limits["time_limit"]) + GRACE_CPU_S,
                                   during="during the call")
            try:
                self._absorb(reply)
                out = self._outcome(reply)
            except protocol.ProtocolError as err:
                self._died()
                raise protocol.ProtocolError(f"the sandbox worker broke the protocol ({err}); it was killed") from None
            if not isinstance(out, BaseException):
                out = self._overrun(cpu_before, 1) or out
            self._settle([out])
        if isinstance(out, BaseException):
            raise out
        return out

    def call_batch(self, calls: Iterable[dict]) -> list:
        """Call the controller once per dict of keyword inputs in one round trip; returns a list with
        an array or the exception of each call (exceptions are returned, not raised). A failure of
        the whole exchange (timeout, dead worker) raises."""
        calls = list(calls)
        if not calls:
            return []
        with self._lock:
            self._ensure()
            encoded = [self._encode_kwargs((), c) for c in calls]
            budget = len(calls) * float(self.limits["time_limit"]) + GRACE_CPU_S
            cpu_before = self._cpu_mark if self._cpu_mark is not None else self._cpu_seconds()
            reply = self._exchange({"op": "batch", "calls": encoded}, cpu_budget=budget, during="during a batch of calls")
            try:
                self._absorb(reply)
                results = reply.get("results")
                if reply.get("ok") is not True or not isinstance(results, list) or len(results) != len(calls):
                    if reply.get("ok") is False:
                        raise_err = exception_from_description(reply)
                        self._settle([raise_err])
                        raise raise_err
                    raise protocol.ProtocolError("malformed batch reply")
                outs = [self._outcome(r) if isinstance(r, dict) else None for r in results]
                if any(o is None for o in outs):
                    raise protocol.ProtocolError("malformed batch item")
            except protocol.ProtocolError as err:
                self._died()
                raise protocol.ProtocolError(f"the sandbox worker broke the protocol ({err}); it was killed") from None
            overrun = self._overrun(cpu_before, len(calls))
            self._settle([overrun] if overrun is not None else outs)
        if overrun is not None:
            raise overrun
        return outs

    def get_global(self, name: str, default=None):
        """A module-level variable of the code (numbers, booleans, None, short strings only).
        ``phase`` (and other watched names) comes with every call's reply; others cost a round trip."""
        if name in self._globals:
            v = self._globals[name]
            return default if v is None else v
        with self._lock:
            if self._proc is None:
                return default
            reply = self._exchange({"op": "global", "name": str(name)[:80]}, cpu_budget=GRACE_CPU_S, during="reading a global")
            v = reply.get("r")
        v = _plain_global(v)
        return default if v is None or v is _NOT_PLAIN else v

    def _raw_exec(self, code: str, cpu_budget: float = 10.0):
        """TEST HOOK (needs the ``_test_raw_exec`` option): run Python in the locked-down worker and
        return its ``result`` variable (JSON), or raise what it raised."""
        import json

        with self._lock:
            self._ensure()
            reply = self._exchange({"op": "raw_exec", "code": code}, cpu_budget=cpu_budget, during="in raw_exec")
        if reply.get("ok") is True:
            return json.loads(reply["r"])
        raise exception_from_description(reply)

    # -- pickling -----------------------------------------------------------------------------
    def __reduce__(self):
        return _rebuild_worker_controller, (self._spec, self._options, self._params)

    def __repr__(self) -> str:
        sig = getattr(self, "__signature__", "(...)")
        return f"<sandboxed controller {self.entry}{sig} in a worker process>"


def _rebuild_worker_controller(spec, options, params):
    return WorkerController(spec, options, params=params, start=False)


# --------------------------------------------------------------------------------------------
# the report
# --------------------------------------------------------------------------------------------
_REPORT: Optional[dict] = None


def isolation_report(refresh: bool = False, **options) -> dict:
    """Start a probe worker once and return ``{layer: {"applied", "verified", "detail"}}`` for every
    layer (``empty_env``, ``namespaces``, ``netns``, ``fs_view``, ``uid_drop``, ``caps``,
    ``no_new_privs``, ``landlock``, ``rlimits``, ``seccomp``, ``pdeathsig``). Layers that could not
    be applied are logged once."""
    global _REPORT
    if _REPORT is not None and not refresh and not options:
        return {k: dict(v) for k, v in _REPORT.items()}
    from ..policy import SANDBOX_DEFAULTS

    spec = {"source": "def controller():\n    return 0.0\n", "entry": "controller", "inputs": None,
            "limits": dict(SANDBOX_DEFAULTS), "imports": {}, "consts": {}}
    w = WorkerController(spec, {**options, "allow_missing_layers": True})
    try:
        report = w.layers
    finally:
        w.close()
    if not options:
        _REPORT = report
    return {k: dict(v) for k, v in report.items()}
