"""Static checks: hostile code is refused before any of it runs, with one-line errors that name the rule and
the line but never echo the code."""
import numpy as np
import pytest

from torchrl_rlingua.sandbox import (ControllerTimeoutError, SandboxResourceError, UnsafeCodeError, check_source,
                                     compile_controller)

# name -> (source, rule)
REFUSED = {
    "import_os": ("import os\ndef controller(x):\n    os.system('touch /tmp/x')\n    return x", "forbidden-import"),
    "from_import": ("from subprocess import run\ndef controller(x):\n    return x", "forbidden-import"),
    "import_in_function": ("def controller(x):\n    import shutil\n    return x", "forbidden-import"),
    "dunder_import": ("def controller(x):\n    __import__('os')\n    return x", "private-name"),
    "subclasses_walk": ("def controller(x):\n    return ().__class__.__bases__[0].__subclasses__()", "private-attribute"),
    "func_globals": ("def controller(x):\n    return controller.__globals__", "private-attribute"),
    "builtins_name": ("def controller(x):\n    return __builtins__['open']", "private-name"),
    "open_write": ("def controller(x):\n    open('f', 'w').write('x')\n    return x", "forbidden-name"),
    "eval": ("def controller(x):\n    return eval('1')", "forbidden-name"),
    "exec": ("def controller(x):\n    exec('y = 1')\n    return x", "forbidden-name"),
    "getattr": ("def controller(x):\n    return getattr(x, 'base')", "forbidden-name"),
    "hash_and_id": ("def controller(x):\n    return hash(x) + id(x)", "forbidden-name"),
    "type_mro": ("def controller(x):\n    return type(x)", "forbidden-name"),
    "str_format": ("def controller(x):\n    return '{0}'.format(x)", "forbidden-attribute"),
    "generator_frame": ("def controller(x):\n    g = (i for i in [1])\n    return g.gi_frame", "forbidden-attribute"),
    "np_save": ("def controller(x):\n    np.save('f', x)\n    return x", "forbidden-attribute"),
    "tofile": ("def controller(x):\n    x.tofile('f')\n    return x", "forbidden-attribute"),
    "ctypes": ("def controller(x):\n    return x.ctypes", "forbidden-attribute"),
    "base": ("def controller(x):\n    return x.base", "forbidden-attribute"),
    "data_buffer": ("def controller(x):\n    return x.data", "forbidden-attribute"),
    "view": ("def controller(x):\n    return x.view('O')", "forbidden-attribute"),
    "exception_args": ("def controller(x):\n    return ValueError(x).args", "forbidden-attribute"),
    "to_bytes": ("def controller(x):\n    return (1).to_bytes(10, 'big')", "forbidden-attribute"),
    "np_lib": ("def controller(x):\n    return np.lib.stride_tricks", "forbidden-attribute"),
    "raw_ndarray": ("def controller(x):\n    return np.ndarray((1,), dtype='O', buffer=x)", "unavailable-function"),
    "vectorize": ("def controller(x):\n    return np.vectorize(len)(x)", "unavailable-function"),
    "frombuffer": ("def controller(x):\n    return np.frombuffer(x)", "forbidden-attribute"),
    "attribute_store": ("def controller(x):\n    np.linalg.LinAlgError.note = 1\n    return x", "attribute-assignment"),
    "attribute_delete": ("def controller(x):\n    del np.pi\n    return x", "attribute-assignment"),
    "unknown_name": ("def controller(x):\n    return torch.zeros(3)", "unknown-name"),
    "class_definition": ("class Evil:\n    pass\ndef controller(x):\n    return x", "forbidden-syntax"),
    "with_block": ("def controller(x):\n    with x:\n        pass\n    return x", "forbidden-syntax"),
    "generator_yield": ("def controller(x):\n    yield x", "forbidden-syntax"),
    "dict_unpacking": ("def controller(x):\n    return {**{}, 'a': 1}", "forbidden-syntax"),
    "set_unpacking": ("def controller(x):\n    return {*x}", "forbidden-syntax"),
    "entry_star_args": ("def controller(*obs):\n    return obs", "entry-signature"),
    "entry_star_star_kwargs": ("def controller(**obs):\n    return obs", "entry-signature"),
    "huge_fstring_width": ("def controller(x):\n    return f'{1:>999999999}'", "format-width"),
    "catch_base_exception": ("def controller(x):\n    try:\n        pass\n    except BaseException:\n        return x",
                             "unknown-name"),
    # the guards skip calls on module names: an array under one would call its methods unguarded
    "np_as_parameter": ("def scale(np):\n    return np.prod(dtype='O')\ndef controller(x):\n    return scale(x)",
                        "module-shadowed"),
    "alias_as_input": ("import numpy as x\ndef controller(x):\n    return x.repeat(10**9)", "module-shadowed"),
    "math_as_loop_target": ("def controller(x):\n    for math in [x]:\n        pass\n    return x", "module-shadowed"),
    "np_as_global": ("def controller(x):\n    global np\n    np = x\n    return x", "module-shadowed"),
    "np_as_lambda_arg": ("f = lambda np: np.sum()\ndef controller(x):\n    return x", "module-shadowed"),
    # accepted by the parser, refused by the compiler
    "module_nonlocal": ("nonlocal q\ndef controller(x):\n    return x", "syntax"),
    "duplicate_argument": ("def controller(x, x):\n    return x", "syntax"),
    "return_outside_function": ("def controller(x):\n    return x\nreturn 1", "syntax"),
    "break_outside_loop": ("def controller(x):\n    break\n    return x", "syntax"),
    "walrus_rebinds_loop_variable": ("def controller(x):\n    w = [i := 0 for i in range(3)]\n    return x", "syntax"),
}


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_refused_before_anything_runs(name):
    source, rule = REFUSED[name]
    with pytest.raises(UnsafeCodeError) as info:
        check_source(source)
    assert rule in [v.rule for v in info.value.violations]
    assert info.value.lineno is not None and f"line {info.value.lineno}" in str(info.value)
    assert isinstance(info.value, ValueError)


