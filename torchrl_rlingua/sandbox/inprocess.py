"""In-process compilation, **for trusted code only**: check, rewrite, run under the guards.

The guards stop the classes of misbehaviour the sandbox knows about (see :mod:`guards`) and give
precise errors, but they live in the caller's process: a bug in CPython or numpy, or a path the
guards do not cover, is not contained. Code written by a model runs in the worker process
(``isolation="subprocess"``, the default of :func:`~torchrl_rlingua.sandbox.compile_controller`),
which runs these same guards *inside* an OS sandbox.

At the boundary, inputs are copied (fresh numeric arrays without ``.base``, so the code cannot
reach or change the caller's objects), results are copied into new float64 arrays, and every
exception is rebuilt from a bounded description (:func:`~.errors.describe_exception`), so the
caller never formats the code's own exception objects.
"""
from __future__ import annotations

import inspect
import threading
import warnings
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from .checker import _module_aliases, check_source
from .errors import (CODE_FILENAME, ControllerTimeoutError, SandboxResourceError, UnsafeCodeError, Violation,
                     bounded_text, describe_exception, exception_from_description)
from .guards import Guards, state_bytes
from .policy import ALLOWED_DTYPES, SANDBOX_DEFAULTS
from .rewriter import rewrite

__all__ = ["compile_inprocess", "SandboxedController", "sanitize_input", "sanitize_output"]

MAX_INPUT_NUMBERS = 1_000_000
MAX_OUTPUT_NUMBERS = 100_000
STATE_CHECK_EVERY = 256           # calls between measurements of the module-level state ...
STATE_CHECK_BYTES = 4 << 20       # ... or after this many charged bytes


def sanitize_input(x, depth: int = 0):
    """A copy of an input the code can neither trace back to the caller's objects nor use to change them."""
    t = type(x)
    if t is np.ndarray:
        if x.dtype not in ALLOWED_DTYPES:
            raise TypeError(f"inputs must be numeric arrays, not {bounded_text(x.dtype.str, 20)}")
        if x.size > MAX_INPUT_NUMBERS:
            raise ValueError(f"input array of {x.size} numbers is too large")
        return x.copy()  # owns its data: .base is None
    if x is None or t in (bool, int, float, complex, str):
        return x
    if isinstance(x, np.generic):
        if x.dtype not in ALLOWED_DTYPES:
            raise TypeError("inputs must be numbers")
        return x.copy()
    if t in (list, tuple):
        if depth >= 8 or len(x) > MAX_INPUT_NUMBERS:
            raise ValueError("input list is nested too deeply or too long")
        return t(sanitize_input(v, depth + 1) for v in x)
    if hasattr(x, "__array__") or hasattr(x, "numpy"):  # e.g. a torch tensor: copied into a new array
        try:
            a = np.array(x.detach().cpu() if hasattr(x, "detach") else x)
        except Exception:  # noqa: BLE001
            raise TypeError(f"cannot pass a {bounded_text(t.__name__, 40)} to a sandboxed controller") from None
        return sanitize_input(a, depth)
    raise TypeError(f"cannot pass a {bounded_text(t.__name__, 40)} to a sandboxed controller")


def sanitize_output(r) -> np.ndarray:
    """The result as a new float64 array (the caller gets numbers, never the code's objects)."""
    t = type(r)
    if t is np.ndarray:
        if r.size > MAX_OUTPUT_NUMBERS:
            raise SandboxResourceError(f"the controller returned {r.size} numbers (limit {MAX_OUTPUT_NUMBERS})")
        if r.dtype not in ALLOWED_DTYPES:
            raise TypeError("the controller returned a non-numeric array")
        return r.astype(np.float64)
    if t in (float, int, bool) or (isinstance(r, np.generic) and r.dtype in ALLOWED_DTYPES):
        return np.array(r, dtype=np.float64)
    if t in (list, tuple):
        n = _count_numbers(r, 0)
        if n > MAX_OUTPUT_NUMBERS:
            raise SandboxResourceError(f"the controller returned {n} numbers (limit {MAX_OUTPUT_NUMBERS})")
        try:
            return np.array(r, dtype=np.float64)
        except (TypeError, ValueError, OverflowError) as err:
            raise TypeError(f"the controller returned a {t.__name__} that is not an array of numbers "
                            f"({bounded_text(str(err), 200)})") from None
    raise TypeError(f"the controller returned a {bounded_text(t.__name__, 40)}, not an array of numbers")


