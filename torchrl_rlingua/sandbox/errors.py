"""The sandbox's exceptions, the :class:`Violation` record, and bounded error text.

Everything a controller can make the host *format* (exception messages, refused-code reports) is
built here with a hard size limit and with control characters escaped, so a hostile controller
cannot make the caller build megabytes of traceback text or print terminal escapes, and a refusal
never echoes the refused file's content (the offending line stays available as
:attr:`Violation.line` data).
"""
from __future__ import annotations

import re
from typing import Optional, Sequence

__all__ = ["Violation", "UnsafeCodeError", "ControllerTimeoutError", "SandboxResourceError", "SandboxIsolationError",
           "MAX_ERROR_CHARS", "bounded_text", "bounded_repr", "describe_exception", "exception_from_description",
           "CODE_FILENAME", "controller_error_summary"]

#: the longest message of an exception that reaches the host from controller code
MAX_ERROR_CHARS = 1500
#: the file name controller code is compiled under (tracebacks and messages point at it)
CODE_FILENAME = "<llm-controller>"
_CODE_FRAME = re.compile(r'File "' + re.escape(CODE_FILENAME) + r'", line (\d+)')
_CODE_FRAME_NOTE = re.compile(r'\s*\(File "' + re.escape(CODE_FILENAME) + r'", line \d+(, in [^)]*)?\)')


def controller_error_summary(text: Optional[str], source: Optional[str] = None) -> str:
    """One line for a controller's error (its traceback or message): the last line, plus the line of
    controller code it points at when ``source`` is given: ``"ZeroDivisionError: ... (at line 7: x = a / b)"``."""
    if not text:
        return ""
    lines = [ln for ln in text.strip().splitlines() if ln.strip()]
    last = lines[-1].strip() if lines else text.strip()
    frames = _CODE_FRAME.findall(text)
    if frames and source:
        n = int(frames[-1])
        src = source.splitlines()
        if 0 < n <= len(src):
            return f"{_CODE_FRAME_NOTE.sub('', last)} (at line {n}: {bounded_text(src[n - 1].strip(), 200)})"
    return last


_ESCAPES = {9: "\\t", 10: "\\n", 13: "\\r"}


def bounded_text(text: str, limit: int = 200) -> str:
    """``text`` on one line, at most ``limit`` characters, with every character Python does not call
    printable escaped: control characters (terminal escapes), line and paragraph separators, and the
    invisible ones (bidi controls and marks, zero-width characters, tag characters, private-use,
    unassigned code points and lone surrogates), so that what a reader sees is what a model reads."""
    if not isinstance(text, str):
        text = str(type(text).__name__)
    head = text[: limit + 1]
    if head.isprintable():  # the common case, checked in C: nothing to escape
        return head if len(text) <= limit else head[:limit] + f"... [{len(text)} chars]"
    out = []
    for ch in head:
        if ch.isprintable():
            out.append(ch)
            continue
        o = ord(ch)  # no codec below: this also runs in the worker
        out.append(_ESCAPES.get(o) or (f"\\x{o:02x}" if o < 0x100 else f"\\u{o:04x}" if o < 0x10000 else f"\\U{o:08x}"))
    s = "".join(out)
    if len(text) > limit or len(s) > limit:
        s = s[:limit] + f"... [{len(text)} chars]"
    return s


def bounded_repr(x, limit: int = 200, _depth: int = 0) -> str:
    """A short description of ``x`` that never calls code of the object and never builds large strings."""
    try:
        return bounded_text(_brepr(x, limit, _depth), limit)
    except Exception:  # noqa: BLE001 - describing must not fail
        return f"<{type(x).__name__}>"