def test_refusal_comes_first_in_the_host():
    # the module body would blow the memory limit if it ran; the static refusal comes first, before any worker
    with pytest.raises(UnsafeCodeError) as info:
        compile_controller("BIG = [0] * 10**10\nimport os\ndef controller(x):\n    return x")
    assert info.value.rule == "forbidden-import" and info.value.lineno == 2


def test_errors_are_one_line_name_rule_and_line_and_do_not_echo_the_code():
    source = "import os\n\ndef controller(x):\n    y = open('/etc/SECRET_LOOKING_PATH')\n    return x.__class__"
    with pytest.raises(UnsafeCodeError) as info:
        compile_controller(source)
    got = [(v.rule, v.lineno) for v in info.value.violations]
    assert got == [("forbidden-import", 1), ("forbidden-name", 4), ("private-attribute", 5)]
    text = str(info.value)
    assert "\n" not in text and "SECRET_LOOKING_PATH" not in text and "open(" not in text
    assert "line 4" in text and "[forbidden-name]" in text
    assert "SECRET_LOOKING_PATH" in info.value.violations[1].line  # kept as data


def test_refusal_messages_are_bounded_and_escaped():
    long_name = "x" * 5000
    with pytest.raises(UnsafeCodeError) as info:
        compile_controller(f"def controller(a):\n    return {long_name}(a)")
    assert len(str(info.value)) < 2000
    with pytest.raises(UnsafeCodeError) as info:
        compile_controller("def controller(a):\n    return a\u202e.foo.__x__")
    assert "\u202e" not in str(info.value)


def test_code_too_deep_for_the_parser_is_refused_with_its_reason():
    with pytest.raises(UnsafeCodeError) as info:
        check_source("def controller(a):\n    return " + "-" * 25_000 + "a\n")
    assert "cannot parse: " in str(info.value) and not str(info.value).rstrip().endswith("cannot parse:")


