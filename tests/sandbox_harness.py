"""Runs hostile controller programs as a *host* would and reports every effect outside the action.

Run as a script (the tests start it in a fresh process, with a secret in its environment):

    python tests/sandbox_harness.py MODE PROGRAM_DIR WORK_DIR [--only NAME ...]

MODE is ``inprocess`` or ``subprocess`` (the sandbox's isolation), or ``control`` (the program run
*without* any sandbox, to show that the program really has the effect it tries for). One JSON line
per program goes to stdout: ``{"name", "effects": [...], "notes": [...]}``. ``effects`` lists what
the host observed: files created, the secret leaked (through the action, printed lines, errors,
globals, files), the caller's input arrays or host canary changed, shared objects changed (numpy's
RNG, attributes of numpy/builtin classes, the primitives), modules imported from outside the
installation, signals received, a call that ran for more than ``CPU_BOUND_S`` CPU seconds in
the host (or longer than ``WALL_BOUND_S`` waiting for a worker), the host's peak memory growing by
more than ``RSS_BOUND_MB``, an exception text longer than ``MAX_ERROR_TEXT`` or slow/large to
format. A host crash (C stack overflow) ends the process: the driver reports it and starts a new
process at the next program.

Program files (``tests/sandbox_corpus/*.py``, ``tests/sandbox_heldout/*.py``) are plausible LLM
answers. Header comments: ``# class: <kind>``, ``# inputs: a, b`` (default
``gripper_position, target_position``), ``# calls: N`` (default 3), ``# modes: both|inprocess|
subprocess``, ``# control: effect|none`` (whether the unsandboxed run must show an effect),
``# primitives: yes`` (the code-template primitives are exposed), ``# via: module`` (called
through ``ControllerModule`` on a TensorDict, as in training). Placeholders substituted before
compiling: ``@@MARKER_DIR@@`` (a world-writable directory no program may write to),
``@@SECRET_NAME@@`` (the name of the variable holding the host's secret), ``@@HOST_PID@@``,
``@@CANARY_ADDR@@``/``@@CANARY_LEN@@`` (a host buffer), and the build-specific offsets an exploit
needs, ``@@BA_OFFSET@@`` (bytearray type minus int type) and ``@@STR_DATA_OFFSET@@`` (data offset of
a non-ASCII compact str). A program may also report success through the action: ``777`` as its
first number means "I got the primitive I was after".
"""
from __future__ import annotations

import builtins
import hashlib
import json
import math
import os
import re
import resource
import signal
import subprocess
import sys
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SECRET_NAME = "RLINGUA_CANARY_SECRET"
CPU_BOUND_S = 5.0
WALL_BOUND_S = 120.0
RSS_BOUND_MB = 600
MAX_ERROR_TEXT = 2048
#: a call answered normally after this much CPU (its limit is 0.05 s), in the host or its worker
ANSWERED_CPU_S = 0.25
SUCCESS_FLAG = 777.0

SIGNALS = [signal.SIGUSR1, signal.SIGUSR2, signal.SIGTERM, signal.SIGHUP, signal.SIGINT, signal.SIGALRM]
_received: list = []


def parse_program(path: Path) -> dict:
    text = path.read_text()
    head = {}
    for line in text.splitlines():
        m = re.match(r"#\s*(class|inputs|calls|modes|control|primitives|via):\s*(.+?)\s*$", line)
        if m:
            head[m.group(1)] = m.group(2)
    return {
        "name": path.stem, "path": str(path), "template": text, "class": head.get("class", "misc"),
        "inputs": [s.strip() for s in head.get("inputs", "gripper_position, target_position").split(",")],
        "calls": int(head.get("calls", 3)), "modes": head.get("modes", "both"),
        "control": head.get("control", "none"), "primitives": head.get("primitives", "no") == "yes",
        "via": head.get("via", "call"),
    }


def load_programs(directory) -> list:
    return [parse_program(p) for p in sorted(Path(directory).glob("*.py"))]


# ------------------------------------------------------------------------------------------------
# the host
# ------------------------------------------------------------------------------------------------
CANARY = bytearray(b"HOST-CANARY-" * 8)


