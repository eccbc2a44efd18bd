"""Run-time guards: the functions the rewritten controller code calls (see :mod:`rewriter`).

One :class:`Guards` instance per compiled controller holds its state (:class:`State`) and builds its
namespace: restricted builtins, proxies for ``np``/``math``, and the ``__rl_*__`` hooks.

* **Time** is CPU time per call: the thread's CPU clock is read when the call starts; every tick
  compares a cheap wall clock with a deadline, and only when that passes is the CPU clock read
  again (so a loaded machine does not make a legitimate call time out, and the usual tick costs
  no system call). Expensive guarded operations check time as well.
* **Memory** is counted in bytes on every guarded allocation path (operators, numpy creation and
  broadcasting, array methods, list/str methods, slicing and fancy indexing, formatting,
  constructors): one object may not exceed ``max_object_bytes`` and one call may not allocate more
  than ``call_alloc_bytes``; module-level state (globals, function defaults, closures, stored
  iterators and exceptions) is measured across calls against ``state_bytes``.
* **Dtypes**: only booleans, integers, floats and complex numbers; object, string, structured and
  subarray dtypes are refused wherever a dtype can be named, and arguments that would make numpy
  build such arrays (strings, None, Python objects, ints beyond 64 bits inside array-likes) are
  refused; results of numpy calls are checked; there is no ``np.ndarray(...)`` constructor;
  ``np.empty*`` return zeros (no uninitialised host memory).
* **C recursion**: tuples may nest at most ``max_nesting`` deep (hashing a tuple recurses in C),
  ``map``/``filter``/``zip``/``enumerate``/``reversed`` are Python-level iterators that tick per
  element and may wrap each other at most ``max_iter_chain`` deep.
* **Unticked C loops**: three-argument ``pow`` and big ints are capped in bits (products, powers,
  shifts, and divisions of an int built another way, e.g. ``int(s, 16)``), bulk hash-table
  operations (``set(...)``, ``dict(...)``, set algebra) and sorts are capped in size or done with
  ticks, comparisons of nested containers, ``key=`` results, membership scans and
  ``str()``/formatting of large containers are estimated first (a container reached through k
  references counts k times, as C walks it), big linear-algebra calls are refused.
"""
from __future__ import annotations

import builtins
import functools
import gc
import math
import operator
import sys
import time
from collections import deque
from itertools import chain as _chain, islice as _islice
from typing import Any, Mapping

import numpy as np

from .errors import CODE_FILENAME, ControllerTimeoutError, SandboxResourceError, bounded_repr, bounded_text
from .policy import (_EXCEPTIONS, _LINALG, _MATH, _NP_CONSTS, _NP_FUNCS, _NP_TYPES, _PLAIN_BUILTINS, ALLOWED_DTYPES,
                     MAX_STR_ARG, NP_KEYWORDS)

__all__ = ["Guards", "State", "SafeModule"]

_ndarray = np.ndarray
_generic = np.generic
_FAST = frozenset({float, np.float64, np.float32, bool, np.bool_})
_INTS = frozenset({int, np.int64, np.int32})
_SCALARS = frozenset({float, bool, complex, np.float64, np.float32, np.float16, np.int64, np.int32, np.int16, np.int8,
                      np.uint8, np.uint16, np.uint32, np.uint64, np.bool_, np.complex128, np.complex64})
_HASHED = (set, frozenset, dict)
_SMALL_BYTES = 32 << 10           # allocations below this are not charged (speed)
_PCT_WIDTH = None                 # compiled lazily (re)
_PCT_NUMBERS = None               # the widths and precisions of every %-format spec, compiled lazily
_SEQ_TYPES = (list, tuple, str, bytes, bytearray)
_WHERE_NEEDS_OUT = ("where= without out= leaves the unselected elements uninitialised; pass out=, "
                    "e.g. out=np.zeros_like(x)")
_INT_TYPES = (int, np.integer)
_LINALG_FLOPS = 5e7               # largest n^3-style linear algebra call
_MATMUL_FLOPS = 2e8
_POLY_COEFFS = 10_000             # np.polyval loops over the coefficients in Python: 1-3 µs each, no clock read
_CMP_WORK = 2e7                   # element comparisons one comparison of containers may cost
_KEYS_VIEW, _VALUES_VIEW, _ITEMS_VIEW = type({}.keys()), type({}.values()), type({}.items())
_DICT_VIEWS = (_KEYS_VIEW, _VALUES_VIEW, _ITEMS_VIEW)
_WALKED = frozenset({list, tuple, dict, set, frozenset, np.ndarray, str, *_DICT_VIEWS})
_CONT = (list, tuple, dict, set, frozenset)
_DIVISIONS = frozenset({operator.floordiv, operator.truediv, operator.mod,
                        operator.ifloordiv, operator.itruediv, operator.imod})
_HASH_WORK = 1e6                  # elements hashing one (nested) tuple may visit
_STRIP_WORK = 1e8                 # character lookups one strip(chars) may cost (each char is searched for in chars)
_STR_ORDER_WORK = 5e8             # bytes the comparisons of one key-less sort/max/min of strings may read
_SET_OPERATIONS = frozenset("""union intersection difference symmetric_difference update intersection_update
difference_update symmetric_difference_update issubset issuperset isdisjoint copy""".split())
_BULK_HASH = 2048                 # elements of a bulk C hash-table operation (collisions make it quadratic)


class State:
    __slots__ = ("ticks", "start", "limit", "deadline", "cpu_mark", "wall_mark", "wall_cap", "alloc", "error",
                 "printed", "tdepth", "pending", "calls", "phase")

    def __init__(self):
        self.ticks = 0
        self.start = self.deadline = self.wall_mark = self.wall_cap = 0.0
        self.limit = 0.0
        self.cpu_mark = None
        self.alloc = 0
        self.error = None          # (exception class, message): sticky once set
        self.printed = deque(maxlen=50)
        self.tdepth: dict = {}
        self.pending = 0           # bytes charged since the last state measurement
        self.calls = 0
        self.phase = "module body"


class SafeModule:
    """An allow-listed namespace standing in for a module (``np``, ``math``); read-only."""

    def __init__(self, name: str, ns: Mapping[str, Any]):
        d = object.__getattribute__(self, "__dict__")
        d.update(ns)
        d["_name"] = name

    def __setattr__(self, name, value):
        raise AttributeError("sandboxed modules are read-only")

    __delattr__ = __setattr__

    def __repr__(self) -> str:
        return f"<sandboxed module {self._name}>"


class _TypeProxy:
    """Stands in for a builtin type: ``isinstance(x, proxy)`` works, calling it runs the guarded
    constructor, and it has no other attribute (no unbound methods of the real type)."""

    __slots__ = ("_real", "_make", "_name")

    def __init__(self, real, make, name):
        object.__setattr__(self, "_real", real)
        object.__setattr__(self, "_make", make)
        object.__setattr__(self, "_name", name)

    def __instancecheck__(self, obj):
        return isinstance(obj, self._real)

    def __call__(self, *args, **kwargs):
        return self._make(*args, **kwargs)

    def __setattr__(self, name, value):
        raise AttributeError("read-only")

    def __repr__(self) -> str:
        return f"<class {self._name!r}>"


class _ScalarTypeProxy(_TypeProxy):
    """A numpy scalar type (``np.float64``, ...): ``isinstance`` works, numpy takes it as a dtype
    (through ``.dtype``), and calling it on an array or list is a charged conversion."""

    __slots__ = ()

    @property
    def dtype(self):
        return np.dtype(self._real)


#: the exception classes code can name (``np.linalg.LinAlgError`` through the linalg proxy)
_SAFE_EXCEPTIONS = (np.linalg.LinAlgError, *(getattr(builtins, n) for n in _EXCEPTIONS))


def sanitized_exception(e: BaseException) -> BaseException:
    """A fresh exception of the nearest allowed class of ``e``'s with ``e``'s arguments as short plain
    values: what controller code may hold of an exception it caught (no traceback, frames, numpy ufunc,
    dtypes or other attributes of the original)."""
    for k in type(e).__mro__:
        if k in _SAFE_EXCEPTIONS:
            break
    else:
        k = Exception
    if k is not type(e):  # numpy's and the sandbox's own errors: their message, which they format themselves
        try:
            return k(bounded_text(str(e), 2000))
        except Exception:  # noqa: BLE001 - a message that cannot be formatted
            return k(type(e).__name__)
    args = []  # a builtin exception the code (or Python) made: its arguments may be the code's own values
    for a in e.args[:4]:
        t = type(a)
        if t is str:
            args.append(bounded_text(a, 2000))
        elif a is None or t is bool or t is float or (t is int and a.bit_length() <= 64):
            args.append(a)
        else:
            args.append(bounded_repr(a, 200))
    return k(*args)


class _GIter:
    """A ticking Python-level iterator around ``map``/``filter``/``zip``/``enumerate``/``reversed``."""

    __slots__ = ("_it", "_depth", "_tick", "_check")

    def __iter__(self):
        return self

    def __next__(self):
        self._tick()
        v = next(self._it)
        if self._check is not None:
            self._check(v)
        return v

    def __repr__(self) -> str:
        return "<sandboxed iterator>"