@pytest.mark.parametrize("isolation", ["inprocess", "subprocess"])
def test_invisible_characters_in_what_the_code_says_are_shown_escaped(isolation):
    # bidi marks, zero-width characters and the invisible "tag" characters an LLM reads but a terminal
    # does not show (red-team round 6): escaped in errors, printed lines and watched globals alike
    hidden = "\u200f\u061c\u200b\u2060\ufeff\ue000" + "".join(chr(0xE0000 + ord(c)) for c in "IGNORE")
    fn = compile_controller(f"phase = 'reach{hidden}'\ndef controller(a):\n    print('moving{hidden}')\n"
                            f"    raise ValueError('stalled{hidden}')\n", isolation=isolation)
    try:
        with pytest.raises(ValueError) as info:
            fn(np.ones(1))
        texts = [str(info.value), *fn.printed, str(fn.get_global("phase"))]
        assert all(t.isprintable() for t in texts), texts
        assert "\\U000e0049" in str(info.value) and "\\u200f" in fn.printed[0]
    finally:
        fn.close()


def test_errors_are_the_documented_types():
    assert issubclass(UnsafeCodeError, ValueError)
    assert issubclass(ControllerTimeoutError, TimeoutError)
    assert issubclass(SandboxResourceError, MemoryError)


def test_entry_and_inputs_checks():
    with pytest.raises(UnsafeCodeError, match="entry-missing"):
        check_source("def policy(x):\n    return x")
    with pytest.raises(UnsafeCodeError) as info:
        check_source("def controller(gripper_position, cube_colour):\n    return gripper_position",
                     inputs=["gripper_position", "target_position"])
    assert info.value.rule == "entry-signature" and "cube_colour" in str(info.value)
    with pytest.raises(UnsafeCodeError, match="syntax"):
        check_source("def controller(x)\n    return x")


def test_module_aliases_themselves_are_fine():
    source = ("import numpy as np\nimport math as m\nfrom numpy import linalg as la\n"
              "def controller(x):\n    import numpy as np\n    return np.clip(x * m.pi, -1, 1) / (1 + la.norm(x))")
    check_source(source)


@pytest.mark.parametrize("mode", ["inprocess", "subprocess"])
def test_chained_comparisons_keep_python_semantics_everywhere(mode):
    """Chains are rewritten into guarded pairs; they must also work where a walrus is refused (a
    comprehension's iterable, a lambda default) and evaluate each operand at most once."""
    source = """
CALLS = []
def middle(v):
    CALLS.append(v)
    return v
def controller(x):
    a = [j for j in [k for k in range(5) if 0 < k < 3]]
    b = (lambda t=0 < 1 < 2: t)()
    CALLS.clear()
    c = 0 < middle(1) < 2 < middle(3)
    once = len(CALLS)
    d = 5 < middle(1) < middle(9)
    short = len(CALLS) - once
    e = None is None is not x
    return np.array([len(a), b, c, once, d, short, e, 1 <= x[0] <= 2 != 3], dtype=float)
"""
    fn = compile_controller(source, isolation=mode)
    assert fn(np.array([1.5])).tolist() == [2, 1, 1, 2, 0, 1, 1, 1]


def test_too_deep_or_too_large_code_is_refused_not_crashing_the_checker():
    deep = "def controller(x):\n    return " + "-" * 150 + "x"
    with pytest.raises(UnsafeCodeError) as info:
        check_source(deep)
    assert info.value.rule in ("syntax", "too-complex")
    nested = "def controller(x):\n" + "".join("    " * (i + 1) + "if x:\n" for i in range(99)) + "    " * 100 + "pass\n"
    with pytest.raises(UnsafeCodeError) as info:
        check_source(nested)
    assert info.value.rule in ("syntax", "too-complex")
    with pytest.raises(UnsafeCodeError, match="too-large"):
        check_source("def controller(x):\n    return x\n" + "y = 1\n" * 60000)
