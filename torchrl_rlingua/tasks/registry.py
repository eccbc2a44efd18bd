"""The task registry: one place that knows every task, its env, layouts, goals and controllers.

Built-in tasks are declared next to their envs (``torchrl_rlingua.envs.panda``,
``torchrl_rlingua.envs.robosuite_tasks.registration``, ``torchrl_rlingua.envs.fetch``), which this
module imports by name the first time a task is looked up, so importing the registry stays cheap.
Other packages add tasks with :func:`register_task`, through the ``torchrl_rlingua.tasks``
entry-point group, or by naming ``"package.module:TaskName"`` (the module is imported, and is
expected to register ``TaskName``).
"""
from __future__ import annotations

import difflib
import importlib
import re
from importlib.metadata import entry_points
from typing import Optional

from .spec import TaskSpec

#: Modules that register the built-in tasks when imported.
BUILTIN_PROVIDERS = (
    "torchrl_rlingua.envs.panda",
    "torchrl_rlingua.envs.robosuite_tasks.registration",
    "torchrl_rlingua.envs.fetch",
)

_TASKS: dict[str, TaskSpec] = {}
_VERSION_SUFFIX = re.compile(r"-v\d+$")
_loaded_builtins = False


class UnknownTaskError(KeyError):
    """No registered task has this name."""

    def __str__(self) -> str:
        return str(self.args[0])


def register_task(spec: TaskSpec, *, replace: bool = False) -> TaskSpec:
    """Add ``spec`` to the registry (``replace=True`` to redefine a name)."""
    if not isinstance(spec, TaskSpec):
        raise TypeError(f"register_task takes a TaskSpec, got {type(spec).__name__}")
    taken = {_key(n) for n in (spec.name, *spec.aliases)} & set(_index())
    if taken and not replace and _TASKS.get(spec.name) is not spec:
        raise ValueError(f"task name(s) {sorted(taken)} already registered (pass replace=True to redefine)")
    if replace:
        unregister_task(spec.name, missing_ok=True)
    _TASKS[spec.name] = spec
    return spec


def unregister_task(name: str, *, missing_ok: bool = False) -> None:
    """Remove a task (tests, notebooks)."""
    if name not in _TASKS and not missing_ok:
        raise UnknownTaskError(f"unknown task {name!r}")
    _TASKS.pop(name, None)


def _key(name: str) -> str:
    return name.lower()


def _index() -> dict[str, str]:
    index = {}
    for spec in _TASKS.values():
        for n in (spec.name, *spec.aliases):
            index[_key(n)] = spec.name
    return index


def _load_builtins() -> None:
    global _loaded_builtins
    if _loaded_builtins:
        return
    _loaded_builtins = True
    for module in BUILTIN_PROVIDERS:
        importlib.import_module(module)
    for ep in entry_points(group="torchrl_rlingua.tasks"):
        ep.load()


def get_task(name: str) -> TaskSpec:
    """The spec of a registered task: by name, alias (case-insensitive, ``"-v3"``-style suffixes
    ignored), or ``"package.module:TaskName"`` (imports the module first)."""
    if not isinstance(name, str) or not name:
        raise UnknownTaskError(f"a task name must be a non-empty string, got {name!r}")
    if ":" in name:
        module, _, name = name.partition(":")
        try:
            importlib.import_module(module)
        except (ImportError, ValueError) as err:  # ValueError: an empty or relative module name
            raise UnknownTaskError(f"cannot import {module!r} to find task {name!r}: {err}") from None
    _load_builtins()
    index = _index()
    for candidate in (name, _VERSION_SUFFIX.sub("", name)):
        if _key(candidate) in index:
            return _TASKS[index[_key(candidate)]]
    names = task_names()
    raise UnknownTaskError(f"unknown task {name!r}{did_you_mean(name, names)}; registered: {', '.join(names)}")


def did_you_mean(name: str, names) -> str:
    """``" (did you mean 'X'?)"`` for the one of ``names`` closest to ``name`` (case aside), else ``""``."""
    by_key = {_key(n): n for n in names}
    close = difflib.get_close_matches(_key(name), list(by_key), n=1, cutoff=0.75)
    return f" (did you mean {by_key[close[0]]!r}?)" if close else ""


def task_names(family: Optional[str] = None) -> list[str]:
    """Registered task names (of one family), in registration order."""
    _load_builtins()
    return [n for n, s in _TASKS.items() if family is None or s.family == family]
