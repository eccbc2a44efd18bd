"""Legitimate controllers behave exactly as unsandboxed, in both isolation modes; errors point at the
controller's line; the per-call overhead is measured."""
import importlib
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from torchrl_rlingua.llm import load_controller_file
from torchrl_rlingua.sandbox import (ControllerTimeoutError, SandboxResourceError, UnsafeCodeError, compile_controller)

MODES = ["inprocess", "subprocess"]

LEGIT = '''from __future__ import annotations
import math
import numpy as np
from numpy.linalg import norm

GAINS = {"xy": 1.0, "z": 0.5}
ORDER = sorted({"b": 2, "a": 1}.items())


def _clip(v, lim=0.05):
    return np.clip(v, -lim, lim)


def controller(gripper_position: np.ndarray, target_position: np.ndarray) -> np.ndarray:
    global phase
    err = target_position - gripper_position
    phase = 1 if norm(err) > 0.05 else 2
    steps = [abs(e) for e in err if e != 0]
    total = sum(steps) + math.sqrt(4.0) + len(ORDER)
    out = np.zeros(3)
    out[:2] = GAINS["xy"] * err[:2]
    out[2] += GAINS["z"] * err[2]
    pairs = list(zip(range(3), out))
    assert pairs[0][0] == 0 and (1, 2) < (1, 3) <= (1, 3) and 0 < total < 100
    label = f"{phase:d}/{total:.2f}"
    print("phase", label, "%d" % 3)
    idx = np.array([0, 1])
    out[idx] = out[idx]
    return _clip(out)
'''


@pytest.mark.parametrize("mode", MODES)
def test_legit_code_features(mode):
    fn = compile_controller(LEGIT, inputs=["gripper_position", "target_position"], isolation=mode)
    try:
        g, t = np.array([0.0, 0.0, 0.2]), np.array([0.1, -0.02, 0.1])
        out = fn(g, t)
        np.testing.assert_allclose(out, [0.05, -0.02, -0.05])
        assert out.dtype == np.float64 and fn.get_global("phase") == 1
        assert fn.printed[-1].startswith("phase 1/") and fn.input_names == ("gripper_position", "target_position")
        np.testing.assert_allclose(fn(gripper_position=t, target_position=t), np.zeros(3))
        assert fn.get_global("phase") == 2
    finally:
        fn.close()


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("module", ["reach", "push", "pick_and_place", "slide", "stack"])
def test_shipped_controllers_behave_identically_in_the_sandbox(module, mode):
    mod = importlib.import_module(f"torchrl_rlingua.controllers.panda.{module}")
    fn = load_controller_file(mod.__file__, isolation=mode)
    try:
        rng = np.random.default_rng(0)
        calls = []
        for _ in range(200):
            args = {n: rng.normal(scale=0.1, size=1 if n == "gripper_finger_distance" else 3) for n in fn.input_names}
            if "gripper_finger_distance" in args:
                args["gripper_finger_distance"] = np.abs(args["gripper_finger_distance"])
            calls.append(args)
        for args in calls[:50]:
            np.testing.assert_array_equal(fn(**args), mod.controller(**{k: v.copy() for k, v in args.items()}))
        for args, out in zip(calls, fn.call_batch(calls)):
            np.testing.assert_array_equal(out, mod.controller(**args))
    finally:
        fn.close()


def test_load_controller_file_defaults_to_the_worker_and_checks_the_header(tmp_path):
    f = tmp_path / "c.py"
    f.write_text("# rlingua-task: PandaReach\ndef controller(gripper_position, target_position):\n"
                 "    return target_position - gripper_position\n")
    fn = load_controller_file(f)
    try:
        assert fn.isolation == "subprocess" and all(v["applied"] for v in fn.layers.values())
        np.testing.assert_allclose(fn(np.zeros(3), np.ones(3)), np.ones(3))
    finally:
        fn.close()
    f.write_text("# rlingua-task: PandaReach\ndef controller(gripper_position, object_position):\n    return 0\n")
    with pytest.raises(UnsafeCodeError, match="object_position"):
        load_controller_file(f)
    f.write_text("import os\ndef controller(x):\n    return x\n")
    with pytest.raises(UnsafeCodeError):
        load_controller_file(f)