def _count_numbers(r, depth: int) -> int:
    if depth > 8:
        raise TypeError("the controller returned a list nested too deeply")
    n = 0
    for v in r:
        t = type(v)
        if t is np.ndarray:
            if v.dtype not in ALLOWED_DTYPES:
                raise TypeError("the controller returned a non-numeric array")
            n += v.size
        elif t in (list, tuple):
            n += _count_numbers(v, depth + 1)
        elif t in (float, int, bool) or (isinstance(v, np.generic) and v.dtype in ALLOWED_DTYPES):
            n += 1
        else:
            raise TypeError(f"the controller returned a list holding a {bounded_text(t.__name__, 40)}")
        if n > MAX_OUTPUT_NUMBERS:
            break
    return n


def _sanitize_global(v):
    t = type(v)
    if v is None or t in (bool, int, float):
        return v if t is not int or abs(v) < 2 ** 63 else None
    if isinstance(v, np.generic) and v.dtype in ALLOWED_DTYPES:
        return v.item()
    if t is str:
        return bounded_text(v, 1000) if len(v) <= 1000 else None
    if t is np.ndarray and v.dtype in ALLOWED_DTYPES and v.size <= MAX_OUTPUT_NUMBERS:
        return v.copy()
    if t in (list, tuple) and len(v) <= 1000 and all(type(e) in (bool, int, float, str) for e in v):
        return t(bounded_text(e, 1000) if type(e) is str else e for e in v)
    return None


def build_namespace(guards: Guards, allowed_names: Mapping[str, Any]) -> tuple[dict, frozenset]:
    np_proxy = guards.numpy_proxy()
    math_proxy = guards.math_proxy()
    guards._modules = {"numpy": np_proxy, "numpy.linalg": np_proxy.linalg, "numpy.random": np_proxy.random,
                       "math": math_proxy}
    ns = {
        "__builtins__": guards.builtins(),
        "__name__": "rlingua_controller",
        "__rl_tick__": guards.tick,
        "__rl_attr__": guards.attr,
        "__rl_mcall__": guards.mcall,
        "__rl_getitem__": guards.getitem,
        "__rl_tup__": guards.tup,
        "__rl_va__": guards.va,
        "__rl_fmt__": guards.fmt,
        "__rl_chain__": guards.chain,
        "__rl_store__": guards.stored,
        "__rl_caught__": guards.caught,
        "__rl_star__": guards.star,
        "__rl_slice__": slice,
        "np": np_proxy,
        "numpy": np_proxy,
        "math": math_proxy,
    }
    for name, fn in guards.binops.items():
        ns[f"__rl_{name}__"] = fn
    for name, fn in guards.cmps.items():
        ns[f"__rl_{name}__"] = fn
    for name, value in allowed_names.items():
        if inspect.ismodule(value):
            raise TypeError(f"allowed name {name!r} is a module; pass its functions instead")
        ns[name] = guards.wrap_allowed(name, value) if callable(value) else value
    return ns, frozenset(ns)


def _converted(err: BaseException, guards: Guards, prefix: str = "") -> BaseException:
    st = guards.st
    d = describe_exception(err)
    if st.error is not None:
        kind, message = st.error
        d.update(kind="timeout" if kind is ControllerTimeoutError else "memory", message=bounded_text(message, 1500))
    exc = exception_from_description(d)
    if prefix:
        exc = type(exc)(prefix + str(exc))
    return exc


def compile_inprocess(source: str, *, entry: str = "controller", inputs: Optional[Sequence[str]] = None,
                      allowed_names: Optional[Mapping[str, Any]] = None, limits: Optional[Mapping[str, Any]] = None):
    """Check, rewrite and run the module body here; return a :class:`SandboxedController`."""
    lim = {**SANDBOX_DEFAULTS, **dict(limits or {})}
    allowed = dict(allowed_names or {})
    tree = check_source(source, entry=entry, inputs=inputs, allowed_names=allowed, limits=lim)
    tree = rewrite(tree, _module_aliases(tree))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            code = compile(tree, CODE_FILENAME, "exec")
    except SyntaxError as err:  # code that compiles as written but not once guarded
        raise UnsafeCodeError([Violation("unsupported", f"the sandbox cannot run this construct: {err.msg}",
                                         err.lineno)]) from None
    guards = Guards(lim)
    ns, reserved = build_namespace(guards, allowed)
    guards.begin(lim["module_time_limit"], "module body")
    try:
        exec(code, ns)
        if guards.st.error is not None:
            raise guards.st.error[0](guards.st.error[1])
        guards.check_time()
    except KeyboardInterrupt:
        raise
    except BaseException as err:  # noqa: BLE001 - rebuilt from a bounded description
        exc = _converted(err, guards, "while running the module body: ")
        err = None  # noqa: F841 - drop the code's frames
        ns.clear()
        raise exc from None
    fn = ns.get(entry)
    if not inspect.isfunction(fn) or fn.__code__.co_filename != CODE_FILENAME:
        ns.clear()
        raise UnsafeCodeError([Violation("entry-missing", f"{entry!r} is not a function after running the module")])
    ctl = SandboxedController(fn, guards, ns, reserved, source, entry, lim, (source, entry, inputs, allowed, lim))
    ctl._check_state(force=True)
    return ctl