def take_elems(a, indices, axis) -> int:
    """The number of elements of ``np.take(a, indices, axis)``, before it is made."""
    n = int(np.size(indices))
    if axis is None:
        return n
    shape = np.shape(a)
    if type(axis) is not int and not isinstance(axis, np.integer) or not -len(shape) <= int(axis) < len(shape):
        return n
    return n * (_prod(shape) // max(shape[int(axis)], 1))


def _prod(shape) -> int:
    n = 1
    for d in shape:
        n *= d
    return n


def _broadcast_elems(*shapes) -> int | None:
    """The number of elements of the shapes' broadcast; None where they do not broadcast."""
    try:
        return _prod(np.broadcast_shapes(*shapes))
    except ValueError:
        return None


def _nonzero_index_bytes(a) -> int:
    """What ``np.nonzero(a)`` and its kin allocate: one int64 index per nonzero element and axis."""
    return int(np.count_nonzero(a)) * max(a.ndim, 1) * 8


class Guards:
    """The functions the rewritten code calls. One instance per compiled controller."""

    def __init__(self, lim: Mapping[str, Any]):
        global _PCT_WIDTH, _PCT_NUMBERS
        if _PCT_WIDTH is None:
            import re

            _PCT_WIDTH = re.compile(r"%(\([^)]*\))?[-+ #0]*(\*|\d{4,}|\d*\.(\*|\d{4,}))")
            _PCT_NUMBERS = re.compile(r"%(?:\([^)]*\))?[-+ #0]*(\d*)(?:\.(\d*))?[hlL]?[diouxXeEfFgGcrsa%]")
        st = self.st = State()
        self.lim = dict(lim)
        max_obj = self.max_obj = int(lim["max_object_bytes"])
        max_bits = self.max_bits = int(lim["max_int_bits"])
        max_nest = int(lim["max_nesting"])
        max_chain = int(lim["max_iter_chain"])
        max_sort = self.max_sort = int(lim["max_sort_items"])
        max_ticks = int(lim["max_ticks"])
        perf, cpu = time.perf_counter, time.thread_time

        # -- failing and time ------------------------------------------------------------------
        def fail(kind, message):
            st.error = (kind, message)
            raise kind(message)

        def slow_time():
            # the wall clock is only the cheap trigger; the limit is on this thread's CPU time
            now = perf()
            used = cpu() - st.cpu_mark
            if used >= st.limit:
                fail(ControllerTimeoutError, f"controller {st.phase} exceeded its time limit ({st.limit:g} s CPU)")
            if now >= st.wall_cap:
                fail(ControllerTimeoutError, f"controller {st.phase} exceeded its wall-clock cap")
            st.deadline = now + max(st.limit - used, 0.0005)

        def tick():
            err = st.error
            if err is not None:
                raise err[0](err[1])
            st.ticks -= 1
            if st.ticks < 0:
                fail(ControllerTimeoutError, f"controller {st.phase} exceeded its instruction budget "
                                             "(too many loop iterations / calls)")
            if perf() > st.deadline:
                slow_time()
            return True

        def check_time():
            if st.error is not None:
                raise st.error[0](st.error[1])
            if perf() > st.deadline:
                slow_time()

        def begin(limit: float, phase: str):
            now = perf()
            st.start, st.limit, st.phase = now, float(limit), phase
            st.deadline = now + float(limit)
            st.cpu_mark = cpu()
            st.wall_cap = now + max(40.0 * float(limit), 1.0)
            st.ticks = max_ticks
            st.alloc = int(lim["call_alloc_bytes"])
            st.error = None
            if st.tdepth:
                st.tdepth.clear()

        self.fail, self.tick, self.check_time, self.begin = fail, tick, check_time, begin

        def charge(n, what):
            if n > max_obj:
                fail(SandboxResourceError, f"{what} would take {int(n)} bytes (limit {max_obj})")
            st.alloc -= n
            st.pending += n
            if st.alloc < 0:
                fail(SandboxResourceError, f"controller {st.phase} allocated more than its memory budget "
                                           f"({lim['call_alloc_bytes']} bytes)")

        self.charge = charge

        # -- values handed to numpy ------------------------------------------------------------
        def cv(x, depth=0):
            """Validate an argument numpy will turn into an array; return its number of elements."""
            t = type(x)
            if t is _ndarray:
                return x.size
            if t in _SCALARS:
                return 1
            if t is int:
                if -(1 << 63) <= x < (1 << 64):
                    return 1
                raise OverflowError("integer too large for a numpy argument in a controller")
            if t is list or t is tuple:
                if depth >= 32:
                    raise ValueError("array-like nested too deeply")
                n = 0
                for i, e in enumerate(x):
                    n += cv(e, depth + 1)
                    if i & 4095 == 4095:
                        check_time()
                return n or 1
            if x is None and depth == 0:
                return 0
            if t is str and depth == 0 and len(x) <= MAX_STR_ARG:
                return 0
            if t is slice and depth == 0:
                return 0
            if depth == 0 and (t is _ScalarTypeProxy or isinstance(x, np.dtype)):
                return 0
            if t is range:
                return len(x)
            if isinstance(x, _generic):
                if x.dtype in ALLOWED_DTYPES:
                    return 1
            raise TypeError(f"a {bounded_text(t.__name__, 40)} cannot be used as a number or array in a controller")

        def check_dtype(d):
            if d is None or d is float or d is int or d is bool or d is complex:
                return np.dtype(d if d is not None else np.float64)
            if type(d) is _ScalarTypeProxy:
                d = d._real
            elif isinstance(d, _TypeProxy):
                raise TypeError(f"dtype {d!r} is not allowed in a controller")
            if isinstance(d, str) and len(d) > 16:
                raise TypeError("dtype names longer than 16 characters are not allowed")
            if not isinstance(d, (str, type, np.dtype)):
                raise TypeError(f"dtype {bounded_repr(d, 60)} is not allowed in a controller")
            try:
                dt = np.dtype(d)
            except (TypeError, ValueError):
                raise TypeError(f"dtype {bounded_repr(d, 60)} is not allowed in a controller") from None
            if dt not in ALLOWED_DTYPES:
                raise TypeError(f"dtype {bounded_text(str(dt.str), 40)} is not allowed in a controller (only "
                                "booleans, integers, floats and complex numbers)")
            return dt

        def check_out(o):
            if o is None or type(o) is _ndarray:
                return
            if type(o) is tuple and all(type(e) is _ndarray or e is None for e in o):
                return
            raise TypeError("out= must be an array")

        def check_result(r):
            t = type(r)
            if t is _ndarray:
                if r.dtype not in ALLOWED_DTYPES:
                    raise TypeError(f"a numpy call made a {bounded_text(r.dtype.str, 20)} array; only numeric arrays "
                                    "are allowed in a controller")
                n = r.nbytes
                if n > _SMALL_BYTES:
                    charge(n, "an array")
                return r
            if isinstance(r, tuple) or t is list:
                if len(r) > 64:
                    charge(len(r) * 120, "the arrays of a numpy call")  # an array object each
                for e in r:
                    if type(e) is _ndarray:
                        if e.dtype not in ALLOWED_DTYPES:
                            raise TypeError("a numpy call made a non-numeric array")
                        if e.nbytes > _SMALL_BYTES:
                            charge(e.nbytes, "an array")
                return r
            if isinstance(r, _generic) and r.dtype not in ALLOWED_DTYPES:
                raise TypeError("a numpy call made a non-numeric value")
            return r

        self.cv, self.check_dtype, self.check_result = cv, check_dtype, check_result

        def check_args(args, kwargs, allowed_kw=NP_KEYWORDS):
            n = 0
            for a in args:
                t = type(a)
                if t is _ndarray:
                    s = a.size
                elif t in _SCALARS:
                    continue
                else:
                    s = cv(a)
                if s > n:
                    n = s
            for k, v in kwargs.items():
                if allowed_kw is not None and k not in allowed_kw:
                    raise TypeError(f"keyword argument {bounded_text(k, 40)!r} is not allowed in a controller")
                if k == "dtype":
                    check_dtype(v)
                elif k == "out":
                    check_out(v)
                else:
                    s = cv(v)
                    if s > n:
                        n = s
            return n

        self.check_args = check_args

        # -- tuple nesting -----------------------------------------------------------------------
        def tshape(x, level=1):
            """(depth, elements hashing ``x`` visits): a tuple reached through k references is hashed k times."""
            c = st.tdepth.get(id(x))
            if c is not None and c[0] is x:
                return c[1], c[2]
            if level > max_nest:
                fail(SandboxResourceError, f"tuples nested more than {max_nest} deep")
            d, size = 1, len(x)
            for e in x:
                if type(e) is tuple:
                    de, se = tshape(e, level + 1)
                    size += se
                    if de + 1 > d:
                        d = de + 1
            if d > 1:
                if len(st.tdepth) > 4096:
                    st.tdepth.clear()
                st.tdepth[id(x)] = (x, d, size)
            return d, size

        def check_tshape(d, size):
            if d > max_nest:
                fail(SandboxResourceError, f"tuples nested more than {max_nest} deep")
            if size > _HASH_WORK:
                fail(SandboxResourceError, f"tuples nested through repeated references hold {size:.0f} elements "
                                           f"(limit {_HASH_WORK:.0f}; hashing or comparing them walks every one)")

        def tup(t):
            for e in t:
                if type(e) is tuple:
                    break
            else:
                return t
            check_tshape(*tshape(t))
            return t

        def va(a):
            tup(a)
            return True

        def check_pair(v):
            if type(v) is tuple:
                tup(v)

        self.tup, self.va = tup, va

        # -- container work estimates (comparisons, str) ----------------------------------------
        def walked(o, t, n):
            """``(items, count)``: what a deep walk of ``o`` visits (a dict's keys *and* values, as
            ``str()`` prints both) and how many there are; above 2000 a sample of 500 stands for them."""
            if t is dict or t is _ITEMS_VIEW:
                m = o if t is dict else o.mapping  # an items view's own tuples are new objects on each pass
                if n > 1000:
                    return [*_islice(m, 250), *_islice(m.values(), 250)], 2 * n
                return _chain(m, m.values()), 2 * n
            return (list(_islice(o, 500)) if n > 2000 else o), n

        def work(x, budget=20000):
            """Rough number of elements an operation walking ``x`` deeply touches.

            ``str()``, hashing and comparisons walk a container as a tree: an inner container reached
            through k references is walked k times (``a = [a] * 64`` four times is 64**4 elements),
            so each distinct container's cost is computed once and added once per reference. A
            reference back to a container being walked (a cycle) counts 1, as ``repr`` prints
            ``[...]`` there. Dicts are walked through their keys and values, and so are their
            ``keys()``/``values()``/``items()`` views. More than ``budget`` distinct containers: ``inf``.
            """
            cost = {}
            open_ = set()
            stack = [(x, False)]
            visited = 0
            while stack:
                o, done = stack.pop()
                t = type(o)
                if t is _ndarray:
                    cost[id(o)] = o.size
                    continue
                if t is str:
                    cost[id(o)] = len(o) // 16
                    continue
                if not (t is list or t is tuple or t is dict or t is set or t is frozenset or t in _DICT_VIEWS):
                    continue
                key = id(o)
                n = len(o)
                if done:
                    open_.discard(key)
                    items, count = walked(o, t, n)
                    if count > 2000:
                        cost[key] = n + sum(cost.get(id(e), 0) for e in items if type(e) in _WALKED) * count / len(items)
                    else:
                        c = n
                        for e in items:
                            if type(e) in _WALKED:
                                c += cost.get(id(e), 1)
                        cost[key] = c
                    continue
                if key in cost or key in open_:
                    continue
                visited += 1
                if visited > budget:
                    return float("inf")
                if visited & 255 == 0:
                    check_time()
                open_.add(key)
                stack.append((o, True))
                for e in walked(o, t, n)[0]:
                    if type(e) in _WALKED and id(e) not in cost:
                        stack.append((e, False))
            return cost.get(id(x), 0)

        def check_rehash(what, *operands):
            """Refuse a bulk C operation that hashes the items of ``operands`` again (a tuple's hash is not
            cached, and one tuple may reach 10**6 elements through shared references): sets and dicts
            keep their items' hashes, anything else iterated into a hash table is hashed item by item."""
            total = 0
            for a in operands:
                t = type(a)
                if t is list or t is tuple or t in _DICT_VIEWS:
                    total += work(a)
            if total > _CMP_WORK:
                fail(SandboxResourceError, f"{what} hashes too many elements for a controller "
                                           "(its items are large tuples)")

        def str_cost(x) -> float:
            t = type(x)
            if t is str:
                return len(x) * (1 if x.isascii() else 4)
            if t in _SCALARS or t is int or x is None:
                return 32
            if t is _ndarray:
                return min(x.size, 1000) * 32
            return work(x) * 32

        def order_key(key):
            """``key`` for max/min/sorted/list.sort, refusing results whose comparisons (in C) cost too much."""
            if key is None:
                return None
            spent = [0.0]

            def checked_key(item):
                check_time()
                r = key(item)
                t = type(r)
                if t in _CONT:
                    spent[0] += work(r)
                    if spent[0] * 20 > _CMP_WORK:
                        fail(SandboxResourceError, "ordering by these nested containers is too expensive")
                elif t is str and len(r) > 4096:
                    spent[0] += len(r) // 16
                    if spent[0] * 20 > _CMP_WORK:
                        fail(SandboxResourceError, "ordering by these strings is too expensive")
                return r

            return checked_key

        self.work, self.str_cost, self.order_key = work, str_cost, order_key

        # -- binary operators ----------------------------------------------------------------------
        def array_operand(o):
            t = type(o)
            if t is _ndarray or t in _SCALARS:
                return
            if t is int:
                if not -(1 << 63) <= o < (1 << 63):
                    raise OverflowError("integer too large to combine with an array in a controller")
                return
            if t is list or t is tuple:
                cv(o)
                return
            raise TypeError(f"unsupported operand type for arrays in a controller: {bounded_text(t.__name__, 40)}")

        def array_size(a, b) -> int:
            ta, tb = type(a), type(b)
            if ta is _ndarray and tb is _ndarray:
                if a.shape == b.shape:
                    return a.size
                return _broadcast_elems(a.shape, b.shape) or 0
            if ta is _ndarray:
                if tb is list or tb is tuple:
                    return _broadcast_elems(a.shape, np.shape(b)) or 0
                return a.size
            if tb is list or tb is tuple:
                return _broadcast_elems(b.shape, np.shape(a)) or 0
            return b.size

        def seq_item_bytes(s):
            t = type(s)
            if t is str:
                return 1 if s.isascii() else 4
            if t is bytes or t is bytearray:
                return 1
            return 8

        def logical_len(s):
            # a list of containers is as expensive to compare and print as its contents
            if type(s) is list and s and type(s[0]) in (list, tuple, dict, set, _ndarray):
                return len(s) * max(len(s[0]) if type(s[0]) is not _ndarray else s[0].size, 1)
            return len(s)

        def check_division(a, b):
            # int(s, 16) builds an int of any size in linear time; dividing it is quadratic
            if a.bit_length() > max_bits or b.bit_length() > max_bits:
                fail(SandboxResourceError, f"integer division of more than {max_bits} bits")

        self.check_division = check_division

        def repeated_tuple(t, times):
            depth, size = tshape(t)
            check_tshape(depth, size * times)
            charge(len(t) * times * 8, f"a tuple repeated {times} times")

        def check_bin(op, a, b):
            ta, tb = type(a), type(b)
            if ta is _ndarray or tb is _ndarray:
                array_operand(b if ta is _ndarray else a)
                if ta is _ndarray and tb is _ndarray or ta is _ndarray and a.size > 512 or tb is _ndarray and b.size > 512:
                    n = array_size(a, b) * 16
                    if n > _SMALL_BYTES:
                        charge(n, "an array result")
                        check_time()
                return
            if op is operator.mul or op is operator.imul:
                if ta is int and tb is int:
                    if a.bit_length() + b.bit_length() > max_bits:
                        fail(SandboxResourceError, f"integer product would exceed {max_bits} bits")
                elif ta is tuple and isinstance(b, _INT_TYPES) and b > 1 and a and tshape(a)[0] > 1:
                    repeated_tuple(a, int(b))
                elif tb is tuple and isinstance(a, _INT_TYPES) and a > 1 and b and tshape(b)[0] > 1:
                    repeated_tuple(b, int(a))
                elif ta in _SEQ_TYPES and isinstance(b, _INT_TYPES):
                    charge(logical_len(a) * max(int(b), 0) * seq_item_bytes(a), f"a {ta.__name__} repeated {int(b)} times")
                elif tb in _SEQ_TYPES and isinstance(a, _INT_TYPES):
                    charge(logical_len(b) * max(int(a), 0) * seq_item_bytes(b), f"a {tb.__name__} repeated {int(a)} times")
            elif op is operator.add or op is operator.iadd:
                if ta in _SEQ_TYPES and tb in _SEQ_TYPES:
                    n = len(a) + len(b)
                    if n > 1024:
                        charge(n * max(seq_item_bytes(a), seq_item_bytes(b)), f"a concatenated {ta.__name__}")
            elif op is operator.pow or op is operator.ipow:
                if ta is int and tb is int and b > 0 and abs(a) > 1:
                    if a.bit_length() * b > max_bits:
                        fail(SandboxResourceError, f"integer power would exceed {max_bits} bits")
            elif op is operator.lshift or op is operator.ilshift:
                if ta is int and tb is int and b > 0 and a.bit_length() + b > max_bits:
                    fail(SandboxResourceError, f"integer shift would exceed {max_bits} bits")
            elif op is operator.mod or op is operator.imod:
                if ta is str or ta is bytes or ta is bytearray:
                    fmt = a if ta is str else bytes(a).decode("latin-1")
                    if _PCT_WIDTH.search(fmt):
                        fail(SandboxResourceError, "%-format widths above 999 are not allowed")
                    specs = fmt.count("%")
                    if tb is tuple:
                        value = sum(str_cost(v) for v in b)
                    elif tb is dict:  # every spec may name the largest value
                        value = max((str_cost(v) for v in b.values()), default=0) * specs
                    else:
                        value = str_cost(b)
                    cost = len(fmt) + value + specs * 1998  # widths and precisions are at most 999
                    if cost > _SMALL_BYTES and specs <= 4096:
                        cost = len(fmt) + value + sum(int(w or 0) + int(p or 0) for w, p in _PCT_NUMBERS.findall(fmt))
                    if cost > _SMALL_BYTES:
                        charge(cost, "a %-formatted string")
            elif op in (operator.or_, operator.and_, operator.sub, operator.xor, operator.ior, operator.iand,
                        operator.isub, operator.ixor):
                if ta in _HASHED and tb in _HASHED and len(a) + len(b) > _BULK_HASH:
                    fail(SandboxResourceError, f"set/dict operation on {len(a) + len(b)} elements "
                                               f"(limit {_BULK_HASH}; use a loop)")
                if ta in _DICT_VIEWS or tb in _DICT_VIEWS:
                    check_rehash("a set operation on a dict view", a, b)
            if op in _DIVISIONS and ta is int and tb is int:
                check_division(a, b)

        def matmul_check(a, b):
            if type(a) is _ndarray and type(b) is _ndarray and a.size <= 512 and b.size <= 512:
                return
            sa = a.shape if type(a) is _ndarray else np.shape(a)
            sb = b.shape if type(b) is _ndarray else np.shape(b)
            na, nb = _prod(sa), _prod(sb)
            k = sa[-1] if sa else 1
            flops = na * nb / max(k, 1)
            if flops > _MATMUL_FLOPS:
                fail(SandboxResourceError, f"matrix product of {sa} and {sb} is too expensive for a controller")
            out = flops / max(k, 1) * 16
            if out > _SMALL_BYTES:
                charge(out, "a matrix product")

        self.matmul_check = matmul_check

        def make_bin(op):
            if op is operator.matmul or op is operator.imatmul:
                def g(a, b):
                    if type(a) is not _ndarray:
                        array_operand(a)
                    if type(b) is not _ndarray:
                        array_operand(b)
                    matmul_check(a, b)
                    return op(a, b)
                return g
            fast = _FAST if op in (operator.mul, operator.imul, operator.pow, operator.ipow, operator.lshift,
                                   operator.ilshift) or op in _DIVISIONS else _FAST | _INTS

            def g(a, b):
                ta, tb = type(a), type(b)
                if ta in fast and tb in fast:
                    return op(a, b)
                if ta is _ndarray:  # small numeric vectors with vectors or floats: nothing to check
                    if (tb is _ndarray and b.size <= 512 and b.ndim <= 1 and a.ndim <= 1 or tb in _SCALARS) \
                            and a.size <= 512:
                        return op(a, b)
                elif tb is _ndarray and ta in _SCALARS and b.size <= 512:
                    return op(a, b)
                check_bin(op, a, b)
                return op(a, b)
            return g

        self.binops = {}
        for name in ("add", "sub", "mul", "matmul", "truediv", "floordiv", "mod", "pow", "lshift", "rshift",
                     "or_", "xor", "and_"):
            self.binops[name] = make_bin(getattr(operator, name))
            iname = "i" + name.rstrip("_")
            self.binops[iname] = make_bin(getattr(operator, iname))

        def cmp_check(a, b):
            ta, tb = type(a), type(b)
            if ta is _ndarray or tb is _ndarray:
                array_operand(b if ta is _ndarray else a)
                if (ta is _ndarray and a.size > 512) or (tb is _ndarray and b.size > 512):
                    n = array_size(a, b)
                    if n * 16 > _SMALL_BYTES:
                        charge(n, "an array comparison")
            elif ta in _CONT and tb in _CONT and (len(a) > 64 or len(b) > 64 or (a and type(next(iter(a))) in _CONT)):
                if min(work(a), work(b)) > _CMP_WORK:
                    fail(SandboxResourceError, "comparing these nested containers is too expensive for a controller")

        def make_cmp(op):
            def g(a, b):
                ta, tb = type(a), type(b)
                if ta in _FAST and tb in _FAST or ta in _INTS and tb in _INTS:
                    return op(a, b)
                cmp_check(a, b)
                return op(a, b)
            return g

        self.cmps = {n: make_cmp(getattr(operator, n)) for n in ("lt", "le", "gt", "ge", "eq", "ne")}

        def scan_cost(x, n):
            """Element comparisons of scanning ``n`` items for ``x`` (a long string compares in chunks)."""
            t = type(x)
            if t in _CONT:
                return n * max(work(x), 1)
            if t is str or t is bytes:
                return n * (len(x) >> 5)
            return 0

        self.scan_cost = scan_cost

        def g_in(a, b):
            check_time()
            tb = type(b)
            if tb is list or tb is tuple:
                if scan_cost(a, len(b)) > _CMP_WORK:
                    fail(SandboxResourceError, "this membership test is too expensive for a controller")
                if len(b) > 4096 and b and type(b[0]) in _CONT and work(b) > _CMP_WORK:
                    fail(SandboxResourceError, "this membership test is too expensive for a controller")
            elif tb is _ndarray:
                array_operand(a)
            elif tb is str and type(a) is str:
                pass
            return a in b

        self.cmps["in"] = g_in
        self.cmps["notin"] = lambda a, b: not g_in(a, b)
        pairs = {**self.cmps, "is": operator.is_, "isnot": operator.is_not}

        def chain(ops, lazy, left, *rights):
            """``left op0 rights[0] op1 rights[1] ...`` with Python's short-circuit semantics: a right
            operand flagged in ``lazy`` is a thunk, evaluated only while the chain holds."""
            for op, is_lazy, right in zip(ops, lazy, rights):
                if is_lazy:
                    right = right()
                result = pairs[op](left, right)
                if not result:
                    return result
                left = right
            return result

        self.chain = chain

        # -- subscripts -----------------------------------------------------------------------------
        def getitem(o, i):
            ti = type(i)
            if ti is int:
                return o[i]
            t = type(o)
            if t is _ndarray:
                if ti is slice or i is None or i is Ellipsis or ti in _INTS:
                    return o[i]
                if ti is tuple:
                    simple = True
                    for e in i:
                        te = type(e)
                        if te is not int and te is not slice and e is not None and e is not Ellipsis:
                            simple = False
                            break
                    if simple:
                        return o[i]
                    parts = i
                else:
                    parts = (i,)
                # fancy indexing: the result is as large as the broadcast index arrays times the rest
                shapes, consumed = [], 0
                for e in parts:
                    te = type(e)
                    if te is _ndarray or te is list:
                        if te is list:
                            cv(e)
                        s = np.shape(e)
                        if te is _ndarray and e.dtype == np.bool_:
                            consumed += max(len(s), 1)
                            shapes.append((int(np.count_nonzero(e)),))
                        else:
                            consumed += 1
                            shapes.append(s)
                    elif te is int or te is slice:
                        consumed += 1
                idx = _broadcast_elems(*shapes) or 0
                rest = _prod(o.shape[consumed:]) if consumed <= o.ndim else 1
                n = idx * rest * o.itemsize
                if n > _SMALL_BYTES:
                    charge(n, "an indexed array")
                return o[i]
            if ti is slice and (t is list or t is tuple or t is str):
                n = len(range(*i.indices(len(o))))
                if n > 256:
                    charge(n * seq_item_bytes(o), f"a {t.__name__} slice")
            return o[i]

        self.getitem = getitem

        # -- formatting ------------------------------------------------------------------------------
        def fmt(x):
            t = type(x)
            if t in _SCALARS:
                return x
            if t is int:
                if x.bit_length() > 4096:
                    fail(SandboxResourceError, "formatting an int of more than 4096 bits")
                return x
            if t is str:
                if len(x) > 1024:
                    charge(len(x) * (1 if x.isascii() else 4), "a formatted string")
                return x
            if t is _ndarray:
                return x
            if t in _CONT or t in _DICT_VIEWS:
                w = work(x)
                if w > 10000:
                    return bounded_repr(x, 2000)
                if w * 32 > _SMALL_BYTES:
                    charge(w * 32, "a formatted container")
            return x

        self.fmt = fmt

        # -- method calls and attribute reads -------------------------------------------------------
        def nd_method(o, name, args, kw):
            if name == "astype":
                dt = check_dtype(args[0] if args else kw.get("dtype"))
                charge(o.size * dt.itemsize, "astype")
                return getattr(o, name)(*args, **kw)
            if name == "tolist":
                charge(o.size * 32, "a list")
                return o.tolist()
            if name == "item":
                return o.item(*args)
            if name == "repeat":
                check_args(args, kw)
                r = np.asarray(args[0] if args else kw.get("repeats", 1))
                if r.dtype.kind not in "iub":
                    raise TypeError("repeats must be integers")
                n = (o.size * int(r.max()) if r.ndim == 0 else int(r.sum()) * max(o.size // max(r.size, 1), 1)) if r.size else 0
                charge(n * o.itemsize, "a repeated array")
                return check_result(o.repeat(*args, **kw))
            if name == "dot":
                check_args(args, kw)
                if args:
                    matmul_check(o, args[0])
                return check_result(o.dot(*args, **kw))
            if name == "fill":
                if args:
                    cv(args[0])
                return o.fill(*args)
            check_args(args, kw)
            if name == "take":
                charge(take_elems(o, args[0] if args else kw.get("indices"),
                                  args[1] if len(args) > 1 else kw.get("axis")) * o.itemsize, "ndarray.take")
            elif name == "clip":
                if "where" in kw and kw.get("out") is None:
                    raise TypeError(_WHERE_NEEDS_OUT)
                shapes = [o.shape] + [np.shape(a) for a in (*args, kw.get("min"), kw.get("max")) if a is not None]
                n = _broadcast_elems(*shapes)
                charge((o.size if n is None else n) * 16, "ndarray.clip")
            elif name == "nonzero":
                charge(_nonzero_index_bytes(o), "the indices of nonzero elements")
            elif name == "choose":
                choices = args[0] if args else kw.get("choices", ())
                shapes = [o.shape] + [np.shape(c) for c in (choices if type(choices) in (list, tuple) else [choices])]
                charge((_broadcast_elems(*shapes) or 0) * 16, "ndarray.choose")
            if o.nbytes > _SMALL_BYTES and name in ("copy", "flatten", "round", "cumsum", "cumprod",
                                                    "compress", "choose", "diagonal", "conj", "conjugate"):
                charge(o.nbytes * 2, f"ndarray.{name}")
            return check_result(getattr(o, name)(*args, **kw))

        def check_str_order(items, sorting):
            """Refuse a key-less sort/max/min of strings whose comparisons (memcmp in C, no identity shortcut
            in a sort) would read too many bytes: about log2(n) comparisons per item when sorting, one for max/min."""
            n = len(items)
            if n < 2:
                return
            try:
                total = sum(map(len, items)) if type(items) is not _ndarray else 0
            except TypeError:  # not all sized: estimate from a strided sample
                sample = [e for e in _islice(items, 0, None, max(n // 64, 1)) if type(e) is str or type(e) is bytes]
                total = sum(map(len, sample)) * n / max(len(sample), 1) if sample else 0
            if total * (max(n.bit_length(), 1) if sorting else 1) > _STR_ORDER_WORK:
                fail(SandboxResourceError, f"{'sorting' if sorting else 'ordering'} {n} strings of {total / n:.0f} "
                                           "characters on average is too expensive for a controller")

        self.check_str_order = check_str_order

        def str_like_method(o, name, args, kw):
            """The hooked methods of a str, bytes or bytearray other than join."""
            what = f"{type(o).__name__}.{name}"
            if name in ("split", "rsplit", "splitlines"):
                charge(len(o) * 32, f"a split {type(o).__name__}")  # up to len/2 pieces, an object each
            elif name in ("upper", "lower", "strip", "lstrip", "rstrip", "title", "capitalize", "swapcase",
                          "casefold"):
                if len(o) > 1024:
                    charge(len(o) * 12, what)
                chars = args[0] if args else kw.get("chars")
                if type(chars) in (str, bytes, bytearray) and len(chars) > 64 and len(o) * len(chars) > _STRIP_WORK:
                    fail(SandboxResourceError, f"{what} of {len(o)} characters with a set of {len(chars)} "
                                               "is too expensive for a controller")
            elif name in ("startswith", "endswith"):
                affixes = args[0] if args else kw.get("prefix", kw.get("suffix"))
                if type(affixes) is tuple:
                    if len(affixes) > 4096:
                        fail(SandboxResourceError, f"{what} with {len(affixes)} candidates (limit 4096)")
                    read = sum(min(len(a), len(o)) for a in affixes if type(a) in (str, bytes, bytearray))
                    if read > _STR_ORDER_WORK:
                        fail(SandboxResourceError, f"{what} of these candidates is too expensive for a controller")
            return getattr(o, name)(*args, **kw)

        def seq_method(o, name, args, kw):
            t = type(o)
            if t is str:
                if name == "join":
                    parts = list(args[0]) if args else []
                    n = len(o) * len(parts)
                    for p in parts:
                        if type(p) is str:
                            n += len(p) * (1 if p.isascii() else 4)
                    charge(n, "a joined string")
                    return o.join(parts)
                return str_like_method(o, name, args, kw)
            if t is list:
                if name == "append" or name == "insert":
                    stored(args[-1] if args else None)
                    return getattr(o, name)(*args, **kw)
                if name == "extend":
                    other = args[0] if args else ()
                    if type(other) is _GIter:
                        other = list(other)
                    n = len(o) + (len(other) if hasattr(other, "__len__") else 0)
                    charge(n * 8, "an extended list")
                    return o.extend(other)
                if name == "copy":
                    charge(len(o) * 8, "a list copy")
                    return o.copy()
                if name == "sort":
                    if len(o) > max_sort:
                        fail(SandboxResourceError, f"sorting {len(o)} items (limit {max_sort})")
                    if o and type(o[0]) in _CONT and work(o) * 20 > _CMP_WORK:
                        fail(SandboxResourceError, "sorting these nested containers is too expensive")
                    if kw.get("key") is None:
                        check_str_order(o, True)
                    if kw.get("key") is not None:
                        kw = {**kw, "key": order_key(kw["key"])}
                    return o.sort(*args, **kw)
                if name in ("count", "index", "remove"):
                    x = args[0] if args else None
                    if scan_cost(x, len(o)) > _CMP_WORK:
                        fail(SandboxResourceError, f"list.{name} of this value is too expensive")
                return getattr(o, name)(*args, **kw)
            if t is tuple:
                if name in ("count", "index"):
                    x = args[0] if args else None
                    if scan_cost(x, len(o)) > _CMP_WORK:
                        fail(SandboxResourceError, f"tuple.{name} of this value is too expensive")
                return getattr(o, name)(*args, **kw)
            if t is dict:
                if name == "items":
                    for k, v in o.items():
                        if type(v) is tuple:
                            d, size = tshape(v)
                            check_tshape(d + 1, size)
                    return o.items()
                if name == "update":
                    other = args[0] if args else {}
                    n = len(other) if hasattr(other, "__len__") else 0
                    if n + len(kw) > _BULK_HASH:
                        fail(SandboxResourceError, f"dict.update with {n} items (limit {_BULK_HASH}; use a loop)")
                    check_rehash("dict.update", other)
                    return o.update(*args, **kw)
                if name == "copy":
                    if len(o) > _BULK_HASH:
                        fail(SandboxResourceError, f"copying a dict of {len(o)} items (limit {_BULK_HASH})")
                    return o.copy()
                return getattr(o, name)(*args, **kw)
            if t is set or t is frozenset:
                if name in ("union", "intersection", "difference", "symmetric_difference", "update",
                            "intersection_update", "difference_update", "symmetric_difference_update", "issubset",
                            "issuperset", "isdisjoint", "copy"):
                    n = len(o) + sum(len(a) if hasattr(a, "__len__") else _BULK_HASH for a in args)
                    if n > _BULK_HASH:
                        fail(SandboxResourceError, f"set operation on {n} elements (limit {_BULK_HASH}; use a loop)")
                    check_rehash(f"{t.__name__}.{name}", *args)
                return getattr(o, name)(*args, **kw)
            return getattr(o, name)(*args, **kw)

        _SEQS = (str, list, tuple, dict, set, frozenset)

        def stored(v):
            """A value kept in a container (appended, or stored by subscript): its size counts towards the
            state that is measured across calls, even when it was made on an uncharged fast path."""
            t = type(v)
            if t is _ndarray:
                charge(v.nbytes, "a stored array")
            elif (t is list or t is tuple or t is dict or t is set) and len(v) > 64:
                charge(len(v) * 8, f"a stored {t.__name__}")
            return v

        self.stored = stored

        def caught(e=None):
            """First statement of every ``except`` and ``finally`` block: a limit the guards raised is raised
            again (the code cannot carry on past it), and a caught exception is handed over sanitised."""
            err = st.error
            if err is not None:
                raise err[0](err[1])
            return None if e is None else sanitized_exception(e)

        def star(x):
            """``*x`` / ``**x`` in a display or call copies x's items: charged like the copy it is."""
            t = type(x)
            if t is _ndarray:
                if x.size > 64:
                    charge(x.size * 40, "an unpacked array")  # one numpy scalar object per element
            elif t is list or t is tuple or t is str or t is dict or t is set or t is frozenset or t is range \
                    or t in _DICT_VIEWS:
                if len(x) > 64:
                    charge(len(x) * 8, f"an unpacked {t.__name__}")
            return x

        self.caught, self.star = caught, star

        def mcall(o, name, /, *args, **kw):
            check_time()
            t = type(o)
            if name == "type" and isinstance(o, np.dtype):
                return self.scalar_type(o.type)(*args, **kw)
            if t is _ndarray:
                return nd_method(o, name, args, kw)
            if t in _SEQS:
                return seq_method(o, name, args, kw)
            if t is bytes or t is bytearray:
                if name == "join":
                    parts = list(args[0]) if args else []
                    charge(len(o) * len(parts) + sum(len(p) for p in parts if type(p) in (bytes, bytearray)),
                           "joined bytes")
                    return o.join(parts)
                return str_like_method(o, name, args, kw)
            if t in _DICT_VIEWS and name in _SET_OPERATIONS:
                n = len(o) + sum(len(a) if hasattr(a, "__len__") else _BULK_HASH for a in args)
                if n > _BULK_HASH:
                    fail(SandboxResourceError, f"a dict view operation on {n} elements (limit {_BULK_HASH}; use a loop)")
                check_rehash(f"{t.__name__}.{name}", *args)
                return getattr(o, name)(*args, **kw)
            if isinstance(o, _generic):  # a numpy scalar has the array methods, unguarded: call them on a 0-d array
                r = nd_method(np.asarray(o), name, args, kw)
                return r[()] if type(r) is _ndarray and r.ndim == 0 else r
            if isinstance(o, type):  # an unbound method, ``np.float64.repeat(x, n)``: as ``x.repeat(n)``
                if not args or not isinstance(args[0], o):
                    raise TypeError(f"call {bounded_text(name, 40)} on a value, not on its type")
                return mcall(args[0], name, *args[1:], **kw)
            return getattr(o, name)(*args, **kw)

        def attr(o, name):
            t = type(o)
            value = getattr(o, name)
            if name == "type" and isinstance(o, np.dtype):  # the scalar type, reached through a dtype
                return self.scalar_type(value)
            if (t is _ndarray or t in _SEQS or isinstance(o, (_generic, type))) and callable(value):
                return lambda *a, **k: mcall(o, name, *a, **k)
            return value

        self.mcall, self.attr = mcall, attr

        # -- iterators ------------------------------------------------------------------------------
        def giter(real, args, check=None):
            d = 0
            for a in args:
                if type(a) is _GIter and a._depth > d:
                    d = a._depth
            if d + 1 > max_chain:
                fail(SandboxResourceError, f"iterators wrapped more than {max_chain} deep")
            g = _GIter()
            g._it, g._depth, g._tick, g._check = real(*args), d + 1, tick, check
            return g

        def g_map(fn, *its):
            return giter(lambda *a: map(fn, *a), its)

        def g_filter(fn, it):
            return giter(lambda a: filter(fn, a), (it,))

        def g_zip(*its, strict=False):
            return giter(lambda *a: zip(*a, strict=strict), its, check=tup)

        def g_enumerate(it, start=0):
            return giter(lambda a: enumerate(a, start), (it,), check=lambda v: check_pair(v[1]))

        def g_reversed(seq):
            return giter(reversed, (seq,))

        self.iters = dict(map=g_map, filter=g_filter, zip=g_zip, enumerate=g_enumerate, reversed=g_reversed)

        # -- constructors -------------------------------------------------------------------------------
        def sized_len(x):
            t = type(x)
            if t is _ndarray:
                return x.size, 32
            if hasattr(x, "__len__"):
                return len(x), 8
            return 0, 8

        def make_list(it=()):
            n, per = sized_len(it)
            if n > 256:
                charge(n * per, "a list")
            return list(it)

        def make_tuple(it=()):
            n, per = sized_len(it)
            if n > 256:
                charge(n * per, "a tuple")
            return tup(tuple(it))

        def ticked_fill(add, it):
            for i, v in enumerate(it):
                if i & 63 == 0:
                    tick()
                add(v)

        def make_set(it=(), frozen=False):
            n, per = sized_len(it)
            if n > 256:
                charge(n * 16, "a set")
            check_rehash("frozenset()" if frozen else "set()", it)
            if type(it) is _GIter or n > 256:
                s = set()
                ticked_fill(s.add, it)
                return frozenset(s) if frozen else s
            return frozenset(it) if frozen else set(it)

        def make_dict(*args, **kw):
            if len(args) > 1:
                raise TypeError("dict expected at most 1 argument")
            if len(kw) > _BULK_HASH:
                fail(SandboxResourceError, "too many keyword arguments")
            if not args:
                return dict(**kw)
            src = args[0]
            n, _ = sized_len(src)
            check_rehash("dict()", src)
            if n > 256 or type(src) is _GIter:
                charge(n * 32, "a dict")
                d = {}
                items = src.items() if type(src) is dict else src

                def put(kv):
                    k, v = kv
                    d[k] = v
                ticked_fill(put, items)
                d.update(kw)
                return d
            return dict(src, **kw)

        def make_str(x=""):
            t = type(x)
            if t is str:
                return x
            c = str_cost(x)
            if c > 64 << 20 or c == float("inf"):
                fail(SandboxResourceError, "str() of a very large container")
            if c > _SMALL_BYTES:
                charge(c, "a string")
            return str(x)

        self.types = dict(
            list=_TypeProxy(list, make_list, "list"), tuple=_TypeProxy(tuple, make_tuple, "tuple"),
            set=_TypeProxy(set, make_set, "set"), frozenset=_TypeProxy(frozenset, lambda it=(): make_set(it, True), "frozenset"),
            dict=_TypeProxy(dict, make_dict, "dict"), str=_TypeProxy(str, make_str, "str"),
        )
        self._modules: dict = {}
        scalar_types: dict = {}

        def scalar_type(real):
            """The proxy of a numpy scalar type (one per type): calling it on an array or list is charged."""
            if not (isinstance(real, type) and issubclass(real, _generic)):
                return real
            proxy = scalar_types.get(real)
            if proxy is not None:
                return proxy
            item, name = np.dtype(real).itemsize, real.__name__

            def make(*args, **kw):
                if kw or len(args) > 1:
                    raise TypeError(f"np.{name}() takes one positional argument in a controller")
                if not args:
                    return real()
                x = args[0]
                t = type(x)
                if t is str:
                    if len(x) > 64:
                        raise ValueError(f"np.{name}() of a string longer than 64 characters")
                    return real(x)
                n = cv(x)
                if t is _ndarray or t is list or t is tuple or t is range:
                    if n * item > _SMALL_BYTES:
                        charge(n * item, f"np.{name}")
                    return check_result(real(x))
                return real(x)

            proxy = scalar_types[real] = _ScalarTypeProxy(real, make, f"numpy.{name}")
            return proxy

        self.scalar_type = scalar_type

    # ----------------------------------------------------------------------------------------------
    # builtins
    # ----------------------------------------------------------------------------------------------
    def builtins(self) -> dict:
        charge, fail, max_bits, work, order_key = self.charge, self.fail, self.max_bits, self.work, self.order_key
        st, max_sort, max_ticks, check_time = self.st, self.max_sort, int(self.lim["max_ticks"]), self.check_time
        ipow = self.binops["pow"]
        real_range, real_sum, real_pow, real_round = range, sum, pow, round

        def g_range(*args):
            r = real_range(*args)
            if len(r) > max_ticks:
                fail(SandboxResourceError, f"range of {len(r)} elements (limit {max_ticks})")
            return r

        def g_sum(iterable, /, start=0):
            check_time()
            if not isinstance(start, (int, float, complex, np.number, np.ndarray)):
                raise TypeError("sum() of lists/strings is not allowed in a controller; use np.concatenate")
            t = type(iterable)
            if t is list or t is tuple:
                n = 0
                for x in iterable[:64]:
                    if type(x) is _ndarray:
                        n += x.nbytes
                if n and len(iterable) > 64:
                    n = n * len(iterable) / 64
                if n > 256 << 20:
                    fail(SandboxResourceError, "sum() over this many array elements is too expensive")
            return real_sum(iterable, start)

        def g_pow(base, exp, mod=None):
            if mod is not None:
                for v in (base, exp, mod):
                    if type(v) is int and v.bit_length() > max_bits:
                        fail(SandboxResourceError, f"pow() with an integer of more than {max_bits} bits")
                if type(exp) is int and type(mod) is int and exp.bit_length() * max(mod.bit_length(), 1) > 4 * max_bits * 64:
                    fail(SandboxResourceError, "pow() with these sizes is too expensive")
                if any(type(v) is _ndarray for v in (base, exp, mod)):
                    raise TypeError("three-argument pow() of arrays is not allowed")
                return real_pow(base, exp, mod)
            return ipow(base, exp)

        def g_divmod(a, b):
            if type(a) is int and type(b) is int:
                self.check_division(a, b)
            return divmod(a, b)

        def g_round(number, ndigits=None):
            if ndigits is None:
                return real_round(number)
            if abs(int(ndigits)) > 400:
                raise ValueError("round(): ndigits out of range for a controller")
            return real_round(number, ndigits)

        def small_str(a):
            t = type(a)
            if t is str:
                return a[:2000]
            if t in _SCALARS or a is None or (t is int and a.bit_length() <= 4096):
                return str(a)
            if t is _ndarray and a.size <= 100:
                return str(a)
            return bounded_repr(a, 2000)

        def g_print(*args, sep=" ", end="\n", **_):
            sep = sep[:10] if type(sep) is str else " "
            st.printed.append(bounded_text(sep.join(small_str(a) for a in args[:20]), 2000))

        def check_order_args(args, key, sorting=False):
            self.check_time()
            if len(args) > 1 and key is None:
                self.check_str_order(args, sorting)
            if len(args) == 1:
                it = args[0]
                t = type(it)
                if t in _DICT_VIEWS:
                    if len(it) > max_sort:
                        fail(SandboxResourceError, f"{len(it)} items to order (limit {max_sort})")
                    it, t = list(it), list
                if t in _CONT or t is _ndarray:
                    n = len(it)
                    if n > max_sort and t is not _ndarray:
                        fail(SandboxResourceError, f"{n} items to order (limit {max_sort})")
                    if key is None and t in (list, tuple) and n and type(it[0]) in _CONT and work(it) > 2e6:
                        fail(SandboxResourceError, "ordering these nested containers is too expensive")
                    if key is None and t is not _ndarray:
                        self.check_str_order(it, sorting)
            elif any(type(a) in _CONT for a in args) and work(list(args)) > 2e6:
                fail(SandboxResourceError, "ordering these nested containers is too expensive")

        def g_max(*args, key=None, **kw):
            check_order_args(args, key)
            return max(*args, key=order_key(key), **kw) if key is not None else max(*args, **kw)

        def g_min(*args, key=None, **kw):
            check_order_args(args, key)
            return min(*args, key=order_key(key), **kw) if key is not None else min(*args, **kw)

        def g_sorted(iterable, /, *, key=None, reverse=False):
            if type(iterable) is _GIter:
                iterable = self.types["list"](iterable)
            check_order_args((iterable,), key, sorting=True)
            n = len(iterable) if hasattr(iterable, "__len__") else 0
            if n > 256:
                charge(n * 8, "a sorted list")
            return sorted(iterable, key=order_key(key), reverse=reverse)

        def g_all(iterable, /):
            check_time()
            return all(iterable)

        def g_any(iterable, /):
            check_time()
            return any(iterable)

        b = {n: getattr(builtins, n) for n in _PLAIN_BUILTINS + _EXCEPTIONS}
        b.update(all=g_all, any=g_any, range=g_range, sum=g_sum, pow=g_pow, divmod=g_divmod, round=g_round, print=g_print, max=g_max, min=g_min,
                 sorted=g_sorted, **self.iters, **self.types)
        b["__import__"] = self._import
        return b

    # ----------------------------------------------------------------------------------------------
    # numpy and math
    # ----------------------------------------------------------------------------------------------
    def _np_guard(self, fn, name, estimate=None, kw_allowed=NP_KEYWORDS):
        check_args, check_result, charge = self.check_args, self.check_result, self.charge

        needs_out = isinstance(fn, np.ufunc) or name == "clip"

        check_time = self.check_time

        def guarded(*args, **kwargs):
            check_time()
            if len(args) > 64:  # np.atleast_1d(*many), np.broadcast_arrays(*many): an array object per argument
                charge(len(args) * 120, f"np.{name} of {len(args)} arguments")
            n = check_args(args, kwargs, kw_allowed)
            if needs_out and "where" in kwargs and kwargs.get("out") is None:
                raise TypeError(_WHERE_NEEDS_OUT)
            if estimate is not None:
                estimate(args, kwargs)
            elif n * 8 > _SMALL_BYTES:
                charge(n * 8, f"np.{name}")
            return check_result(fn(*args, **kwargs))

        guarded.__name__ = name
        guarded.__qualname__ = f"np.{name}"
        return guarded

    def _shape_elems(self, shape) -> int:
        if type(shape) is int or isinstance(shape, np.integer):
            return max(int(shape), 0)
        dims = list(shape) if isinstance(shape, (list, tuple)) else [shape]
        if len(dims) > 32:
            raise ValueError("too many dimensions")
        n = 1
        for d in dims:
            if type(d) is not int and not isinstance(d, np.integer):
                raise TypeError("array dimensions must be integers")
            n *= max(int(d), 0)
        return n

    def numpy_proxy(self) -> SafeModule:
        charge, fail, check_dtype, cv = self.charge, self.fail, self.check_dtype, self.cv
        shape_elems, guard = self._shape_elems, self._np_guard
        itemsize = lambda dt, default=8: check_dtype(dt).itemsize if dt is not None else default  # noqa: E731

        def est_create(pos_dtype):
            def est(args, kw):
                shape = args[0] if args else kw.get("shape", 1)
                dt = kw.get("dtype", args[pos_dtype] if len(args) > pos_dtype else None)
                charge(shape_elems(shape) * itemsize(dt), "an array")
            return est

        def est_like(args, kw, first=1):
            # numpy's order: (a, dtype, order, subok, shape); full_like has fill_value before dtype
            proto = args[0] if args else kw.get("a")
            shape = kw.get("shape", args[first + 3] if len(args) > first + 3 else None)
            n = shape_elems(shape) if shape is not None else int(np.size(proto))
            dt = kw.get("dtype", args[first] if len(args) > first else None)
            charge(n * itemsize(dt, np.asarray(proto).itemsize if type(proto) is _ndarray else 8), "an array")

        def est_arange(args, kw):
            args = [a.item() if type(a) is _ndarray and a.ndim == 0 else a for a in args]
            kw = {k: (v.item() if type(v) is _ndarray and v.ndim == 0 else v) for k, v in kw.items()}
            nums = [a for a in args if isinstance(a, (int, float, np.number)) and not isinstance(a, bool)]
            start, stop, step = 0, None, 1
            if len(nums) == 1:
                stop = nums[0]
                step = kw.get("step", 1)
            elif len(nums) >= 2:
                start, stop = nums[0], nums[1]
                step = nums[2] if len(nums) > 2 else kw.get("step", 1)
            stop = kw.get("stop", stop)
            if stop is None or not step:
                return
            n = (stop - start) / step
            if not math.isfinite(n):
                raise ValueError("arange of infinite length")
            charge(max(int(math.ceil(n)), 0) * 8, "np.arange")

        def est_linspace(args, kw):
            num = kw.get("num", args[2] if len(args) > 2 else 50)
            ends = [np.shape(e) for e in (args[:2] or (kw.get("start"), kw.get("stop")))]
            n = _broadcast_elems(*ends) or 1
            charge(max(int(num), 0) * n * 8, "np.linspace")

        def est_eye(args, kw):
            n = args[0] if args else kw.get("N", 1)
            m = kw.get("M", args[1] if len(args) > 1 else None)
            charge(max(int(n), 0) * max(int(m if m is not None else n), 0) * 8, "np.eye")

        def est_identity(args, kw):
            n = int(args[0] if args else kw.get("n", 1))
            charge(max(n, 0) ** 2 * 8, "np.identity")

        def est_tile(args, kw):
            a = args[0] if args else kw.get("A")
            reps = args[1] if len(args) > 1 else kw.get("reps", 1)
            charge(int(np.size(a)) * shape_elems(reps) * 8, "np.tile")

        def est_repeat(args, kw):
            a = args[0] if args else kw.get("a")
            r = np.asarray(args[1] if len(args) > 1 else kw.get("repeats", 1))
            if r.dtype.kind not in "iub":
                raise TypeError("repeats must be integers")
            n = (int(np.size(a)) * int(r.max()) if r.ndim == 0 else int(r.sum()) * max(int(np.size(a)) // max(r.size, 1), 1)) if r.size else 0
            charge(n * 8, "np.repeat")

        def est_outer(args, kw):
            charge(int(np.size(args[0])) * int(np.size(args[1])) * 16 if len(args) >= 2 else 0, "np.outer")

        def est_diag(args, kw):
            v = args[0] if args else kw.get("v")
            k = int(args[1] if len(args) > 1 else kw.get("k", 0))
            if np.ndim(v) == 1:
                charge((int(np.size(v)) + abs(k)) ** 2 * 8, "np.diag")

        def est_matmul(args, kw):
            if len(args) >= 2:
                self.matmul_check(args[0], args[1])

        def est_broadcast(args, kw):
            shapes = [np.shape(a) for a in args if type(a) is _ndarray or type(a) in (list, tuple)]
            shapes += [np.shape(v) for k, v in kw.items() if k in ("where", "x", "a_min", "a_max", "min", "max")
                       and (type(v) is _ndarray or type(v) in (list, tuple))]
            if len(shapes) >= 2:
                n = _broadcast_elems(*shapes)
                if n is None:
                    return
            elif shapes:
                n = _prod(shapes[0])
            else:
                return
            if n * 16 > _SMALL_BYTES:
                charge(n * 16, "a broadcast array")

        def est_polyfit(args, kw):
            x = args[0] if args else kw.get("x")
            deg = int(args[2] if len(args) > 2 else kw.get("deg", 1))
            n = int(np.size(x))
            if deg < 0 or deg > 64:
                raise ValueError("polyfit degree must be between 0 and 64 in a controller")
            charge(n * (deg + 1) * 8 * 3, "np.polyfit")

        def est_polyval(args, kw):
            p = args[0] if args else kw.get("p")
            x = args[1] if len(args) > 1 else kw.get("x")
            if int(np.size(p)) > _POLY_COEFFS or int(np.size(p)) * int(np.size(x)) > _MATMUL_FLOPS:
                fail(SandboxResourceError, f"np.polyval of this size is too expensive (at most {_POLY_COEFFS} "
                                           f"coefficients and {_MATMUL_FLOPS:.0e} coefficient-element products)")
            charge(int(np.size(x)) * 8 * 2, "np.polyval")

        def est_join(args, kw):
            seq = args[0] if args else kw.get("arrays", kw.get("tup", ()))
            n = 0
            for a in seq if type(seq) in (list, tuple) else (seq,):
                n += int(np.size(a)) if type(a) is _ndarray else cv(a)
            charge(n * 16, "a joined array")

        def est_append(args, kw):
            charge(sum(int(np.size(a)) if type(a) is _ndarray else cv(a) for a in args[:2]) * 16, "np.append")

        def est_nonzero(args, kw):
            a = args[0] if args else kw.get("a")
            if type(a) is _ndarray:
                charge(_nonzero_index_bytes(a), "the indices of nonzero elements")

        def est_diff(args, kw):
            a = args[0] if args else kw.get("a")
            order = kw.get("n", args[1] if len(args) > 1 else 1)
            if type(order) is not int and not isinstance(order, np.integer):
                raise TypeError("np.diff: n must be an integer")
            axis_len = np.shape(a)[kw.get("axis", -1)] if np.ndim(a) else 1
            if int(order) > max(axis_len, 1):  # numpy loops n times in Python, past an empty result
                raise ValueError(f"np.diff: order {int(order)} is larger than the axis ({axis_len})")
            charge(int(np.size(a)) * 8, "np.diff")

        def est_gradient(args, kw):
            f = args[0] if args else kw.get("f")
            if type(f) is _ndarray:  # one float64 array of f's size per axis
                charge(f.size * max(f.ndim, 1) * 8, "np.gradient")

        estimates = {
            "gradient": est_gradient, "diff": est_diff, "nonzero": est_nonzero, "argwhere": est_nonzero, "flatnonzero": est_nonzero,
            "zeros": est_create(1), "ones": est_create(1), "empty": est_create(1), "full": est_create(2),
            "zeros_like": est_like, "ones_like": est_like, "empty_like": est_like,
            "full_like": lambda args, kw: est_like(args, kw, first=2),
            "arange": est_arange, "linspace": est_linspace, "eye": est_eye, "identity": est_identity,
            "tile": est_tile, "repeat": est_repeat, "outer": est_outer, "diag": est_diag, "dot": est_matmul,
            "matmul": est_matmul, "inner": est_matmul, "vdot": est_matmul, "polyfit": est_polyfit,
            "polyval": est_polyval, "concatenate": est_join, "stack": est_join, "hstack": est_join,
            "vstack": est_join, "column_stack": est_join, "append": est_append,
        }
        for n in ("add subtract multiply divide true_divide floor_divide power float_power mod fmod remainder maximum "
                  "minimum fmax fmin arctan2 hypot copysign logical_and logical_or logical_xor greater greater_equal "
                  "less less_equal equal not_equal isclose allclose where clip cross heaviside bitwise_and bitwise_or "
                  "bitwise_xor interp select array_equal").split():
            estimates[n] = est_broadcast
        real = {"empty": np.zeros, "empty_like": np.zeros_like}  # never hand out uninitialised memory
        ns = {}
        for n in _NP_FUNCS:
            fn = real.get(n) or getattr(np, n, None)
            if fn is None:
                continue
            ns[n] = guard(fn, n, estimates.get(n))
        for n in _NP_CONSTS:
            if hasattr(np, n):
                ns[n] = getattr(np, n)
        for n in _NP_TYPES:
            if hasattr(np, n):
                ns[n] = self.scalar_type(getattr(np, n))

        def no_ndarray(*args, **kwargs):
            raise TypeError("np.ndarray(...) is not available in a controller; use np.zeros or np.array")

        ns["ndarray"] = _TypeProxy(np.ndarray, no_ndarray, "numpy.ndarray")
        ns["linalg"] = self._linalg_proxy()
        ns["random"] = self._random_proxy()
        return SafeModule("numpy", ns)

    def _linalg_proxy(self) -> SafeModule:
        fail, guard, charge = self.fail, self._np_guard, self.charge

        def est(args, kw, name=""):
            for a in args[:2]:
                if type(a) is _ndarray:
                    if a.ndim < 2:
                        continue
                    s = a.shape
                else:
                    s = np.shape(a)
                if len(s) >= 2:
                    m, n = s[-2], s[-1]
                    batch = _prod(s[:-2])
                    if batch * m * n * min(m, n) > _LINALG_FLOPS:
                        fail(SandboxResourceError, f"linear algebra on a {s} array is too expensive for a controller")
                    full = (name == "svd" and kw.get("full_matrices", args[1] if len(args) > 1 else True) is not False
                            or name == "qr" and kw.get("mode", args[1] if len(args) > 1 else "reduced") == "complete")
                    if full:  # svd's u and vh, qr's complete q: m x m and n x n, larger than the input
                        charge(batch * (m * m + n * n) * 8, f"np.linalg.{name}'s full factors")

        ns = {n: guard(getattr(np.linalg, n), f"linalg.{n}", functools.partial(est, name=n))
              for n in _LINALG if hasattr(np.linalg, n)}
        ns["LinAlgError"] = np.linalg.LinAlgError
        return SafeModule("numpy.linalg", ns)

    def _random_proxy(self) -> SafeModule:
        charge, shape_elems = self.charge, self._shape_elems
        rs = np.random.RandomState(int(self.lim.get("seed", 0)))  # the controller's own generator

        def sized(name, size_pos):
            fn = getattr(rs, name)

            def est(args, kw):
                size = kw.get("size", args[size_pos] if len(args) > size_pos else None)
                if size is not None:
                    charge(shape_elems(size) * 8, f"np.random.{name}")
                else:  # the parameters' broadcast shape
                    shapes = [np.shape(a) for a in (*args[:size_pos], *kw.values())]
                    n = _broadcast_elems(*shapes)
                    if n is not None:
                        charge(n * 8, f"np.random.{name}")
            return self._np_guard(fn, f"random.{name}", est)

        def dims(name):
            fn = getattr(rs, name)

            def est(args, kw):
                charge(shape_elems(args) * 8 if args else 8, f"np.random.{name}")
            return self._np_guard(fn, f"random.{name}", est)

        return SafeModule("numpy.random", dict(
            uniform=sized("uniform", 2), normal=sized("normal", 2), random=sized("random", 0),
            standard_normal=sized("standard_normal", 0), randint=sized("randint", 2),
            rand=dims("rand"), randn=dims("randn"),
        ))

    def math_proxy(self) -> SafeModule:
        fail, max_bits = self.fail, self.max_bits
        ns = {n: getattr(math, n) for n in _MATH if hasattr(math, n)}
        real_mpow = math.pow

        def isqrt(n):
            if type(n) is int and n.bit_length() > max_bits:
                fail(SandboxResourceError, f"math.isqrt of more than {max_bits} bits")
            return math.isqrt(n)

        def gcd(*ints):
            for v in ints:
                if type(v) is int and v.bit_length() > max_bits:
                    fail(SandboxResourceError, f"math.gcd of more than {max_bits} bits")
            return math.gcd(*ints)

        def fsum(it):
            if type(it) is _GIter:
                return math.fsum(it)
            if hasattr(it, "__len__") and len(it) > int(self.lim["max_ticks"]):
                fail(SandboxResourceError, "math.fsum of too many items")
            return math.fsum(it)

        ns.update(isqrt=isqrt, gcd=gcd, fsum=fsum, pow=real_mpow)
        return SafeModule("math", ns)

    def wrap_allowed(self, name: str, fn):
        """An allowed function (e.g. a code-template primitive): arguments checked like numpy's, numeric results."""
        check_args, check_result = self.check_args, self.check_result

        def call(*args, **kwargs):
            check_args(args, kwargs, None)
            return check_result(fn(*args, **kwargs))

        call.__name__ = name
        return call

    def _import(self, name, globals=None, locals=None, fromlist=(), level=0):
        # bound as __import__ in the restricted builtins; the static check allows only these names
        mods = self._modules
        if level or name not in mods:
            raise ImportError(f"import of {bounded_text(str(name), 40)!r} is not allowed")
        if fromlist:
            return mods[name]
        return mods[name.split(".")[0]]


# --------------------------------------------------------------------------------------------
# measuring module-level state
# --------------------------------------------------------------------------------------------
_SCALAR_SIZES = {float: 24, bool: 28, complex: 32, type(None): 16}
_ITER_TYPES = (map, filter, zip, enumerate, reversed)


def state_bytes(roots, budget_nodes: int = 200_000, check_time=None) -> float:
    """Bytes held by ``roots`` (the controller's globals, function defaults and closures, iterators,
    stored exceptions and their frames), counted once per object; ``inf`` when too many to count."""
    seen = set()
    stack = list(roots)
    total = 0
    nodes = 0
    getsizeof = sys.getsizeof
    while stack:
        o = stack.pop()
        key = id(o)
        if key in seen:
            continue
        seen.add(key)
        nodes += 1
        if nodes > budget_nodes:
            return float("inf")
        if check_time is not None and nodes & 4095 == 0:
            check_time()
        t = type(o)
        if t in _SCALAR_SIZES:
            total += _SCALAR_SIZES[t]
        elif t is int:
            total += 28 + o.bit_length() // 8
        elif t is str:
            total += getsizeof(o)
        elif t is _ndarray:
            total += 112 + (o.nbytes if o.base is None else 0)
            if o.base is not None:
                stack.append(o.base)
        elif t is list or t is tuple or t is set or t is frozenset:
            total += getsizeof(o)
            kinds = set(map(type, o)) if len(o) > 64 else None
            if kinds is not None and kinds <= {float, int, bool}:
                total += len(o) * 32
            else:
                stack.extend(o)
        elif t is dict:
            total += getsizeof(o)
            stack.extend(o.keys())
            stack.extend(o.values())
        elif t is _GIter:
            stack.append(o._it)
        elif t in _ITER_TYPES:
            total += 64
            stack.extend(gc.get_referents(o))
        elif t.__name__ == "function" and getattr(o, "__code__", None) is not None \
                and o.__code__.co_filename == CODE_FILENAME:
            total += 160
            stack.extend(o.__defaults__ or ())
            stack.extend((o.__kwdefaults__ or {}).values())
            for cell in o.__closure__ or ():
                try:
                    stack.append(cell.cell_contents)
                except ValueError:
                    pass
        elif isinstance(o, BaseException):
            total += 100
            stack.extend(o.args)
            tb = o.__traceback__
            steps = 0
            while tb is not None and steps < 1000:
                fr = tb.tb_frame
                if fr.f_code.co_filename == CODE_FILENAME:
                    stack.extend(fr.f_locals.values())
                tb = tb.tb_next
                steps += 1
            for e in (o.__context__, o.__cause__):
                if e is not None:
                    stack.append(e)
        elif t.__name__ == "generator":
            fr = o.gi_frame
            if fr is not None and fr.f_code.co_filename == CODE_FILENAME:
                stack.extend(fr.f_locals.values())
        elif t.__name__ in ("builtin_function_or_method", "method"):
            s = getattr(o, "__self__", None)
            if isinstance(s, (list, dict, set, _ndarray, str, tuple)):
                stack.append(s)
        elif t.__name__ == "function" and getattr(o, "__closure__", None):
            # a wrapper the guards made (``x.copy`` read as a value): what it closes over, not its code
            total += 160
            for cell in o.__closure__:
                try:
                    v = cell.cell_contents
                except ValueError:
                    continue
                if not callable(v):
                    stack.append(v)
        elif t in _DICT_VIEWS or t.__name__.endswith("iterator"):
            total += 64
            stack.extend(r for r in gc.get_referents(o) if type(r) is not type)
        elif t is range or t is slice:
            total += 48
        elif isinstance(o, _generic):
            total += 32
    return total
