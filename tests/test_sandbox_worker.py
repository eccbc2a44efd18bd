"""The worker process from the host's side: protocol errors and timeouts kill and restart it, replies and
exception text are bounded, calls batch, controllers pickle by spec, forks get their own worker."""
import multiprocessing
import os
import pickle
import time

import numpy as np
import pytest

from torchrl_rlingua.sandbox import ControllerTimeoutError, SandboxResourceError, compile_controller
from torchrl_rlingua.sandbox.isolation.protocol import ProtocolError

COUNTER = ("N = [0]\n"
           "def controller(x):\n"
           "    N[0] = N[0] + 1\n"
           "    return np.array([float(N[0])])\n")


@pytest.fixture
def raw_worker():
    fn = compile_controller(COUNTER, _worker_options={"_test_raw_exec": True, "wall_min_s": 5.0})
    yield fn
    fn.close()


def test_oversized_exception_is_bounded_and_the_pipe_stays_in_sync():
    fn = compile_controller("N = [0]\ndef controller(x):\n    N[0] = N[0] + 1\n    if N[0] % 2:\n"
                            "        raise ValueError('w' * 2700000, ['v' * 100000] * 50)\n    return np.array([N[0] * 1.0])\n")
    try:
        pid = fn.pid
        for k in range(6):
            if k % 2 == 0:
                with pytest.raises(ValueError) as info:
                    fn(1.0)
                assert len(str(info.value)) < 2048
            else:
                np.testing.assert_allclose(fn(1.0), [k + 1.0])
        assert fn.pid == pid  # the same worker answered throughout: no desynchronisation, no restart
    finally:
        fn.close()


def test_oversized_result_is_refused_by_the_worker_and_the_next_call_works():
    fn = compile_controller("N = [0]\ndef controller(x):\n    N[0] = N[0] + 1\n"
                            "    return np.full(90000, 0.123456789) if N[0] == 1 else np.ones(2)\n")
    try:
        with pytest.raises(SandboxResourceError):
            fn(1.0)
        np.testing.assert_allclose(fn(1.0), np.ones(2))
    finally:
        fn.close()


@pytest.mark.parametrize("garbage", ["huge_length", "not_json", "not_object", "truncated_then_exit"])
def test_a_bad_frame_kills_and_restarts_the_worker(raw_worker, garbage):
    fn = raw_worker
    np.testing.assert_allclose(fn(1.0), [1.0])
    np.testing.assert_allclose(fn(1.0), [2.0])
    pid = fn.pid
    payload = {
        "huge_length": "os.write(11, (2**31 - 1).to_bytes(4, 'little'))",
        "not_json": "os.write(11, (5).to_bytes(4, 'little') + b'\\xff\\xfe{{{')",
        "not_object": "os.write(11, (7).to_bytes(4, 'little') + b'[1,2,3]')",
        "truncated_then_exit": "os.write(11, (100).to_bytes(4, 'little') + b'{}'); os._exit(0)",
    }[garbage]
    with pytest.raises((ProtocolError, SandboxResourceError)):
        fn._raw_exec("import os\n" + payload + "\nimport time\nwhile True:\n    time.sleep(1)\n", cpu_budget=5.0)
    np.testing.assert_allclose(fn(1.0), [1.0])  # a fresh worker: module state started again
    assert fn.pid != pid


def test_an_unticked_cpu_loop_is_killed_by_the_host_in_cpu_time(raw_worker):
    fn = raw_worker
    t0 = time.monotonic()
    with pytest.raises(ControllerTimeoutError):
        fn._raw_exec("while True:\n    pass\n", cpu_budget=1.0)
    assert time.monotonic() - t0 < 90  # generous: the budget is CPU time, the machine may be loaded
    np.testing.assert_allclose(fn(1.0), [1.0])


def test_a_worker_that_stops_answering_is_killed_by_the_wall_clock_cap(raw_worker):
    fn = raw_worker
    t0 = time.monotonic()
    with pytest.raises(ControllerTimeoutError, match="stopped answering|time limit"):
        fn._raw_exec("import os\nos.read(10, 1)\n", cpu_budget=0.1)  # blocks forever, using no CPU
    assert time.monotonic() - t0 < 90
    np.testing.assert_allclose(fn(1.0), [1.0])


def test_module_level_cpu_bomb_ends_with_the_module_time_limit():
    t0 = time.monotonic()
    with pytest.raises(ControllerTimeoutError, match="module body"):
        compile_controller("N = 0\nwhile True:\n    N = N + 1\ndef controller(x):\n    return x\n",
                           module_time_limit=0.3, max_ticks=10 ** 12)
    assert time.monotonic() - t0 < 90


def test_worker_memory_limit_and_restart():
    fn = compile_controller("def controller(x):\n    a = np.ones(10**9)\n    return x", memory_limit_mb=256,
                            max_object_bytes=10 ** 13, call_alloc_bytes=10 ** 13)
    try:
        with pytest.raises(MemoryError):
            fn(np.ones(3))
    finally:
        fn.close()