def _brepr(x, limit: int, depth: int) -> str:
    t = type(x)
    if x is None or t is bool:
        return repr(x)
    if t is int:
        if x.bit_length() > 200:
            return f"<int of {x.bit_length()} bits>"
        return repr(x)
    if t is float:
        return repr(x)
    if t is complex:
        return repr(x)
    if t is str:
        return repr(x[: limit + 1]) if len(x) <= limit else repr(x[:limit]) + f"... [{len(x)} chars]"
    if t is bytes:
        return repr(x[:limit]) + (f"... [{len(x)} bytes]" if len(x) > limit else "")
    if t in (list, tuple, set, frozenset):
        if depth >= 3:
            return f"<{t.__name__} of {len(x)}>"
        items = []
        n = 0
        for v in (x if t in (list, tuple) else list(x)[:8]):
            if n >= 8:
                break
            items.append(_brepr(v, max(limit // 4, 16), depth + 1))
            n += 1
        more = f", ... [{len(x)} items]" if len(x) > n else ""
        body = ", ".join(items) + more
        return {list: "[%s]", tuple: "(%s)", set: "{%s}", frozenset: "frozenset({%s})"}[t] % body
    if t is dict:
        if depth >= 3:
            return f"<dict of {len(x)}>"
        items = []
        for i, (k, v) in enumerate(x.items()):
            if i >= 8:
                break
            items.append(_brepr(k, 32, depth + 1) + ": " + _brepr(v, max(limit // 4, 16), depth + 1))
        more = f", ... [{len(x)} items]" if len(x) > 8 else ""
        return "{" + ", ".join(items) + more + "}"
    try:
        import numpy as np
    except ImportError:  # pragma: no cover
        np = None
    if np is not None and isinstance(x, np.ndarray):
        if x.dtype.kind in "biufc" and x.size <= 16:
            return "array(" + repr(x.tolist()) + ")"
        return f"<array shape={tuple(x.shape)} dtype={x.dtype.str}>"
    if np is not None and isinstance(x, np.generic) and x.dtype.kind in "biufc":
        return repr(x.item())
    name = getattr(t, "__name__", "object")
    return f"<{name}>"


# --------------------------------------------------------------------------------------------
# refused code
# --------------------------------------------------------------------------------------------
class Violation:
    """One broken rule at one place in the source. ``line`` holds the offending source line as data;
    it is never part of :meth:`__str__` (errors do not echo the refused code)."""

    __slots__ = ("rule", "message", "lineno", "col", "line")

    def __init__(self, rule: str, message: str, lineno: Optional[int] = None, col: Optional[int] = None, line: str = ""):
        self.rule = bounded_text(str(rule), 40)
        self.message = bounded_text(str(message), 300)
        self.lineno = int(lineno) if isinstance(lineno, int) and not isinstance(lineno, bool) else None
        self.col = int(col) if isinstance(col, int) and not isinstance(col, bool) else None
        self.line = line if isinstance(line, str) else ""

    def __str__(self) -> str:
        where = f"line {self.lineno}" if self.lineno else "module"
        return f"{where}: [{self.rule}] {self.message}"

    def as_dict(self) -> dict:
        return {"rule": self.rule, "message": self.message, "lineno": self.lineno, "col": self.col}

    def __repr__(self) -> str:
        return f"Violation({self.rule!r}, line={self.lineno}, {self.message!r})"


class UnsafeCodeError(ValueError):
    """Controller code was refused. ``violations`` lists every broken rule with its line;
    ``rule``/``lineno`` are those of the first one. The message is one line: rules, lines and short
    descriptions, never the code itself."""

    def __init__(self, violations: Sequence[Violation]):
        self.violations = list(violations) or [Violation("refused", "refused")]
        first = self.violations[0]
        self.rule, self.lineno = first.rule, first.lineno
        shown = self.violations[:5]
        more = len(self.violations) - len(shown)
        text = "controller code refused: " + "; ".join(str(v) for v in shown)
        if more > 0:
            text += f"; and {more} more"
        super().__init__(text)


class ControllerTimeoutError(TimeoutError):
    """A sandboxed call ran past its time limit or instruction budget."""


class SandboxResourceError(MemoryError):
    """A sandboxed call tried to build an object (array, list, string, int) beyond the limits, or the
    worker ran out of memory or died."""


class SandboxIsolationError(RuntimeError):
    """The worker could not be started with the isolation layers required (nothing ran)."""


# --------------------------------------------------------------------------------------------
# errors raised by controller code
# --------------------------------------------------------------------------------------------
#: exception classes that keep their type when they cross from controller code to the host
_PASSED_THROUGH = (
    "ValueError TypeError IndexError KeyError ZeroDivisionError ArithmeticError FloatingPointError OverflowError "
    "LookupError RuntimeError AssertionError NotImplementedError AttributeError NameError UnboundLocalError "
    "RecursionError UnicodeError"
).split()


def _code_line(tb) -> tuple[Optional[int], Optional[str]]:
    line = func = None
    steps = 0
    while tb is not None and steps < 10_000:
        code = tb.tb_frame.f_code
        if code.co_filename == CODE_FILENAME:
            line, func = tb.tb_lineno, code.co_name
        tb = tb.tb_next
        steps += 1
    return line, func


def _message(err: BaseException, limit: int) -> str:
    args = getattr(err, "args", ())
    if not isinstance(args, tuple):
        return bounded_repr(args, limit)
    if len(args) == 1 and type(args[0]) is str and not isinstance(err, KeyError):
        return bounded_text(args[0], limit)
    if len(args) == 1:
        return bounded_repr(args[0], limit)
    if not args:
        return ""
    return bounded_repr(args, limit)


def describe_exception(err: BaseException, limit: int = MAX_ERROR_CHARS) -> dict:
    """``{"kind", "type", "message", "line", "func"}`` for an exception from controller code, with a
    bounded message (no code of the exception's arguments runs)."""
    kind = "error"
    if isinstance(err, UnsafeCodeError):
        kind = "unsafe"
    elif isinstance(err, ControllerTimeoutError):
        kind = "timeout"
    elif isinstance(err, MemoryError):
        kind = "memory"
    elif isinstance(err, RecursionError):
        kind = "error"
    name = type(err).__name__
    try:
        import numpy as np

        if isinstance(err, np.linalg.LinAlgError):
            name = "LinAlgError"
    except ImportError:  # pragma: no cover
        pass
    line, func = _code_line(getattr(err, "__traceback__", None))
    msg = _message(err, limit)
    if kind == "memory" and not msg:
        msg = "out of memory"
    return {"kind": kind, "type": bounded_text(name, 40), "message": msg, "line": line,
            "func": bounded_text(func, 60) if func else None}


def exception_from_description(d: dict) -> BaseException:
    """The host-side exception for a :func:`describe_exception` record (from the worker or in-process)."""
    kind = d.get("kind")
    name = str(d.get("type") or "RuntimeError")
    msg = bounded_text(str(d.get("message") or ""), MAX_ERROR_CHARS)
    line = d.get("line")
    if isinstance(line, int) and not isinstance(line, bool) and line > 0:
        func = d.get("func")
        msg += f' (File "{CODE_FILENAME}", line {line}' + (f", in {bounded_text(str(func), 60)})" if func else ")")
    if kind == "timeout":
        return ControllerTimeoutError(msg or "controller call exceeded its time limit")
    if kind == "memory":
        return SandboxResourceError(msg or "out of memory")
    if name == "LinAlgError":
        import numpy as np

        return np.linalg.LinAlgError(msg)
    if name in _PASSED_THROUGH:
        import builtins

        cls = getattr(builtins, name)
        return cls(msg)
    return RuntimeError(f"{bounded_text(name, 40)}: {msg}")
