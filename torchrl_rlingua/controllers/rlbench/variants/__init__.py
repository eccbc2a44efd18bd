"""Imperfect controllers for four RLBench-like tasks (issue 23 §1), next to the polished ones.

Each file ``<task>_<variant>.py`` is self-contained code-template source, what an LLM answering the
code-template prompt writes: numpy only, the primitives (``get_action``, ``is_close``, ...) called by
name and never imported, a shared helper inlined. So it compiles in the sandbox as is
(``load_controller_file(path, task=...)``). For the task registry (trusted package code, like the
polished modules) this package reads the file and runs it with the primitives in its namespace:
``torchrl_rlingua.controllers.rlbench.variants:<task>_<variant>`` names its ``controller``.

Two kinds: ``draft`` (the recorded dialogue's first code reply, ``torchrl_rlingua/llm/dialogues/<task>.json``
round 0) and the polished controller with exactly ONE declared mistake, calibrated so that each task
has one variant near 0.2 and one near 0.5 success alone (see :data:`CALIBRATED`). Every docstring
states the mistake, how it fails and its measured success alone over 100 seeded episodes.
"""
from __future__ import annotations

from pathlib import Path

from .. import primitives as _primitives

#: ``{task: (variant, ...)}`` in registration order (the task registry reads the same names).
VARIANTS = {
    "push_button": ("draft", "offset-2.2cm", "offset-2cm"),
    "open_drawer": ("draft", "high-grasp-1.25cm", "high-grasp"),
    "put_item_in_container": ("draft", "low-transit-7cm", "low-transit"),
    "take_usb_out_of_computer": ("draft", "high-grasp-1.04cm", "high-grasp"),
}

#: ``{task: {0.2: variant, 0.5: variant}}``: the variant calibrated near each success rate alone.
CALIBRATED = {
    "push_button": {0.2: "offset-2.2cm", 0.5: "offset-2cm"},
    "open_drawer": {0.2: "high-grasp-1.25cm", 0.5: "high-grasp"},
    "put_item_in_container": {0.2: "low-transit-7cm", 0.5: "low-transit"},
    "take_usb_out_of_computer": {0.2: "high-grasp-1.04cm", 0.5: "high-grasp"},
}


def module_name(task: str, variant: str) -> str:
    """``"<task>_<variant>"`` with ``-`` and ``.`` as ``_`` (the file stem and the attribute name)."""
    return f"{task}_{variant}".replace("-", "_").replace(".", "_")


_NAMES = {module_name(t, v) for t, vs in VARIANTS.items() for v in vs}


def variant_path(task: str, variant: str) -> Path:
    """The source file of a variant."""
    return Path(__file__).with_name(module_name(task, variant) + ".py")


def _load(name: str):
    path = Path(__file__).with_name(name + ".py")
    namespace = {n: getattr(_primitives, n) for n in _primitives.PRIMITIVE_NAMES}
    namespace.update(__name__=f"{__name__}.{name}", __file__=str(path))
    exec(compile(path.read_text(), str(path), "exec"), namespace)  # trusted package source
    fn = namespace["controller"]
    fn.path = str(path)
    return fn


def __getattr__(name: str):
    if name in _NAMES:
        fn = globals()[name] = _load(name)
        return fn
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