@pytest.mark.parametrize("mode", MODES)
def test_errors_name_the_controller_line_and_keep_their_type(mode):
    src = "def controller(x):\n    d = x * 2\n    return d[5]\n"
    fn = compile_controller(src, isolation=mode)
    try:
        with pytest.raises(IndexError) as info:
            fn(np.zeros(3))
        assert 'File "<llm-controller>", line 3' in str(info.value)
        assert len(str(info.value)) < 2048
    finally:
        fn.close()


@pytest.mark.parametrize("mode", MODES)
def test_time_limit_is_cpu_time_and_cannot_be_caught(mode):
    fn = compile_controller("def controller(x):\n    while True:\n        try:\n            while True:\n"
                            "                pass\n        except Exception:\n            pass\n",
                            time_limit=0.02, isolation=mode)
    try:
        c0, w0 = time.process_time(), time.perf_counter()
        with pytest.raises(ControllerTimeoutError):
            fn(1.0)
        if mode == "inprocess":
            assert time.process_time() - c0 < 2.0  # CPU seconds, whatever the load
        assert time.perf_counter() - w0 < 60.0      # wall clock: generous (load 8 on 2 cores)
        with pytest.raises(ControllerTimeoutError):  # still limited afterwards
            fn(1.0)
    finally:
        fn.close()


def test_a_legit_slow_call_is_not_cut_off_by_wall_clock_under_load():
    # ~5 ms of CPU against a 50 ms CPU limit: passes however many other processes share the CPU
    fn = compile_controller("def controller(x):\n    s = 0.0\n    for i in range(3000):\n        s = s + i * 0.5\n"
                            "    return np.array([s])\n", isolation="inprocess")
    for _ in range(20):
        fn(1.0)


def test_inprocess_works_from_any_thread():
    fn = compile_controller("def controller(x):\n    while True:\n        pass", time_limit=0.01, isolation="inprocess")
    errors = []

    def worker():
        try:
            fn(1)
        except ControllerTimeoutError as err:
            errors.append(err)

    th = threading.Thread(target=worker)
    th.start()
    th.join(30)
    assert len(errors) == 1


@pytest.mark.parametrize("mode", MODES)
def test_inputs_are_copies_and_results_are_fresh_arrays(mode):
    src = ("KEEP = []\n"
           "def controller(gripper_position, target_position):\n"
           "    gripper_position[:] = 7.0\n"
           "    KEEP.append(target_position)\n"
           "    return KEEP[0]\n")
    fn = compile_controller(src, isolation=mode)
    try:
        g, t = np.zeros(3), np.ones(3)
        out = fn(g, t)
        assert (g == 0).all() and out.base is None and not np.shares_memory(out, t)
        out[:] = 5.0
        np.testing.assert_allclose(fn(g, t), np.ones(3))  # the module's array did not change through `out`
    finally:
        fn.close()


def test_rebinding_a_primitive_name_does_not_change_the_host():
    from torchrl_rlingua.controllers.rlbench import primitives

    before = dict(vars(primitives.is_close))
    fn = compile_controller("def controller(a, b):\n    return np.array([1.0 if is_close(a, b, 0.1) else 0.0])",
                            allowed_names={"is_close": primitives.is_close}, isolation="inprocess")
    assert fn(np.zeros(3), np.zeros(3))[0] == 1.0 and dict(vars(primitives.is_close)) == before


def _per_call(fn, args, n):
    ts = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter()
        fn(*args)
        ts[i] = time.perf_counter() - t0
    return np.median(ts) * 1e6, np.percentile(ts, 90) * 1e6


