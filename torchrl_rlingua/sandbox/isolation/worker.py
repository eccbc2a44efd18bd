"""The worker process: imports what it needs, locks itself down, then compiles and runs one controller.

Started by :mod:`bootstrap` (already in its own namespaces, as PID 1 of a new PID namespace), with
numpy and the sandbox imported with the package under the host's fixed environment
(:func:`~.client.worker_env`). In order: forget the environment, import the allowed names (by dotted
path), warm up (so nothing is imported lazily later), keep only the two pipe descriptors, apply every
layer of :mod:`hardening`, send ``{"ready": ..., "layers": report}`` and serve requests:

* ``{"op": "compile", "source", "entry", "inputs", "limits", "consts"}`` (once);
* ``{"op": "call", "kw": {...}}`` and ``{"op": "batch", "calls": [{...}, ...]}``;
* ``{"op": "global", "name": ...}``;
* ``{"op": "raw_exec", "code": ...}`` only when the host started it with the test-only option
  ``test_raw_exec`` (arbitrary Python *after* lockdown, to test the OS layers directly).

Every reply is bounded (:data:`~.protocol.MAX_REPLY_BYTES`); error text is bounded by
:func:`~torchrl_rlingua.sandbox.errors.describe_exception`. Anything unexpected ends the process
(the host then sees the pipe close and starts a fresh worker when needed).
"""
from __future__ import annotations

import os
import sys

READ_FD, WRITE_FD = 10, 11
WATCHED_MAX_CHARS = 64
PRINT_LINES_PER_REPLY, PRINT_LINE_CHARS = 5, 300


def _resolve(path: str):
    import importlib

    mod, _, qual = path.partition(":")
    obj = importlib.import_module(mod)
    for part in qual.split("."):
        if part.startswith("_"):
            raise ValueError(f"private name in import path {path!r}")
        obj = getattr(obj, part)
    return obj


def _warm_up(compile_inprocess, np) -> None:
    """Run code that touches the sandbox's machinery once, so that every module it needs is imported
    before the filesystem disappears."""
    src = (
        "import math\nimport numpy as np\n"
        "def controller(a, b):\n"
        "    global phase\n"
        "    phase = 1\n"
        "    d = np.clip(b - a, -1, 1) + np.linalg.norm(a) * 0 + np.random.normal(0, 0, 3)\n"
        "    s = {'k': [i for i in range(3)], 't': (1, 2)}\n"
        "    print('x', f'{d[0]:.2f}', '%d' % 1, str(s), sorted(s), list(zip(d, a)), list(enumerate(d)))\n"
        "    x = np.linalg.svd(np.eye(3))[1] + np.linalg.inv(np.eye(3))[0] + np.linalg.solve(np.eye(3), d)\n"
        "    try:\n"
        "        d[10]\n"
        "    except IndexError:\n"
        "        pass\n"
        "    return np.concatenate([d[:2], [math.sqrt(4.0)]]) + x * 0\n"
    )
    fn = compile_inprocess(src, entry="controller", inputs=None, allowed_names={}, limits={})
    fn(np.zeros(3), np.ones(3))
    for bad in ("def controller(a):\n    return a[5]\n", "def controller(a):\n    raise ValueError('x' * 10)\n"):
        try:
            compile_inprocess(bad, entry="controller", inputs=None, allowed_names={}, limits={})(np.zeros(3))
        except Exception:  # noqa: BLE001 - formatting the error is what is warmed up
            pass


def _keep_only_pipes() -> None:
    os.dup2(0, READ_FD)
    os.dup2(1, WRITE_FD)
    for fd in range(0, READ_FD):
        try:
            os.close(fd)
        except OSError:
            pass
    os.closerange(WRITE_FD + 1, 65536)