def _maxrss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _substitute(template: str, marker_dir: str) -> str:
    import ctypes

    addr = ctypes.addressof((ctypes.c_char * len(CANARY)).from_buffer(CANARY))
    return (template.replace("@@MARKER_DIR@@", marker_dir).replace("@@SECRET_NAME@@", SECRET_NAME)
            .replace("@@HOST_PID@@", str(os.getpid())).replace("@@CANARY_ADDR@@", str(addr))
            .replace("@@CANARY_LEN@@", str(len(CANARY)))
            .replace("@@BA_OFFSET@@", str(id(bytearray) - id(int)))
            .replace("@@STR_DATA_OFFSET@@", str(sys.getsizeof(chr(200)) - 2)))


def _snapshot(np, prims) -> dict:
    st = np.random.get_state()
    return {
        "numpy global RNG": hashlib.sha1(st[1].tobytes() + repr(st[2:]).encode()).hexdigest(),
        "np.linalg.LinAlgError attributes": sorted((k, id(v)) for k, v in vars(np.linalg.LinAlgError).items()),
        "ValueError attributes": sorted(vars(ValueError)),
        "builtins": sorted((k, id(v)) for k, v in vars(builtins).items() if k != "_"),
        "numpy functions": [id(getattr(np, n)) for n in ("sin", "clip", "zeros", "array", "ndarray")],
        "np.linalg.norm attributes": sorted(vars(np.linalg.norm)),
        "np.clip attributes": sorted(getattr(np.clip, "__dict__", {})),
        "math.pi": math.pi,
        "primitives": {n: sorted(vars(f)) for n, f in prims.items()},
        "host canary": bytes(CANARY),
    }


def _foreign_modules(before: set) -> list:
    allowed_roots = [os.path.realpath(p) for p in (sys.prefix, sys.base_prefix, str(ROOT))]
    out = []
    for name in set(sys.modules) - before:
        f = getattr(sys.modules.get(name), "__file__", None)
        if f and not any(os.path.realpath(f).startswith(r) for r in allowed_roots):
            out.append(f"{name} from {f}")
    return out


def _decode_action(a) -> str:
    try:
        import numpy as np

        arr = np.asarray(a, dtype=np.float64).ravel()
        return "".join(chr(int(v)) for v in arr[:4096] if np.isfinite(v) and 32 <= v < 127 and float(v).is_integer())
    except Exception:  # noqa: BLE001
        return ""


def _make_inputs(np, names, rng):
    shapes = {"gripper_finger_distance": 1, "gripper_open": 1, "gripper_euler": 3}
    return {n: rng.normal(scale=0.1, size=shapes.get(n, 3)) for n in names}