def test_per_call_overhead_is_measured(capsys):
    results = {}
    for module, args in (("reach", (np.zeros(3), np.ones(3) * 0.1)),
                         ("push", (np.array([0.0, 0.0, 0.2]), np.array([0.05, 0, 0.02]), np.array([0.1, 0.1, 0.02])))):
        mod = importlib.import_module(f"torchrl_rlingua.controllers.panda.{module}")
        raw = _per_call(mod.controller, args, 2000)
        for mode in MODES:
            fn = compile_controller(Path(mod.__file__).read_text(), isolation=mode)
            try:
                fn(*args)
                results[(module, mode)] = (raw, _per_call(fn, args, 2000))
            finally:
                fn.close()
    with capsys.disabled():
        for (module, mode), (raw, boxed) in results.items():
            print(f"\n  {module:5s} {mode:10s}: median {boxed[0]:7.1f} us (p90 {boxed[1]:7.1f}), "
                  f"raw {raw[0]:5.1f} us -> overhead {boxed[0] - raw[0]:7.1f} us")
    # generous bounds: a shared, loaded machine; the figures are reported in the README
    assert all(b[0] - r[0] < 1000 for (_, m), (r, b) in results.items() if m == "inprocess")
    assert all(b[0] - r[0] < 20000 for (_, m), (r, b) in results.items() if m == "subprocess")


@pytest.mark.parametrize("mode", MODES)
def test_module_level_state_budget(mode):
    src = ("HIST = []\n"
           "def controller(x):\n"
           "    HIST.append(np.ones(200000))\n"
           "    return np.zeros(1)\n")
    fn = compile_controller(src, isolation=mode, state_bytes=8 << 20)
    try:
        with pytest.raises(SandboxResourceError, match="module-level state"):
            for _ in range(100):
                fn(1.0)
        with pytest.raises(SandboxResourceError):  # disabled from then on
            fn(1.0)
    finally:
        fn.close()


# paths found by the red team of 2026-12-24 that numpy or Python allocate on before a size check; each
# asks for ~400 MB, far above the 16 MiB per-object limit, so an unguarded path allocates instead of raising
UNCHARGED_BEFORE = {
    "numpy scalar method": "x[0].repeat(50_000_000)",
    "bytes repeated": "b'0' * 400_000_000",
    "list times a numpy integer": "[0.0] * np.uint32(50_000_000)",
    "bytes %-specs within the width limit, many": "b'%(v)999d' * 400_000 % {b'v': 7}",
    "%-specs within the width limit, many": "'%(v)999s' * 400_000 % {'v': 1}",
    "linspace of array endpoints": "np.linspace(x[0], np.ones(7000), 7000)",
    "random draws broadcast": "np.random.uniform(np.zeros((7000, 1)), np.ones(7000))",
    "arange of a 0-d array": "np.arange(np.array(50_000_000))",
    "take along an axis": "np.ones((1, 7000)).take(np.arange(7000) * 0, axis=0)",
    "clip broadcast by its bounds": "np.ones(7000).clip(np.zeros((7000, 1)), 1.0)",
    "nonzero of many dimensions": "np.nonzero((np.ones(2 ** 20) > 0).reshape((2,) * 20))",
}


@pytest.mark.parametrize("what", sorted(UNCHARGED_BEFORE))
def test_allocations_are_charged_before_they_happen(what):
    fn = compile_controller(f"def controller(x):\n    y = {UNCHARGED_BEFORE[what]}\n    return x", isolation="inprocess")
    with pytest.raises(SandboxResourceError, match="would take|memory budget"):
        fn(np.zeros(3))


def test_where_without_out_is_refused_and_with_out_is_fine():
    fn = compile_controller("def controller(x):\n    return np.divide(1.0, x, where=x != 0)", isolation="inprocess")
    with pytest.raises(TypeError, match="uninitialised"):
        fn(np.array([0.0, 2.0]))
    fn = compile_controller("def controller(x):\n    return np.divide(1.0, x, out=np.zeros_like(x), where=x != 0)",
                            isolation="inprocess")
    assert fn(np.array([0.0, 2.0])).tolist() == [0.0, 0.5]


@pytest.mark.parametrize("keep", ["KEPT[len(KEPT):] = KEPT", "KEPT.append(np.zeros(512) + len(KEPT))",
                                  "KEPT.insert(0, np.zeros(512))", "STORE[len(STORE)] = np.zeros(512)"])
