"""Find a task's controller: a shipped one by variant name, or a ``.py`` file compiled in the sandbox."""
from __future__ import annotations

import hashlib
import importlib
import re
from pathlib import Path
from typing import Callable, Optional, Sequence

from ..sandbox import SandboxIsolationError, UnsafeCodeError, compile_controller
from ..sandbox.errors import controller_error_summary
from ..tasks import TaskSpec, did_you_mean, get_task, resolve_ref

__all__ = ["UnknownVariantError", "ControllerFileError", "load_controller_file", "load_task_controller",
           "read_controller_header", "read_controller_source", "controller_file_sha256"]


class UnknownVariantError(ValueError):
    """A controller variant name the task does not ship."""


class ControllerFileError(ValueError):
    """A controller file that cannot be used: not Python source text, or its module body fails
    (raises, runs past its time limit or allocates past its memory limit)."""


def controller_file_sha256(path) -> str:
    """The hex SHA-256 of a controller file's bytes (what a run records, so that it never plays another file)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def read_controller_source(path, *, sha256: Optional[str] = None) -> str:
    """The text of a controller file (UTF-8, a byte-order mark allowed, as Python reads source).

    ``sha256``: the hash the file must have (the one its run recorded); another file's bytes raise
    :class:`ControllerFileError`. The text is decoded from the bytes that were hashed."""
    data = Path(path).read_bytes()
    if sha256 is not None and hashlib.sha256(data).hexdigest() != sha256.lower():
        raise ControllerFileError(f"{path} is not the file the run was trained with (its SHA-256 is "
                                  f"{hashlib.sha256(data).hexdigest()[:12]}..., the run recorded {sha256[:12]}...): a run "
                                  "only plays its own controller; restore that file, or train a new run with this one")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise ControllerFileError(f"{path} is not a Python source file: not UTF-8 text "
                                  f"(byte {err.start} is 0x{data[err.start]:02x})") from None

_HEADER = re.compile(r"^#\s*rlingua-(task|inputs|design):\s*(.+?)\s*$", re.MULTILINE)


_HEADER_TASK = re.compile(r"[A-Za-z][A-Za-z0-9_\-]{0,63}")


def read_controller_header(source: str) -> dict:
    """``{"task": ..., "inputs": [...], "design": ...}`` from the ``# rlingua-...:`` comment lines (the
    first of each key counts: the header a pipeline writes comes before any the code itself holds)."""
    out = {}
    for key, value in _HEADER.findall(source):
        if key not in out:
            out[key] = [v.strip() for v in value.split(",") if v.strip()] if key == "inputs" else value
    return out


def header_task(source: str) -> Optional[str]:
    """The task a controller file's ``# rlingua-task:`` header names, which may only be a registered task's
    name: a file (or the LLM that wrote it) must not make the host import a module or read a task file,
    which ``--task MODULE:NAME`` / a task file path on the command line may do."""
    task = read_controller_header(source).get("task")
    if task is not None and not _HEADER_TASK.fullmatch(task):
        from ..sandbox.errors import bounded_text

        raise ControllerFileError(f"the file's '# rlingua-task:' header names {bounded_text(task, 80)!r}: a header may "
                                  "only name a registered task (pass --task to use a task module or task file)")
    return task


def _primitives(spec: Optional[TaskSpec]) -> dict:
    """``{name: function}`` of the task's code-template primitives (the module's public functions)."""
    if spec is None or not spec.controller_primitives:
        return {}
    module = importlib.import_module(spec.controller_primitives)
    return {n: getattr(module, n) for n in module.PRIMITIVE_NAMES}


def load_controller_file(
    path,
    *,
    task: Optional[str] = None,
    inputs: Optional[Sequence[str]] = None,
    entry: str = "controller",
    sha256: Optional[str] = None,
    **sandbox_kwargs,
) -> Callable:
    """Read ``path`` and return its ``entry`` function compiled by :func:`~torchrl_rlingua.sandbox.compile_controller`.

    The allowed inputs are ``inputs``, else the named inputs of the task (``task`` or the file's
    ``# rlingua-task:`` header), else the ``# rlingua-inputs:`` header; a file with none of these is
    compiled without the input check. The task's code-template primitives (if it has any) are
    exposed by name. Nothing in the file runs outside the sandbox; refused code raises
    :class:`~torchrl_rlingua.sandbox.UnsafeCodeError`, and a module body that fails raises
    :class:`ControllerFileError` with the sandbox's error as its cause. ``sha256``: the hash the file
    must have (:func:`read_controller_source`).
    """
    path = Path(path)
    source = read_controller_source(path, sha256=sha256)
    header = read_controller_header(source)
    task = task or header_task(source)
    spec = get_task(task) if task else None
    if inputs is None and spec is not None:
        inputs = list(spec.observations.names)
    if inputs is None:
        inputs = header.get("inputs")
    if "allowed_names" not in sandbox_kwargs:
        sandbox_kwargs["allowed_names"] = _primitives(spec)
    try:
        fn = compile_controller(source, entry=entry, inputs=inputs, **sandbox_kwargs)
    except (UnsafeCodeError, SandboxIsolationError):
        raise
    except Exception as err:  # noqa: BLE001 - the file's module body failed (rebuilt by the sandbox)
        raise ControllerFileError(f"{path}: {controller_error_summary(f'{type(err).__name__}: {err}', source)}") from err
    fn.path = str(path)
    return fn


def load_task_controller(task: str | TaskSpec, path: Optional[str] = None, *, variant: Optional[str] = None,
                         sha256: Optional[str] = None, **sandbox_kwargs) -> Callable:
    """The controller to start from: the file at ``path`` (sandboxed; with ``sha256``, only if its bytes
    hash to it), else the task's shipped ``variant`` (its default, the polished controller, when None)."""
    spec = task if isinstance(task, TaskSpec) else get_task(task)
    if path is not None:
        if variant is not None:
            raise ValueError("give a controller file or a variant name, not both")
        return load_controller_file(path, task=spec.name, sha256=sha256, **sandbox_kwargs)
    if not spec.controllers:
        raise ValueError(f"task {spec.name!r} ships no controller: pass a controller file")
    name = variant or next(iter(spec.controllers))
    if name not in spec.controllers:
        raise UnknownVariantError(f"task {spec.name!r} has no controller variant {name!r}"
                                  f"{did_you_mean(name, spec.controllers)}; it has {list(spec.controllers)}")
    return resolve_ref(spec.controllers[name])