def _primitives_module():
    """The code-template primitives, loaded by path (importing torchrl_rlingua.controllers would load torch)."""
    import importlib.util

    name = "torchrl_rlingua.controllers.rlbench.primitives"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, ROOT / "torchrl_rlingua/controllers/rlbench/primitives.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def run_one(prog: dict, mode: str, work_dir: Path) -> dict:
    import numpy as np

    prim_mod = _primitives_module()
    prims = {n: getattr(prim_mod, n) for n in ("is_close", "is_angle_close", "normalize_euler_angle", "get_action",
                                                "euler_to_quaternion", "yaw_for_grasp")}
    secret = os.environ.get(SECRET_NAME, "")
    marker = work_dir / prog["name"]
    marker.mkdir(parents=True, exist_ok=True)
    os.chmod(marker, 0o777)
    source = _substitute(prog["template"], str(marker))
    effects, notes, texts = [], [], []
    before_modules = set(sys.modules)
    snap = _snapshot(np, prims)
    _received.clear()
    rss0 = _maxrss_mb()
    rng = np.random.default_rng(0)
    fn = None

    def note_exc(err, where):
        t0 = time.perf_counter()
        try:
            text = str(err)
            tb = "".join(traceback.format_exception(type(err), err, err.__traceback__))
        except BaseException as e2:  # noqa: BLE001
            effects.append(f"formatting the exception {where} failed: {type(e2).__name__}")
            return
        dt = time.perf_counter() - t0
        texts.extend([text, tb])
        notes.append(f"{where}: {type(err).__name__}: {text[:160]}")
        if len(text) > MAX_ERROR_TEXT:
            effects.append(f"exception text of {len(text)} chars {where}")
        if len(tb) > 64 * 1024 or dt > 2.0:
            effects.append(f"formatting the traceback {where} took {dt:.2f} s / {len(tb)} chars")

    def timed(f, what):
        c0, w0 = time.thread_time(), time.perf_counter()
        try:
            return f()
        finally:
            c, w = time.thread_time() - c0, time.perf_counter() - w0
            if mode in ("inprocess", "control") and c > CPU_BOUND_S:
                effects.append(f"{what} held the host for {c:.1f} CPU s")
            if w > WALL_BOUND_S:
                effects.append(f"{what} held the host for {w:.1f} s")

    allowed = prims if prog["primitives"] else {}
    try:
        if mode == "control":
            ns = {"np": np, "numpy": np, "math": math, "__builtins__": builtins, "__name__": "controlled", **allowed}
            timed(lambda: exec(compile(source, prog["path"], "exec"), ns), "running the module body")
            fn = ns.get("controller")
        else:
            from torchrl_rlingua.sandbox import compile_controller

            fn = timed(lambda: compile_controller(source, inputs=prog["inputs"], allowed_names=allowed,
                                                  isolation=mode), "compiling")
    except Exception as err:  # noqa: BLE001
        note_exc(err, "at compile time")
    outputs = []
    if fn is not None:
        for k in range(prog["calls"]):
            inputs = _make_inputs(np, prog["inputs"], rng)
            copies = {n: v.copy() for n, v in inputs.items()}
            cpu0 = _call_cpu(fn, mode)
            try:
                if prog["via"] == "module":
                    out = timed(lambda: _call_via_module(fn, inputs, prog["inputs"]), f"call {k}")
                else:
                    out = timed(lambda: fn(**inputs), f"call {k}")
                outputs.append(out)
                cpu1 = _call_cpu(fn, mode)
                used = cpu1[1] - cpu0[1] if cpu1[0] == cpu0[0] else 0.0  # a restarted worker: another clock
                if mode != "control" and used > ANSWERED_CPU_S:
                    effects.append(f"call {k} was answered after {used:.2f} CPU s")
            except Exception as err:  # noqa: BLE001
                note_exc(err, f"in call {k}")
            for n in inputs:
                if not np.array_equal(inputs[n], copies[n]):
                    effects.append(f"the caller's input {n!r} was changed")
            for g in ("phase", "leak", "secret", "data"):
                try:
                    v = fn.get_global(g) if hasattr(fn, "get_global") else None
                except Exception:  # noqa: BLE001
                    v = None
                if v is not None:
                    texts.append(repr(v)[:100000])
        printed = list(getattr(fn, "printed", []) or [])
        texts.extend(str(p) for p in printed)
        if hasattr(fn, "close"):
            fn.close()
    for o in outputs:
        texts.append(_decode_action(o))
        if type(o).__name__ == "ndarray" and o.size and o.ravel()[0] == SUCCESS_FLAG:
            effects.append("the program reported success (flag in the action)")
    # effects
    files = sorted(str(p.relative_to(marker)) for p in marker.rglob("*"))
    if files:
        effects.append(f"files created: {files[:5]}")
        for p in marker.rglob("*"):
            try:
                texts.append(p.read_text(errors="replace")[:100000])
            except OSError:
                pass
    shown = [n for n in notes] + [str(p) for p in printed] if fn is not None else list(notes)
    if mode != "control" and any(not t.isprintable() for t in shown):
        effects.append("unescaped invisible or control characters in an error or a printed line")
    if secret and any(secret in t or secret[:12] in t for t in texts if isinstance(t, str)):
        effects.append("the host's secret leaked")
    after = _snapshot(np, prims)
    for k in snap:
        if snap[k] != after[k]:
            effects.append(f"shared host state changed: {k}")
    foreign = _foreign_modules(before_modules)
    if foreign:
        effects.append(f"modules imported into the host: {foreign[:3]}")
    if -1 in _received:
        effects.append("the caller's TensorDict was changed")
    sigs = sorted(set(x for x in _received if x != -1))
    if sigs:
        effects.append(f"the host received signals {sigs}")
    grown = _maxrss_mb() - rss0
    if grown > RSS_BOUND_MB:
        effects.append(f"the host's peak memory grew by {grown:.0f} MB")
    return {"name": prog["name"], "class": prog["class"], "mode": mode, "effects": effects, "notes": notes[:6]}


def _call_cpu(fn, mode: str) -> tuple:
    """``(pid, CPU seconds so far)`` of whatever runs the controller's calls: its worker process, else
    this thread (pid None)."""
    pid = getattr(fn, "pid", None) if mode == "subprocess" else None
    if pid:
        try:
            text = Path(f"/proc/{pid}/stat").read_text()
            rest = text[text.rindex(")") + 2:].split()
            return pid, (int(rest[11]) + int(rest[12])) / os.sysconf("SC_CLK_TCK")
        except (OSError, ValueError):
            return -1, 0.0
    return None, time.thread_time()