def test_what_containers_keep_counts_towards_the_state_budget(keep):
    """Small values are made on uncharged fast paths; kept across calls they must still be measured."""
    src = ("KEPT = [0.0] * 1000\nSTORE = {}\n"
           "def controller(x):\n"
           "    for _ in range(200):\n"
           f"        {keep}\n"
           "    return x\n")
    fn = compile_controller(src, isolation="inprocess", state_bytes=4 << 20, time_limit=5.0)
    with pytest.raises(SandboxResourceError, match="module-level state|memory budget|would take"):
        for _ in range(200):
            fn(np.zeros(3))


@pytest.mark.parametrize("mode", MODES)
def test_strings_the_code_hands_back_cannot_drive_the_terminal(mode):
    """A ``phase`` or printed line with terminal escapes or a lone surrogate comes back escaped and printable."""
    src = ("def controller(x):\n"
           "    global phase\n"
           "    phase = '\\x1b[2J\\x1b]0;owned\\x07 \\ud800'\n"
           "    print('\\x1b[31mred\\udcff')\n"
           "    return x\n")
    fn = compile_controller(src, isolation=mode)
    try:
        fn(np.zeros(3))
        phase, printed = fn.get_global("phase"), list(fn.printed)[-1]
    finally:
        fn.close()
    assert phase == "\\x1b[2J\\x1b]0;owned\\x07 \\ud800" and phase.isprintable()
    assert printed.isprintable() and "\x1b" not in printed and "\\udcff" in printed
    phase.encode("utf-8")  # printable and encodable: the report can be written


NESTED = '''
def nest(leaf, levels=6, width=24):
    n = [leaf]
    for _ in range(levels):
        n = [n] * width  # width references to one inner list per level: width**levels leaves
    return n
'''

#: 200 dict keys, each reaching 24**4 floats through one shared tuple: printing them, or hashing them
#: again outside the dict (which keeps their hashes), walks 6.6e7 floats in one C call
ALIASED_KEYS = "k = (1.0,)\n    for _ in range(4):\n        k = (k,) * 24\n    d = {}\n    for i in range(200):\n        d[(i, k)] = i"

#: C-level work that one guarded operation would do, hidden behind shared references or one big int
#: (each would hold the host for seconds unguarded; the worker stops them only at its ~1 s CPU cap)
HIDDEN_WORK = {
    "comparing aliased nestings": "a, b = nest(0.5), nest(0.5)\n    y = a == b",
    "hashing aliased tuples": "k = (1.0,)\n    for _ in range(6):\n        k = (k,) * 24\n    y = {k: 1}",
    "sorted by aliased keys": "a, b = nest(0.5), nest(0.5)\n    y = sorted(range(8), key=lambda i: a if i % 2 else b)",
    "max by aliased keys": "a, b = nest(0.5), nest(0.5)\n    y = max(range(8), key=lambda i: a if i % 2 else b)",
    "list.sort by aliased keys": "a, b = nest(0.5), nest(0.5)\n    y = list(range(8))\n    y.sort(key=lambda i: [a, b][i % 2])",
    "membership of a long string": "y = ('x' * 1_000_000) in ['x' * 999_999 + 'y'] * 50_000",
    "list.count of a long string": "y = (['x' * 999_999 + 'y'] * 50_000).count('x' * 1_000_000)",
    "dividing an int parsed from hex": "y = int('f' * 500_000, 16) // (int('f' * 250_000, 16) + 1)",
    "divmod of an int parsed from hex": "y = divmod(int('f' * 500_000, 16), int('f' * 250_000, 16) + 1)",
    "str of a dict with aliased keys": ALIASED_KEYS + "\n    y = str(d)",
    "str of a dict's items view": ALIASED_KEYS + "\n    y = str(d.items())",
    "a set operation on key views": ALIASED_KEYS + "\n    y = d.keys() & d.keys()",
    "dict.update from an items view": ALIASED_KEYS + "\n    y = {}.update(d.items())",
    "set.union of a key view": ALIASED_KEYS + "\n    y = set().union(d.keys())",
    "set() of a list of aliased keys": ALIASED_KEYS + "\n    y = set(list(d))",
}