def test_disabled_after_repeated_deaths(raw_worker):
    fn = raw_worker
    for _ in range(3):
        with pytest.raises((SandboxResourceError, ProtocolError)):
            fn._raw_exec("import os\nos._exit(1)\n")
    with pytest.raises(SandboxResourceError, match="disabled"):
        fn(1.0)


def test_disabled_after_many_deaths_between_successes(raw_worker):
    # a time-out every second call never makes three deaths in a row, but costs the host a worker each time
    fn = raw_worker
    for k in range(10):
        np.testing.assert_allclose(fn(1.0), [1.0])
        with pytest.raises((SandboxResourceError, ProtocolError)):
            fn._raw_exec("import os\nos._exit(1)\n")
        if k < 9:
            assert fn._disabled is None
    with pytest.raises(SandboxResourceError, match=r"lost 10 of 20 calls \(worker lost or time limit\); the controller is disabled"):
        fn(1.0)


LONG_LAST_CALL = ("import numpy as np\nD = np.random.uniform(-1, 1, 1_900_000)\nn = [0]\n"
                  "def controller(a):\n    n[0] = n[0] + 1\n    if n[0] % 2 == 0:\n        return a\n"
                  "    return np.sort(D, kind='heapsort')[:1] * 0 + a\n")


@pytest.mark.parametrize("isolation", ["inprocess", "subprocess"])
def test_a_call_whose_last_numpy_call_runs_long_fails_as_a_timeout(isolation):
    # each guarded operation checks the clock before it runs; one heapsort within every size limit
    # takes ~0.5 CPU s, so the call's end is checked too (red-team round 6)
    fn = compile_controller(LONG_LAST_CALL, isolation=isolation)
    try:
        with pytest.raises(ControllerTimeoutError, match="time limit"):
            fn(np.ones(1))
        np.testing.assert_allclose(fn(np.ones(1)), [1.0])  # a quick call afterwards is answered
    finally:
        fn.close()


def test_timeouts_that_the_worker_answers_count_as_lost_calls():
    fn = compile_controller(LONG_LAST_CALL)
    try:
        for k in range(2):  # timeout, success: never three in a row
            with pytest.raises(ControllerTimeoutError):
                fn(np.ones(1))
            fn(np.ones(1))
        assert fn._disabled is None and fn._total_deaths == 2
        fn._deaths = 2  # one more timeout makes three in a row
        with pytest.raises(ControllerTimeoutError):
            fn(np.ones(1))
        with pytest.raises(SandboxResourceError, match="lost 3 calls in a row.*past its time limit"):
            fn(np.ones(1))
    finally:
        fn.close()


def test_the_host_fails_a_call_the_worker_answered_after_too_much_cpu(monkeypatch):
    # the host's own reading of the worker's CPU (/proc), for a worker that would not report its overrun
    fn = compile_controller("def controller(a):\n    return a\n")
    try:
        np.testing.assert_allclose(fn(np.ones(1)), [1.0])
        def clock(after):  # /proc as the host would read it: 10.0 CPU s before the call, ``after`` since
            readings = [10.0]
            return lambda: readings.pop() if readings else after

        fn._cpu_mark = None  # no reading left from the last call: the host reads before this one
        monkeypatch.setattr(fn, "_cpu_seconds", clock(10.5))
        with pytest.raises(ControllerTimeoutError, match=r"used 0.50 CPU s in its worker, past its 0.05 s time limit"):
            fn(np.ones(1))
        fn._cpu_mark = None
        monkeypatch.setattr(fn, "_cpu_seconds", clock(10.01))
        np.testing.assert_allclose(fn(np.ones(1)), [1.0])
    finally:
        fn.close()


def test_call_batch_matches_single_calls_and_reports_errors_per_item():
    fn = compile_controller("def controller(a, b):\n    if a[0] < 0:\n        raise ValueError('neg')\n"
                            "    return b - a\n")
    try:
        calls = [{"a": np.array([float(i), 0.0]), "b": np.ones(2)} for i in (-1, 0, 1, 2)]
        outs = fn.call_batch(calls)
        assert isinstance(outs[0], ValueError) and "neg" in str(outs[0])
        for c, o in zip(calls[1:], outs[1:]):
            np.testing.assert_allclose(o, fn(**c))
    finally:
        fn.close()


def test_an_entry_without_inputs_runs_in_the_worker():
    fn = compile_controller("import numpy as np\ndef controller():\n    return np.full(3, 0.5)\n")
    try:
        assert fn.input_names == ()
        np.testing.assert_allclose(fn(), [0.5, 0.5, 0.5])
        np.testing.assert_allclose(fn.call_batch([{}, {}])[1], [0.5, 0.5, 0.5])
    finally:
        fn.close()


