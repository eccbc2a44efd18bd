"""`TaskSpec`: everything the library needs to know about one task, in one record."""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any, Callable, Literal, Mapping, Optional, Union

from ..layouts import ActionLayout, ObservationLayout
from .goals import GoalSpec

#: A value, a zero-argument callable returning it (resolved on first use), or ``"module:attribute"``.
Ref = Union[str, Callable, Any]


def resolve_ref(ref: Ref) -> Any:
    """The object a ``"package.module:attribute"`` string names (anything else is returned as is)."""
    if not isinstance(ref, str):
        return ref
    module, _, attr = ref.partition(":")
    if not attr:
        raise ValueError(f"a reference must look like 'package.module:attribute', got {ref!r}")
    obj = importlib.import_module(module)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj


@dataclass
class TaskSpec:
    """One task: how to build its env, what its observations and actions mean, how success is judged.

    Register it with :func:`~torchrl_rlingua.tasks.register_task`; then ``make_task_env(name)``,
    ``rlingua train --task name``, the controller-alone evaluator and the LLM pipeline all work on it.

    Args:
        name: the task's name (``"PandaPush"``, ``"push_button"``, ``"FetchReach"``).
        family: the robot family: selects the ``paper`` preset section (``"panda"``, ``"rlbench"``,
            ``"fetch"``; an unknown family gets the preset's ``[default]`` section).
        make_gym_env: ``(seed=None, **kwargs) -> gymnasium.Env`` with a ``Dict`` observation space
            (``observation`` plus, for goal tasks, ``achieved_goal``/``desired_goal``), or a
            ``"module:attribute"`` string naming it. ``seed`` may be ignored (the env is also reset
            with it); ``kwargs`` are the task's own options (``max_episode_steps``, ``render_mode``, ...).
        observation_layout: the controller's named inputs (:class:`ObservationLayout`), or a
            zero-argument callable / reference returning it.
        action_layout: physical units of the action (:class:`ActionLayout`), or a callable / reference.
        success_key: the ``info`` entry that says the task is solved at that step.
        success_at: how an episode counts as solved: ``"ever"`` (at any step; panda-gym, RLBench) or
            ``"final"`` (at its last step; the Fetch convention). Evaluations report both.
        terminates_on_success: whether the env ends an episode on success. Hindsight relabelling
            recomputes ``terminated`` from the relabelled goal only for envs that do.
        goal: a :class:`GoalSpec` for goal-conditioned tasks (enables hindsight relabelling), else None.
        controllers: ``{variant: controller or "module:attribute"}``; the first entry is the default
            (the polished controller), others are named imperfect variants.
        controller_primitives: ``"module"`` whose public helper functions LLM code may call by name
            (the code-template design), or None.
        prompt_task: the LLM task file (``llm/tasks/<prompt_task>.toml``), or None.
        aliases: other names that find this task (case-insensitive).
        object_roles: ``(manipulated object, goal or holder object or None, must end near it)``, for
            the controller evaluator's failure diagnostics, or None.
        table_height: z of the table top (m) in the observations' frame, for the diagnostics' "fell
            off the table" (panda-gym: 0; RLBench-like: 0.8; Fetch: 0.4).
        description: one line.
    """

    name: str
    family: str
    make_gym_env: Ref
    observation_layout: Ref
    action_layout: Ref
    success_key: str = "is_success"
    success_at: Literal["ever", "final"] = "ever"
    terminates_on_success: bool = True
    goal: Optional[GoalSpec] = None
    controllers: Mapping[str, Ref] = field(default_factory=dict)
    controller_primitives: Optional[str] = None
    prompt_task: Optional[str] = None
    aliases: tuple = ()
    object_roles: Optional[tuple] = None
    table_height: float = 0.0
    description: str = ""

    def __post_init__(self):
        if self.success_at not in ("ever", "final"):
            raise ValueError(f"task {self.name!r}: success_at must be 'ever' or 'final', got {self.success_at!r}")
        self._resolved: dict[str, Any] = {}

    def _get(self, attr: str):
        if attr not in self._resolved:
            value = resolve_ref(getattr(self, attr))
            if callable(value) and not isinstance(value, (ObservationLayout, ActionLayout)) and attr != "make_gym_env":
                value = value()
            self._resolved[attr] = value
        return self._resolved[attr]

    def gym_env(self, seed: Optional[int] = None, **kwargs):
        """A new gymnasium env of this task."""
        return self._get("make_gym_env")(seed=seed, **kwargs)

    @property
    def observations(self) -> ObservationLayout:
        """The named inputs a controller of this task may take."""
        layout = self._get("observation_layout")
        if not isinstance(layout, ObservationLayout):
            raise TypeError(f"task {self.name!r}: observation_layout resolved to {type(layout).__name__}, "
                            f"not an ObservationLayout")
        return layout

    @property
    def actions(self) -> ActionLayout:
        """Physical units of the action."""
        layout = self._get("action_layout")
        if not isinstance(layout, ActionLayout):
            raise TypeError(f"task {self.name!r}: action_layout resolved to {type(layout).__name__}, not an ActionLayout")
        return layout

    @property
    def controller_variants(self) -> tuple:
        """Names of the shipped controllers, the default first."""
        return tuple(self.controllers)
