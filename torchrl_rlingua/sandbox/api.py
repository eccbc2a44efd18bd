"""``compile_controller``: the sandbox's entry point (static check here, then in-process or in a worker)."""
from __future__ import annotations

import importlib
import inspect
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence, Union

from .checker import check_source
from .policy import SANDBOX_DEFAULTS

__all__ = ["compile_controller", "ImportPath", "ISOLATION_MODES"]

ISOLATION_MODES = ("subprocess", "inprocess")
_CONST_TYPES = (bool, int, float, str, type(None))


class ImportPath(str):
    """An allowed name given by its import path, ``"package.module:qualname"`` (or dotted)."""

    def __new__(cls, path: str):
        if ":" not in path:
            mod, _, qual = path.rpartition(".")
            path = f"{mod}:{qual}"
        return super().__new__(cls, path)


def resolve_import_path(path: str):
    mod, _, qual = path.partition(":")
    obj = importlib.import_module(mod)
    for part in qual.split("."):
        if not part or part.startswith("_"):
            raise ValueError(f"import path {path!r} names a private or empty attribute")
        obj = getattr(obj, part)
    return obj


def _is_const(v, depth=0) -> bool:
    if isinstance(v, _CONST_TYPES):
        return not isinstance(v, int) or isinstance(v, bool) or abs(v) < 2 ** 63
    return isinstance(v, tuple) and depth < 3 and len(v) <= 64 and all(_is_const(x, depth + 1) for x in v)


def split_allowed_names(allowed: Optional[Mapping[str, Any]]) -> tuple[dict, dict, dict]:
    """``(objects, import paths, constants)`` for ``allowed_names``. Values may be functions (passed
    to the worker by their import path, which must lead back to the same object), :class:`ImportPath`
    strings, or immutable constants (numbers, strings, None, small tuples of those)."""
    objects, paths, consts = {}, {}, {}
    for name, value in dict(allowed or {}).items():
        if not isinstance(name, str) or not name.isidentifier() or name.startswith("_"):
            raise ValueError(f"allowed name {name!r} must be a public identifier")
        if isinstance(value, ImportPath):
            objects[name], paths[name] = resolve_import_path(value), str(value)
        elif inspect.isfunction(value) or inspect.isbuiltin(value):
            mod, qual = getattr(value, "__module__", None), getattr(value, "__qualname__", "")
            path = f"{mod}:{qual}"
            ok = bool(mod) and "<" not in qual
            if ok:
                try:
                    ok = resolve_import_path(path) is value
                except (ImportError, AttributeError, ValueError):
                    ok = False
            if not ok:
                raise ValueError(f"allowed name {name!r}: {value!r} cannot be imported by path ({path}); pass "
                                 "module-level functions or ImportPath('package.module:name')")
            objects[name], paths[name] = value, path
        elif _is_const(value):
            objects[name] = consts[name] = value
        else:
            raise TypeError(f"allowed name {name!r} must be a module-level function, an ImportPath or an immutable "
                            f"constant, not a {type(value).__name__}")
    return objects, paths, consts


def compile_controller(
    source: str,
    *,
    entry: str = "controller",
    inputs: Optional[Sequence[str]] = None,
    allowed_names: Optional[Mapping[str, Any]] = None,
    isolation: str = "subprocess",
    time_limit: Optional[float] = None,
    memory_limit_mb: int = 1024,
    allow_missing_layers: Union[bool, Iterable[str]] = (),
    subprocess_prefix: Sequence[str] = (),
    watch_globals: Sequence[str] = ("phase",),
    _worker_options: Optional[Mapping[str, Any]] = None,
    **limits,
) -> Callable:
    """Check controller code and compile it into a sandboxed callable.

    Args:
        source: Python source defining ``def <entry>(<named inputs>) -> np.ndarray`` (module-level
            constants, imports of numpy/math and helper functions are fine).
        entry: the function to return.
        inputs: the task's declared input names; the entry's parameters must be among them (or have
            defaults). ``None`` skips that check.
        allowed_names: extra names the code may use (e.g. the code-template primitives): module-level
            functions, :class:`ImportPath` strings or immutable constants.
        isolation: ``"subprocess"`` (default: the code runs in an isolated worker process, see the
            threat model in ``torchrl_rlingua/llm/README.md``) or ``"inprocess"`` (**trusted code
            only**: the same checks and guards in this process; cheap, but not a security boundary).
        time_limit: CPU seconds per call (default ``SANDBOX_DEFAULTS["time_limit"]``).
        memory_limit_mb: address space the worker may add to what it uses after start-up.
        allow_missing_layers: isolation layers the caller accepts to run without (``True``: any);
            by default the worker refuses to run when any layer could not be applied.
        subprocess_prefix: a command prefix for the worker (e.g. a container runner).
        watch_globals: module-level names whose (small, scalar) values come back with every call of
            a worker, for ``get_global`` (the evaluation reads ``phase``).
        **limits: overrides of the other :data:`SANDBOX_DEFAULTS` entries.

    Returns:
        a callable with the entry's signature. Attributes: ``source``, ``entry``, ``input_names``,
        ``printed``, ``get_global(name)``, ``limits``, ``isolation``; workers also have
        ``call_batch(list of kwargs)``, ``layers`` and ``close()``.

    Raises:
        UnsafeCodeError: the code broke a rule (nothing of it has run).
        ControllerTimeoutError / SandboxResourceError: the module body ran past its limits.
        SandboxIsolationError: the worker could not be started with the required layers.
    """
    unknown = set(limits) - set(SANDBOX_DEFAULTS)
    if unknown:
        raise TypeError(f"unknown sandbox limit(s) {sorted(unknown)}; known: {sorted(SANDBOX_DEFAULTS)}")
    lim = {**SANDBOX_DEFAULTS, **limits}
    if time_limit is not None:
        lim["time_limit"] = float(time_limit)
    if isolation not in ISOLATION_MODES:
        raise ValueError(f"isolation must be one of {ISOLATION_MODES}, got {isolation!r}")
    objects, paths, consts = split_allowed_names(allowed_names)
    check_source(source, entry=entry, inputs=inputs, allowed_names=objects, limits=lim)  # refuse before any start
    if isolation == "inprocess":
        from .inprocess import compile_inprocess

        return compile_inprocess(source, entry=entry, inputs=inputs, allowed_names=objects, limits=lim)
    from .isolation.client import WorkerController
    from .isolation.protocol import encode_value

    spec = {"source": source, "entry": entry, "inputs": list(inputs) if inputs is not None else None, "limits": lim,
            "imports": paths, "consts": {k: encode_value(v) for k, v in consts.items()}, "watch": list(watch_globals)}
    options = {"memory_limit_mb": int(memory_limit_mb), "subprocess_prefix": list(subprocess_prefix),
               "allow_missing_layers": allow_missing_layers if allow_missing_layers is True else sorted(allow_missing_layers),
               **dict(_worker_options or {})}
    return WorkerController(spec, options)