def test_controller_module_uses_one_round_trip_per_batch():
    import torch
    from tensordict import TensorDict

    from torchrl_rlingua.controllers import ControllerModule
    from torchrl_rlingua.envs import PANDA_ACTION_LAYOUTS, PANDA_OBSERVATION_LAYOUTS

    fn = compile_controller("def controller(gripper_position, target_position):\n"
                            "    return target_position - gripper_position\n")
    seen = []
    real = fn.call_batch
    fn.call_batch = lambda calls: seen.append(len(calls)) or real(calls)
    try:
        td = TensorDict(observation=torch.rand(5, 6), desired_goal=torch.rand(5, 3), batch_size=[5])
        keep = td.clone()
        out = ControllerModule(fn, PANDA_OBSERVATION_LAYOUTS["PandaReach"], PANDA_ACTION_LAYOUTS["PandaReach"])(td)
        assert seen == [5] and out["controller_ok"].all()
        assert torch.equal(out["observation"], keep["observation"])
    finally:
        fn.close()


def _child_calls(payload, q):
    fn = pickle.loads(payload)
    q.put((fn(np.zeros(2), np.ones(2)).tolist(), fn.pid, os.getpid()))
    fn.close()


def test_pickles_by_spec_and_starts_its_own_worker_in_another_process():
    fn = compile_controller("def controller(gripper_position, target_position):\n"
                            "    return target_position - gripper_position\n")
    try:
        payload = pickle.dumps(fn)
        assert b"target_position - gripper_position" in payload and len(payload) < 10000
        ctx = multiprocessing.get_context("spawn")
        q = ctx.Queue()
        p = ctx.Process(target=_child_calls, args=(payload, q))
        p.start()
        result, child_worker, child_pid = q.get(timeout=120)
        p.join(60)
        assert result == [1.0, 1.0] and child_worker != fn.pid and child_pid != os.getpid()
        clone = pickle.loads(payload)
        np.testing.assert_allclose(clone(np.zeros(2), np.ones(2)), [1.0, 1.0])
        assert clone.pid != fn.pid
        clone.close()
    finally:
        fn.close()


def test_a_forked_copy_starts_its_own_worker():
    fn = compile_controller(COUNTER)
    try:
        np.testing.assert_allclose(fn(1.0), [1.0])
        r, w = os.pipe()
        pid = os.fork()
        if pid == 0:  # the child: must not talk to the parent's worker
            try:
                out = fn(1.0)
                os.write(w, b"ok" if out[0] == 1.0 else b"shared")
            finally:
                os._exit(0)
        os.close(w)
        got = os.read(r, 10)
        os.waitpid(pid, 0)
        assert got == b"ok"
        np.testing.assert_allclose(fn(1.0), [2.0])  # the parent's worker kept its own state
    finally:
        fn.close()


def test_printed_lines_and_watched_globals_come_back_bounded():
    fn = compile_controller("def controller(x):\n    global phase, big\n    phase = 3\n    big = 'b' * 100000\n"
                            "    for i in range(100):\n        print('line', i, 'x' * 5000)\n    return x\n")
    try:
        fn(np.zeros(1))
        assert fn.get_global("phase") == 3 and fn.get_global("big") is None
        assert 0 < len(fn.printed) <= 50 and all(len(p) <= 300 for p in fn.printed)
    finally:
        fn.close()


def test_the_worker_imports_the_primitives_without_torch():
    """The code-template primitives reach the worker by import path; importing them must not drag torch,
    tensordict or the simulators into the worker (seconds per start, and a wider surface for hostile code)."""
    import subprocess
    import sys

    from torchrl_rlingua.llm.primitives import available_primitives
    from torchrl_rlingua.sandbox.api import split_allowed_names

    _, paths, _ = split_allowed_names(available_primitives())
    modules = sorted({p.partition(":")[0] for p in paths.values()})
    probe = ("import importlib, sys\n"
             f"for m in {modules!r}: importlib.import_module(m)\n"
             "print(sorted({m.split('.')[0] for m in sys.modules} & "
             "{'torch', 'tensordict', 'torchrl', 'gymnasium', 'robosuite', 'mujoco', 'pybullet'}))\n")
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = subprocess.run([sys.executable, "-I", "-c", f"import sys; sys.path.insert(0, {root!r})\n" + probe],
                         capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", out
    fn = compile_controller("def controller(a, b):\n    return np.array([float(is_close(a, b, 0.1))])\n",
                            allowed_names=available_primitives())
    try:
        assert fn(np.zeros(3), np.zeros(3))[0] == 1.0
        try:
            maps = open(f"/proc/{fn.pid}/maps").read()
        except OSError:
            maps = ""  # not readable as this user: the import probe above is the check
        assert "libtorch" not in maps
    finally:
        fn.close()