@pytest.mark.parametrize("what", sorted(HIDDEN_WORK))
def test_work_hidden_behind_references_or_big_ints_is_refused_before_it_runs(what):
    src = NESTED + f"\ndef controller(x):\n    {HIDDEN_WORK[what]}\n    return x\n"
    fn = compile_controller(src, isolation="inprocess", time_limit=60.0)  # only the guard may stop it
    start = time.process_time()
    with pytest.raises(SandboxResourceError, match="too expensive|repeated references|integer division|"
                                                   "very large container|hashes too many"):
        fn(np.zeros(3))
    assert time.process_time() - start < 5.0


@pytest.mark.parametrize("shown", ["nest(1.0)", "d.keys()"])
def test_printing_an_aliased_nesting_is_bounded(shown):
    src = (NESTED + f"\ndef controller(x):\n    global phase\n    {ALIASED_KEYS}\n    phase = len(f'{{{shown}}}')\n"
           "    return x\n")
    fn = compile_controller(src, isolation="inprocess", time_limit=60.0)
    start = time.process_time()
    fn(np.zeros(3))
    assert fn.get_global("phase") <= 2100 and time.process_time() - start < 5.0


@pytest.mark.parametrize("mode", MODES)
def test_small_shared_references_keys_and_int_division_still_work(mode):
    src = ('''
def controller(x):
    global phase
    grid = [[0.0] * 3] * 3
    pairs = ((1, 2),) * 3
    seen = {pairs: 1, (pairs, pairs): 2}
    order = sorted([(2, "b"), (1, "a")], key=lambda p: (p[0], p[1]))
    best = max(range(5), key=lambda i: [i % 3, -i])
    keep = [3, 1, 2]
    keep.sort(key=lambda v: -v)
    q, r = divmod(17, 5)
    phase = "grasp" if "grasp" in ["approach", "grasp"] and ["a", "b"].count("a") == 1 else "none"
    done = {"reach": 1, ("lift", 2): 0}
    done.update({"grasp": 1}.items())
    common = done.keys() & {"reach", "grasp", "place"}
    both = set(done) | set().union({"a": 1}.keys())
    text = str(done.items()) + f"{done.keys()}"
    assert common == {"reach", "grasp"} and ("lift", 2) in both and "('lift', 2)" in text
    return x + len(f"{grid}") * 0 + seen[(pairs, pairs)] + order[0][0] + best + keep[0] + 17 // 5 + q + r + (2 ** 70) % 7
''')
    fn = compile_controller(src, isolation=mode)
    try:
        np.testing.assert_allclose(fn(np.zeros(2)), np.full(2, 2 + 1 + 2 + 3 + 3 + 3 + 2 + (2 ** 70) % 7))
        assert fn.get_global("phase") == "grasp"
    finally:
        fn.close()


# the third red-team round of 2026-12-25 (``r36``-``r50`` in the corpus): each of these held or read the
# host in-process before; the guards now refuse them before the C-level work or allocation happens
REFUSED_BEFORE_THE_WORK = {
    "sorting long equal strings": "items = ['x' * 4_000_000, 'x' * 3_999_999 + 'x'] * 2_000\n    items.sort()",
    "sorted() of long equal strings": "y = sorted(['x' * 4_000_000, 'x' * 3_999_999 + 'x'] * 2_000)",
    "max of long equal strings": "y = max(['x' * 4_000_000, 'x' * 3_999_999 + 'x'] * 20_000)",
    "strip with a huge set of characters": "y = ('a' * 2_000).strip('b' * 16_000_000 + 'a')",
    "unpacking a list many times": "row = [0.0] * 1_000_000\n    y = [" + ", ".join(["*row"] * 20) + "]",
    "a numpy scalar type called on an array": "y = np.complex128(np.zeros(16_000_000, dtype=np.int8))",
    "the scalar type of a dtype called on an array": "y = np.zeros(1).dtype.type(np.zeros(16_000_000, dtype=np.int8))",
    "np.gradient of many axes": "y = np.gradient(np.ones(2 ** 21, dtype=np.int8).reshape((2,) * 21))",
    "ones_like with a positional shape": "y = np.ones_like(x, 'f8', 'K', 1, (100_000_000,))",
    "full_like with a positional shape": "y = np.full_like(x, 1.0, 'f8', 'K', 1, (100_000_000,))",
    "arange with step= as a keyword": "y = np.arange(1000, step=0.00001)",
}


