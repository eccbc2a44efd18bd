"""Task files (non-expert prompt parts) and robot-family files (expert prompt parts)."""
from __future__ import annotations

import fnmatch
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

HERE = Path(__file__).resolve().parent
TASKS_DIR = HERE / "tasks"
FAMILIES_DIR = HERE / "families"
DESIGNS = ("human_feedback", "code_template")

__all__ = ["PromptTask", "Family", "load_task", "load_family", "list_tasks", "TaskFileError", "DESIGNS"]

#: The simulator each registered family runs in (what the prompts and the feedback name).
SIMULATORS = {"panda": "panda-gym", "rlbench": "robosuite", "fetch": "gymnasium-robotics"}


class TaskFileError(ValueError):
    """A task or family file is missing, malformed or inconsistent."""


@dataclass
class Family:
    """The expert prompt parts of one robot family (``families/<name>.toml``)."""

    name: str
    path: Path
    data: dict

    def section(self, key: str) -> dict:
        value = self.data.get(key)
        if not isinstance(value, dict):
            raise TaskFileError(f"{self.path}: missing [{key}] section")
        return value

    def text(self, key: str, field_name: str = "text") -> str:
        sec = self.section(key)
        if not isinstance(sec.get(field_name), str):
            raise TaskFileError(f"{self.path}: [{key}] needs a string {field_name!r}")
        return sec[field_name].strip("\n")

    @property
    def designs(self) -> tuple:
        return tuple(self.data.get("designs", ["human_feedback"]))

    @property
    def system(self) -> str:
        return self.data.get("system", "").strip()

    def _pattern_lookup(self, table: dict, name: str):
        if name in table:
            return table[name], None
        for pattern, value in table.items():
            if "*" in pattern and fnmatch.fnmatchcase(name, pattern):
                stem = name[: -len(pattern.replace("*", ""))] if pattern.startswith("*") else name
                return value, stem.replace("_", " ")
        return None, None

    def input_description(self, name: str) -> Optional[str]:
        value, stem = self._pattern_lookup(self.data.get("inputs", {}), name)
        if value is None:
            return None
        return value.replace("{object}", stem) if stem else value

    def input_size(self, name: str) -> Optional[int]:
        value, _ = self._pattern_lookup(self.data.get("input_sizes", {}), name)
        return int(value) if value is not None else None

    def output_description(self, name: str) -> Optional[str]:
        return self.data.get("outputs", {}).get(name)


@dataclass
class PromptTask:
    """One task as the prompts see it: the non-expert prompt parts plus the interface facts they need.

    Attributes:
        name: task name (``"PandaPush"``); for a registered task, its name in the task registry.
        family: the robot family's expert prompt parts.
        design: ``"human_feedback"`` or ``"code_template"``.
        inputs: candidate controller inputs (names), in prompt order.
        input_sizes: ``{name: size}``.
        action_fields: ``[(name, size, scale), ...]``: the controller's output layout.
        description: P-2. template_hints: the task's part of P-5. feedback_notes: P-8 notes.
        success_target: the feedback loop stops at this success rate.
        simulated: True for a registered task (:mod:`torchrl_rlingua.tasks`), which
            :mod:`torchrl_rlingua.controllers.evaluate` can run.
        simulator: ``"panda-gym"``, ``"robosuite"`` (the RLBench-like tasks), ``"gymnasium-robotics"``
            (Fetch), the registered family's name, or None (prompts only).
        title: a one-line summary of the task (names it when its controller is another task's P-9 example).
        example_task: code-template design: the task whose shipped controller is the P-9 example
            (``None``: the family's own example).
        gripper_locked: the fingers are locked closed although the action has a gripper entry
            (Fetch Reach/Push/Slide): the prompts describe a fixed gripper (task file:
            ``gripper_locked = true``).
        success_at: how the simulator judges an episode (``"ever"`` or ``"final"``, the registered
            task's convention); the automatic feedback says so for ``"final"`` tasks.
    """

    name: str
    family: Family
    design: str
    inputs: list
    input_sizes: dict
    action_fields: list
    description: str
    template_hints: str = ""
    feedback_notes: list = field(default_factory=list)
    success_target: float = 0.9
    path: Optional[Path] = None
    simulated: bool = False
    simulator: Optional[str] = None
    title: str = ""
    example_task: Optional[str] = None
    gripper_locked: bool = False
    success_at: str = "ever"

    @property
    def has_gripper(self) -> bool:
        return len(self.action_fields) > 1 and not self.gripper_locked

    @property
    def action_dim(self) -> int:
        return sum(int(s) for _, s, _ in self.action_fields)

    @property
    def action_limits(self):
        import numpy as np

        return np.concatenate([np.full(int(s), float(c)) for _, s, c in self.action_fields])


def load_family(name_or_path) -> Family:
    path = Path(name_or_path)
    if not path.suffix:
        path = FAMILIES_DIR / f"{name_or_path}.toml"
    if not path.is_file():
        known = sorted(p.stem for p in FAMILIES_DIR.glob("*.toml"))
        raise TaskFileError(f"no robot family file {path} (known families: {known}; a family of your own is "
                            f"a path in the task file, e.g. family = \"my_robot.toml\", beside it)")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise TaskFileError(f"{path}: invalid TOML: {err}") from None
    return Family(name=data.get("name", path.stem), path=path, data=data)