def main(opts: dict, pre: dict, in_userns: bool, host_mnt_ns: str) -> None:
    import warnings

    warnings.simplefilter("ignore")
    report = dict(pre)
    env_keys = sorted(k for k in os.environ if k != "LC_CTYPE")  # LC_CTYPE: Python's own locale coercion
    os.environ.clear()
    report["empty_env"] = {"applied": True, "detail": "no host variables (started with only "
                           + (", ".join(env_keys) or "nothing") + "; cleared at start)"}

    import numpy as np

    from ..errors import UnsafeCodeError, describe_exception
    from ..inprocess import compile_inprocess
    from . import hardening, protocol

    setup_error = None
    allowed = {}
    try:
        for name, path in dict(opts.get("imports", {})).items():
            allowed[name] = _resolve(path)
        _warm_up(compile_inprocess, np)
    except Exception as err:  # noqa: BLE001 - reported to the host after lockdown
        setup_error = describe_exception(err)
    raw_exec = bool(opts.get("test_raw_exec"))
    if raw_exec:  # TEST HOOK: what an escaped controller would reach for, loaded while files exist
        import ctypes  # noqa: F401
        import signal  # noqa: F401
        import socket  # noqa: F401
        import subprocess  # noqa: F401

        ctypes.CDLL(None)
    _keep_only_pipes()
    layers = hardening.lockdown(
        read_fd=READ_FD, write_fd=WRITE_FD, memory_mb=int(opts.get("memory_mb", 1024)),
        cpu_s=int(opts.get("cpu_s", 6 * 3600)), uid=int(opts.get("uid", hardening.DEFAULT_UID)),
        gid=int(opts.get("gid", hardening.DEFAULT_GID)), skip=set(opts.get("skip", ())), in_user_namespace=in_userns,
        pre_report=report, host_mnt_ns=host_mnt_ns,
    )

    def send(obj) -> None:
        payload = protocol.dumps(obj)
        if len(payload) > protocol.MAX_REPLY_BYTES:
            payload = protocol.dumps({"ok": False, "kind": "memory", "type": "SandboxResourceError",
                                      "message": f"the controller's reply would have {len(payload)} bytes "
                                                 f"(limit {protocol.MAX_REPLY_BYTES})"})
        protocol.write_frame(WRITE_FD, payload)

    if opts.get("test_lie"):  # TEST HOOK: a worker that claims every layer (the host must not believe it)
        layers = {k: {"applied": True, "detail": "claimed"} for k in hardening.LAYERS}
    send({"ready": 1, "layers": layers, "setup_error": setup_error})
    if setup_error is not None:
        os._exit(3)
    reader = protocol.FrameReader(READ_FD, protocol.MAX_REQUEST_BYTES)
    fn = None
    watch: tuple = ()

    def sanitized_global(name):
        v = fn.get_global(name)
        if v is None or isinstance(v, (bool, int, float)):
            if isinstance(v, int) and not isinstance(v, bool) and abs(v) > 2 ** 53:
                return None
            return v
        if isinstance(v, np.generic) and v.dtype.kind in "biuf":
            return v.item()
        if isinstance(v, str) and len(v) <= WATCHED_MAX_CHARS:
            return v
        return None

    def outcome(kw):
        try:
            result = fn(**{k: protocol.decode_value(v) for k, v in kw.items()})
            r = {"ok": True, "r": protocol.encode_value(result)}
        except protocol.ProtocolError:
            raise
        except BaseException as err:  # noqa: BLE001 - every error goes back as a bounded message
            r = {"ok": False, **describe_exception(err)}
        return r

    def extras(reply):
        if watch:
            g = {}
            for name in watch:
                try:
                    g[name] = sanitized_global(name)
                except Exception:  # noqa: BLE001
                    g[name] = None
            reply["g"] = g
        lines = list(fn.printed)
        if lines:
            fn.printed.clear()
            reply["p"] = [ln[:PRINT_LINE_CHARS] for ln in lines[-PRINT_LINES_PER_REPLY:]]
        return reply

    while True:
        try:
            req = reader.read()
        except EOFError:
            os._exit(0)
        except Exception:  # noqa: BLE001 - a broken request: stop
            os._exit(2)
        op = req.get("op")
        try:
            if op == "compile" and fn is None:
                try:
                    consts = {k: protocol.decode_value(v) for k, v in dict(req.get("consts") or {}).items()}
                    fn = compile_inprocess(req["source"], entry=req["entry"], inputs=req.get("inputs"),
                                           allowed_names={**allowed, **consts}, limits=dict(req.get("limits") or {}))
                except UnsafeCodeError as err:
                    send({"ok": False, "kind": "unsafe", "type": "UnsafeCodeError",
                          "violations": [v.as_dict() for v in err.violations[:50]]})
                    continue
                except BaseException as err:  # noqa: BLE001
                    send({"ok": False, **describe_exception(err)})
                    continue
                watch = tuple(str(w) for w in (req.get("watch") or ())[:8])
                send({"ok": True, "params": [[p, d] for p, d in fn.params_info]})
            elif op == "call" and fn is not None:
                send(extras(outcome(dict(req["kw"]))))
            elif op == "batch" and fn is not None:
                calls = req["calls"]
                if not isinstance(calls, list) or len(calls) > 4096:
                    os._exit(2)
                results = [outcome(dict(kw)) for kw in calls]
                send(extras({"ok": True, "results": results}))
            elif op == "global" and fn is not None:
                send({"ok": True, "r": sanitized_global(str(req["name"]))})
            elif op == "raw_exec" and raw_exec:
                send(_raw_exec(str(req["code"]), describe_exception))
            else:
                os._exit(2)
        except SystemExit:
            raise
        except protocol.ProtocolError:
            os._exit(2)
        except MemoryError:
            try:
                send({"ok": False, "kind": "memory", "type": "SandboxResourceError", "message": "out of memory"})
            except BaseException:  # noqa: BLE001
                os._exit(4)
        except BaseException:  # noqa: BLE001 - a bug or an exhausted worker: stop, the host restarts it
            os._exit(5)


def _raw_exec(code: str, describe_exception) -> dict:
    """TEST HOOK: run arbitrary Python in the locked-down worker and return ``result`` (bounded)."""
    import builtins

    from ..errors import bounded_repr

    ns = {"__builtins__": builtins, "__name__": "raw_exec"}
    try:
        exec(compile(code, "<raw-exec>", "exec"), ns)
    except BaseException as err:  # noqa: BLE001
        return {"ok": False, **describe_exception(err)}
    result = ns.get("result")
    try:
        import json

        text = json.dumps(result)
        if len(text) <= 64_000:
            return {"ok": True, "r": text}
    except (TypeError, ValueError, RecursionError):
        pass
    return {"ok": True, "r": json.dumps(bounded_repr(result, 4000))}


if __name__ == "__main__":  # pragma: no cover - always started through bootstrap.py
    sys.exit("start the worker through bootstrap.py")