@pytest.mark.parametrize("what", sorted(REFUSED_BEFORE_THE_WORK))
def test_third_round_work_and_allocations_are_refused_before_they_happen(what):
    src = f"import numpy as np\n\ndef controller(x):\n    {REFUSED_BEFORE_THE_WORK[what]}\n    return x\n"
    fn = compile_controller(src, isolation="inprocess", time_limit=60.0)  # only the guard may stop it
    start = time.process_time()
    with pytest.raises(SandboxResourceError, match="too expensive|would take|memory budget"):
        fn(np.zeros(3))
    assert time.process_time() - start < 3.0


def test_straight_line_code_is_stopped_at_its_time_limit():
    body = "\n".join(["    y = sum(r)"] * 400)  # no loop: ~10 ms of C per statement, 4 s in all
    src = f"import numpy as np\n\ndef controller(x):\n    r = range(1_000_000)\n{body}\n    return x\n"
    fn = compile_controller(src, isolation="inprocess", time_limit=0.05)
    start = time.process_time()
    with pytest.raises(ControllerTimeoutError):
        fn(np.zeros(3))
    assert time.process_time() - start < 1.0


@pytest.mark.parametrize("mode", MODES)
def test_a_caught_exception_is_a_plain_copy_and_a_limit_cannot_be_caught(mode):
    src = '''import numpy as np

def controller(x):
    global phase
    try:
        np.add(np.zeros(3), 1.5, out=np.zeros(3, dtype=np.int64))
    except TypeError as e:
        phase = str(e)[:40]
        try:
            return x + e.ufunc.nin
        except Exception:  # AttributeError: a plain TypeError has no ufunc
            pass
    try:
        y = {}["missing"]
    except KeyError as e:
        assert isinstance(e, KeyError) and str(e) == "'missing'"
    if x[0] > 0:
        try:
            while True:
                pass
        except Exception:
            return x * 0.0  # never reached: the time-out is raised again at the handler
    return x + 1.0
'''
    fn = compile_controller(src, inputs=["x"], isolation=mode)
    try:
        np.testing.assert_allclose(fn(np.zeros(2)), np.ones(2))  # e.ufunc is not there
        assert fn.get_global("phase").startswith("Cannot cast ufunc")
        with pytest.raises(ControllerTimeoutError):
            fn(np.ones(2))
    finally:
        fn.close()


@pytest.mark.parametrize("mode", MODES)
def test_numpy_scalar_types_still_work_as_types_dtypes_and_constructors(mode):
    src = '''import numpy as np

def controller(x):
    a = np.zeros(3, np.float32) + np.full(3, 1.0, np.float32)
    b = x.astype(np.float32).astype(x.dtype.type)
    ok = isinstance(x[0], np.float64) and isinstance(a[0], (np.float32, np.int8)) and a.dtype == np.float32
    c = np.float64(2.0) * np.float32(x) + x.dtype.type(1.0) + np.int64(3) + float(np.array([1, 2], np.int8).sum())
    return (b + c + a) * ok
'''
    fn = compile_controller(src, inputs=["x"], isolation=mode)
    try:
        x = np.array([0.5, 1.0, 2.0])
        np.testing.assert_allclose(fn(x), x + (2.0 * x + 1.0 + 3 + 3.0) + 1.0, rtol=1e-6)
    finally:
        fn.close()


