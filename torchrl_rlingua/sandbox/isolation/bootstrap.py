"""Entry point of the sandbox worker, run by path: ``python -I bootstrap.py '<json options>'``.

It runs before numpy (or anything that starts threads) is imported, because a process must be
single-threaded to enter new namespaces. It

1. sets ``PR_SET_PDEATHSIG`` (it dies with the host),
2. enters new mount, PID, network, IPC, UTS and cgroup namespaces (and a user namespace when
   not started as root),
3. forks: the child becomes PID 1 of the new PID namespace and turns into the worker
   (:mod:`torchrl_rlingua.sandbox.isolation.worker`); this process stays as its parent, tells the
   host the child's PID (one frame on stdout), closes the pipes and waits, so that killing it
   kills the worker (whose own parent-death signal is SIGKILL).

Only the standard library is used here; :mod:`hardening` is loaded from this directory by path.
"""
import importlib.util
import json
import os
import struct
import sys


def _load_hardening():
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "hardening.py")
    spec = importlib.util.spec_from_file_location("_rlingua_sandbox_hardening", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _frame(obj) -> bytes:
    data = json.dumps(obj).encode()
    return struct.pack("<I", len(data)) + data


def main() -> None:
    opts = json.loads(sys.argv[1])
    hard = _load_hardening()
    pre = {}
    try:
        pre["pdeathsig"] = {"applied": True, "detail": hard.apply_pdeathsig(opts.get("host_pid"))}
    except Exception as err:  # noqa: BLE001 - reported; the host decides
        pre["pdeathsig"] = {"applied": False, "detail": f"{type(err).__name__}: {err}"}
    as_root = os.geteuid() == 0
    host_mnt_ns = os.readlink("/proc/self/ns/mnt")  # the fs layer refuses to run in this namespace
    in_userns = False
    skip = set(opts.get("skip", ()))
    if "namespaces" in skip:
        pre["namespaces"] = pre["netns"] = {"applied": False, "detail": "skipped on request (test option)"}
    else:
        try:
            flags, detail = hard.unshare_namespaces(as_root)
            in_userns = bool(flags & hard.CLONE_NEWUSER)
            pre["namespaces"] = {"applied": True, "detail": detail}
            pre["netns"] = {"applied": True, "detail": "new network namespace (only a down loopback)"}
        except Exception as err:  # noqa: BLE001
            pre["namespaces"] = pre["netns"] = {"applied": False, "detail": f"{type(err).__name__}: {err}"}
    sys.stdout.flush()
    gate_r, gate_w = os.pipe()  # the child waits until the hello frame is out
    pid = os.fork()
    if pid:  # the parent: report the worker's pid, let go of the pipes, wait
        os.close(gate_r)
        os.write(1, _frame({"hello": 1, "pid": pid}))
        os.close(gate_w)
        for fd in (0, 1, 2):
            try:
                os.close(fd)
            except OSError:
                pass
        _, status = os.waitpid(pid, 0)
        os._exit(os.waitstatus_to_exitcode(status) & 0xFF if hasattr(os, "waitstatus_to_exitcode") else 1)
    # the child: PID 1 of the new PID namespace
    os.close(gate_w)
    while os.read(gate_r, 1):
        pass
    os.close(gate_r)
    try:
        pre["pdeathsig"] = {"applied": True, "detail": hard.apply_pdeathsig()}
    except Exception as err:  # noqa: BLE001
        pre["pdeathsig"] = {"applied": False, "detail": f"{type(err).__name__}: {err}"}
    sys.path.insert(0, opts["package_root"])
    from torchrl_rlingua.sandbox.isolation.worker import main as worker_main

    worker_main(opts, pre, in_userns, host_mnt_ns)


if __name__ == "__main__":
    main()