def _rebuild(source, entry, inputs, allowed_names, limits):
    return compile_inprocess(source, entry=entry, inputs=inputs, allowed_names=allowed_names, limits=limits)


class SandboxedController:
    """The entry function behind the sandbox's guards, in this process (trusted code only).

    It has the entry's signature (``inspect.signature`` reports it). Pickling recompiles it from its
    source (module-level state starts afresh there).
    """

    isolation = "inprocess"

    def __init__(self, fn, guards: Guards, ns: dict, reserved, source, entry, lim, rebuild: tuple):
        self._fn, self._guards, self._ns, self._reserved, self._rebuild_args = fn, guards, ns, reserved, rebuild
        self._limit = float(lim["time_limit"])
        self._state_limit = int(lim["state_bytes"])
        self._broken: Optional[str] = None
        self._lock = threading.Lock()  # one call at a time: the guards' state is per controller
        self.__signature__ = inspect.signature(fn)
        self.__name__ = entry
        self.__qualname__ = f"sandboxed[{entry}]"
        self.source, self.entry = source, entry
        params = [p for p in self.__signature__.parameters.values()
                  if p.kind in (p.POSITIONAL_OR_KEYWORD, p.POSITIONAL_ONLY, p.KEYWORD_ONLY)]
        self.input_names = tuple(p.name for p in params)
        self.params_info = tuple((p.name, p.default is not inspect.Parameter.empty) for p in params)
        self.printed = guards.st.printed
        self.limits = dict(lim)

    # -- state across calls ---------------------------------------------------------------------
    def _check_state(self, force: bool = False) -> None:
        st = self._guards.st
        st.calls += 1
        if not force and st.pending < STATE_CHECK_BYTES and st.calls % STATE_CHECK_EVERY:
            return
        st.pending = 0
        roots = [v for k, v in self._ns.items() if k not in self._reserved]
        n = state_bytes(roots)
        if n > self._state_limit:
            self._broken = (f"the controller's module-level state grew past {self._state_limit} bytes "
                            f"({'too many objects to count' if n == float('inf') else int(n)}); it is disabled")
            for k in [k for k in self._ns if k not in self._reserved]:
                self._ns[k] = None
            raise SandboxResourceError(self._broken)

    # -- calls ----------------------------------------------------------------------------------
    def __call__(self, *args, **kwargs):
        with self._lock:
            return self._call(args, kwargs)

    def _call(self, args, kwargs):
        if self._broken:
            raise SandboxResourceError(self._broken)
        args = tuple(sanitize_input(a) for a in args)
        kwargs = {k: sanitize_input(v) for k, v in kwargs.items()}
        g = self._guards
        g.begin(self._limit, "call")
        exc = None
        try:
            result = self._fn(*args, **kwargs)
            if g.st.error is not None:  # the code caught our error and carried on
                raise g.st.error[0](g.st.error[1])
            # Time is checked before each guarded operation; this catches the last one running long
            # (one numpy call within every size limit can take half a second of C).
            g.check_time()
            out = sanitize_output(result)
        except KeyboardInterrupt:
            raise
        except BaseException as err:  # noqa: BLE001 - rebuilt from a bounded description
            exc = _converted(err, g)
            err = None  # noqa: F841
        result = None
        self._check_state()
        if exc is not None:
            raise exc
        return out

    def call_batch(self, calls) -> list:
        """One call per dict of keyword inputs; returns each result or exception (not raised)."""
        out = []
        for kw in calls:
            try:
                out.append(self(**kw))
            except Exception as err:  # noqa: BLE001
                out.append(err)
        return out

    def get_global(self, name: str, default=None):
        """A module-level variable of the code (e.g. ``phase``), as a copy (numbers, short strings,
        numeric arrays, short lists of numbers); other values read as ``default``."""
        if not isinstance(name, str) or name in self._reserved or name.startswith("_"):
            return default
        v = _sanitize_global(self._ns.get(name))
        return default if v is None else v

    def close(self) -> None:
        """Nothing to release in-process (for symmetry with the worker)."""

    def __reduce__(self):
        return _rebuild, self._rebuild_args

    def __deepcopy__(self, memo):
        return _rebuild(*self._rebuild_args)

    def __repr__(self) -> str:
        return f"<sandboxed controller {self.entry}{self.__signature__} in-process (trusted code)>"