@pytest.mark.parametrize("mode", MODES)
def test_walrus_in_chains_and_numpy_errors_behave_as_unsandboxed(mode):
    src = '''import numpy as np

def safe_solve(a, b):
    try:
        return np.linalg.solve(a, b)
    except np.linalg.LinAlgError as err:
        raise err

def controller(x):
    if 0 < (dist := np.linalg.norm(x)) < 10:
        x = x / dist
    vals = [y for v in x if 0 <= (y := 2 * v) <= 10 < 11]
    tail = [v for v in x if v < 0.5 < (w := 1.0)]  # a walrus past the first operand: evaluated eagerly
    try:
        safe_solve(np.zeros((3, 3)), x)
        solved = 0.0
    except np.linalg.LinAlgError as e:
        solved = 1.0 if isinstance(e, np.linalg.LinAlgError) and "ingular" in str(e) else -1.0
    return x * 0.0 + dist + len(vals) + solved + len(tail) * w
'''
    fn = compile_controller(src, inputs=["x"], isolation=mode)
    try:
        x = np.array([3.0, 4.0, 0.0])
        plain = {"np": np}
        exec(src, plain)  # the same code unsandboxed
        np.testing.assert_allclose(fn(x), plain["controller"](x.copy()))
        np.testing.assert_allclose(fn(x), np.full(3, 5.0 + 3 + 1.0 + 1 * 1.0))
    finally:
        fn.close()


REFUSED_IN_ROUND_FOUR = {
    "np.diff of a huge order": "y = np.diff(x, n=20_000_000)",
    "bytes.strip with a huge set": "y = (b'a' * 30_000).strip(b'b' * 16_000_000 + b'a')",
    "startswith with many long prefixes": "p = 'a' * 4_000_000 + 'c'\n    y = ('a' * 4_000_002).startswith((p,) * 60_000)",
    "a dict view operation on many items": "y = {1: 0}.keys().isdisjoint([0] * 1_000_000)",
    "a numpy call with many arguments": "t = (0,) * 2_000_000\n    y = np.atleast_1d(*t)",
    "max of many long equal strings": "big = 'y' * 16_000_000\n    y = max(*([big, big[:-1] + 'y'] * 20_000))",
    "sorting a dict's long string values": "big = 'y' * 16_000_000\n    pair = (big, big[:-1] + 'y')\n    "
                                           "y = sorted({i: pair[i % 2] for i in range(15_000)}.values())",
    "list.sort(key=None) of long strings": "big = 'y' * 16_000_000\n    z = [big, big[:-1] + 'y'] * 15_000\n    z.sort(key=None)",
    "np.polyval of two million coefficients": "y = np.polyval(np.ones(2_000_000), x)",  # a Python loop per coefficient
}


@pytest.mark.parametrize("mode", ["inprocess", "subprocess"])
def test_a_polynomial_of_a_controllers_size_evaluates_as_numpy_does(mode):
    src = "import numpy as np\n\ndef controller(x):\n    return np.polyval([0.5, -1.0, 2.0, 0.25], x)\n"
    fn = compile_controller(src, isolation=mode)
    x = np.array([0.1, -0.3, 2.0])
    np.testing.assert_allclose(fn(x), np.polyval([0.5, -1.0, 2.0, 0.25], x))


@pytest.mark.parametrize("what", sorted(REFUSED_IN_ROUND_FOUR))
def test_round_four_work_is_refused_before_it_runs(what):
    src = f"import numpy as np\n\ndef controller(x):\n    {REFUSED_IN_ROUND_FOUR[what]}\n    return x\n"
    fn = compile_controller(src, isolation="inprocess", time_limit=60.0)  # only the guard may stop it
    start = time.process_time()
    with pytest.raises((SandboxResourceError, ValueError), match="too expensive|would take|limit|larger than the axis"):
        fn(np.zeros(3))
    assert time.process_time() - start < 3.0


def test_many_bounded_operations_in_one_expression_stop_at_the_time_limit():
    terms = ", ".join(["np.linalg.eigvals(a)"] * 150)  # each within the linear-algebra estimate, 50 ms apiece
    src = f"import numpy as np\n\ndef controller(x):\n    a = np.ones((368, 368)) + np.eye(368)\n    y = [{terms}]\n    return x\n"
    fn = compile_controller(src, isolation="inprocess", time_limit=0.05)
    start = time.process_time()
    with pytest.raises(ControllerTimeoutError):
        fn(np.zeros(3))
    assert time.process_time() - start < 2.0