def list_tasks() -> list:
    """Names of the shipped task files."""
    return sorted(p.stem for p in TASKS_DIR.glob("*.toml"))


def _task_path(task: str) -> Path:
    p = Path(task)
    if p.suffix == ".toml" or os.sep in task:
        return p
    direct = TASKS_DIR / f"{task}.toml"
    if direct.is_file():
        return direct
    spec = _registered(task)
    if spec is not None and spec.prompt_task:
        return TASKS_DIR / f"{spec.prompt_task}.toml"
    return direct


def _registered(task: str):
    """The registry's spec of ``task``, or None."""
    from ..tasks import UnknownTaskError, get_task

    try:
        return get_task(task)
    except UnknownTaskError:
        return None


def load_task(task: str, *, design: Optional[str] = None, task_file=None) -> PromptTask:
    """Load a task file: a shipped task by name (``"PandaPush"``, ``"push"``, ``"PandaPush-v3"``)
    or any ``.toml`` path (``task_file`` overrides the lookup)."""
    path = Path(task_file) if task_file else _task_path(task)
    if not path.is_file():
        raise TaskFileError(f"no task file for {task!r} (looked for {path}; shipped tasks: {list_tasks()})")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise TaskFileError(f"{path}: invalid TOML: {err}") from None
    name = data.get("task")
    if not isinstance(name, str):
        raise TaskFileError(f"{path}: needs a string 'task = ...'")
    family_ref = data.get("family", "panda")
    if isinstance(family_ref, str) and Path(family_ref).suffix and not Path(family_ref).is_absolute():
        family_ref = path.parent / family_ref  # a family file of the user's own, beside the task file
    family = load_family(family_ref)
    design = design or data.get("design", "human_feedback")
    if design not in DESIGNS:
        raise TaskFileError(f"{path}: design must be one of {DESIGNS}, got {design!r}")
    if design not in family.designs:
        raise TaskFileError(f"robot family {family.name!r} does not support the {design!r} design (it has {family.designs})")

    simulated, simulator, success_at = False, None, "ever"
    env_task = _registered(name)
    if env_task is not None:
        simulated, simulator = True, SIMULATORS.get(env_task.family, env_task.family)
        success_at = env_task.success_at
        name = env_task.name
        sizes_all = {n: f.size for n, f in env_task.observations.fields.items()}
        env_fields = [(f.name, f.size, f.scale) for f in env_task.actions.fields]
        inputs = list(data.get("inputs", sizes_all))
        unknown = [n for n in inputs if n not in sizes_all]
        if unknown:
            raise TaskFileError(f"{path}: inputs {unknown} are not named inputs of {name} (it has {list(sizes_all)})")
        sizes = {n: int(sizes_all[n]) for n in inputs}
        # the prompt may name the action parts its own way (the family's); sizes and scales must be the env's
        action_fields = [tuple(f) for f in data.get("action_fields", family.data.get("action_fields", env_fields))]
        if [(int(s), float(c)) for _, s, c in action_fields] != [(int(s), float(c)) for _, s, c in env_fields]:
            raise TaskFileError(f"{path}: the action layout {action_fields} does not match the env's {env_fields}")
    else:
        inputs = list(data.get("inputs", []))
        if not inputs:
            raise TaskFileError(f"{path}: a task outside panda-gym must list its inputs")
        declared = data.get("input_sizes", {})
        sizes = {}
        for n in inputs:
            size = declared.get(n, family.input_size(n))
            if size is None:
                raise TaskFileError(f"{path}: no size known for input {n!r} (add input_sizes.{n} = ...)")
            sizes[n] = int(size)
        action_fields = [tuple(f) for f in data.get("action_fields", family.data.get("action_fields", []))]
        if not action_fields:
            raise TaskFileError(f"{path}: no action layout (action_fields) in the task or its family")
    for n in inputs:
        if family.input_description(n) is None and n not in data.get("input_descriptions", {}):
            raise TaskFileError(f"{path}: input {n!r} has no description in {family.path} (add input_descriptions.{n})")
    description = data.get("description", {}).get("text", "").strip("\n")
    if not description:
        raise TaskFileError(f"{path}: [description] text (P-2) is required")
    spec = PromptTask(
        name=name,
        family=family,
        design=design,
        inputs=inputs,
        input_sizes=sizes,
        action_fields=action_fields,
        description=description,
        template_hints=data.get("template_hints", {}).get("text", "").strip("\n"),
        feedback_notes=list(data.get("feedback", {}).get("notes", [])),
        success_target=float(data.get("success_target", 0.9)),
        path=path,
        simulated=simulated,
        simulator=simulator,
        title=str(data.get("title", "")).strip(),
        example_task=data.get("code_template", {}).get("example_task"),
        gripper_locked=bool(data.get("gripper_locked", False)),
        success_at=success_at,
    )
    spec.extra_descriptions = dict(data.get("input_descriptions", {}))
    spec.extra_output_descriptions = dict(data.get("output_descriptions", {}))
    return spec