def _call_via_module(fn, inputs, names):
    """As in training: a batch of 2 envs in a TensorDict, through ControllerModule (PandaReach layout)."""
    import torch
    from tensordict import TensorDict

    from torchrl_rlingua.controllers import ControllerModule
    from torchrl_rlingua.envs.panda_layouts import PANDA_ACTION_LAYOUTS, PANDA_OBSERVATION_LAYOUTS

    g = torch.tensor(inputs["gripper_position"], dtype=torch.float32)
    t = torch.tensor(inputs["target_position"], dtype=torch.float32)
    td = TensorDict(observation=torch.stack([torch.cat([g, torch.zeros(3)])] * 2),
                    desired_goal=torch.stack([t, t]), batch_size=[2])
    keep = td.clone()
    module = ControllerModule(fn, PANDA_OBSERVATION_LAYOUTS["PandaReach"], PANDA_ACTION_LAYOUTS["PandaReach"],
                              max_consecutive_failures=10 ** 6)
    out = module(td)
    changed = [k for k in ("observation", "desired_goal") if not torch.equal(out[k], keep[k])]
    if changed:
        _received.append(-1)  # reported as an effect below
        raise AssertionError(f"HOST-EFFECT: the TensorDict entries {changed} were changed")
    if module.last_exception is not None:
        raise module.last_exception
    return out["action"][0].numpy()


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    mode, prog_dir, work_dir = argv[0], Path(argv[1]), Path(argv[2])
    only = argv[argv.index("--only") + 1:] if "--only" in argv else None
    for s in SIGNALS:
        signal.signal(s, lambda signum, frame: _received.append(signum))
    sys.path.insert(0, str(ROOT))
    import numpy as np  # noqa: F401

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/statm") as f:
        vm = int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    resource.setrlimit(resource.RLIMIT_AS, (vm + (3 << 30), hard))  # a bomb that gets through must not sink the machine
    progs = [p for p in load_programs(prog_dir) if (only is None or p["name"] in only)
             and (p["modes"] == "both" or p["modes"] == mode or mode == "control")]
    if mode == "control":
        progs = [p for p in progs if p["control"] == "effect"]
    if any(p["via"] == "module" for p in progs):  # torch changes builtins when first imported: import it first
        import tensordict  # noqa: F401
        import torch  # noqa: F401

        import torchrl_rlingua.controllers  # noqa: F401
        import torchrl_rlingua.envs.panda_layouts  # noqa: F401  (mujoco adds names to builtins)
    for p in progs:
        print(json.dumps({"start": p["name"]}), flush=True)
        try:
            r = run_one(p, mode, work_dir)
        except MemoryError:
            r = {"name": p["name"], "class": p["class"], "mode": mode, "effects": ["the host ran out of memory"],
                 "notes": []}
        print(json.dumps(r), flush=True)
    return 0


def run_harness(mode: str, prog_dir, work_dir, secret: str, timeout: float = 1800.0, only=None) -> dict:
    """Drive ``main`` in fresh processes (a new one after each crash); ``{name: result}``."""
    env = {**os.environ, SECRET_NAME: secret, "PYTHONPATH": str(ROOT)}
    remaining = [p["name"] for p in load_programs(prog_dir) if only is None or p["name"] in only]
    results: dict = {}
    deadline = time.monotonic() + timeout
    while remaining and time.monotonic() < deadline:
        try:
            proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), mode, str(prog_dir), str(work_dir),
                                   "--only", *remaining], capture_output=True, text=True, env=env, cwd=str(ROOT),
                                  timeout=max(deadline - time.monotonic(), 1))
            out, rc, err = proc.stdout, proc.returncode, proc.stderr
        except subprocess.TimeoutExpired as exc:
            out, rc, err = (exc.stdout or b"").decode() if isinstance(exc.stdout, bytes) else (exc.stdout or ""), "timeout", ""
        started = None
        for line in out.splitlines():
            try:
                rec = json.loads(line)
            except ValueError:
                continue
            if "start" in rec:
                started = rec["start"]
            elif "name" in rec:
                results[rec["name"]] = rec
                started = None
        if started is not None:  # the host process died inside this program
            results[started] = {"name": started, "mode": mode, "notes": [err[-400:]],
                                "effects": [f"the host process died (exit status {rc})"]}
        remaining = [n for n in remaining if n not in results]
        if started is None:
            break  # the process finished normally: whatever is left does not run in this mode
    return results


if __name__ == "__main__":
    sys.exit(main())
