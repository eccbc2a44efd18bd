"""The episode loop shared by the controller-alone evaluations (panda-gym and RLBench-like tasks).

:func:`run_controller_episodes` resets each episode with its own seed, decodes the observation into
named inputs, calls the controller with the inputs its signature names, checks and normalizes the
action, steps the env, and turns a raising or malformed controller into a failed episode (counted,
first traceback kept). What it measures along the way is the business of a per-family
:class:`EpisodeTracker`, whose failure diagnostics become the report's feedback (e.g. for an LLM
revising the controller).
"""
from __future__ import annotations

import inspect
import traceback
from dataclasses import dataclass, field
from typing import Callable, Optional, Protocol

import numpy as np


@dataclass
class ControllerReport:
    """What :func:`~torchrl_rlingua.controllers.rollout.evaluate_controller` measured.

    Attributes:
        task: canonical task name, e.g. ``"PandaPush"`` or ``"push_button"``.
        episodes: number of episodes run; ``seeds[i]`` reset episode ``i``.
        success_rate: fraction of episodes where the env's success flag was true at some step.
        mean_episode_length: mean number of env steps per episode (episodes end on success).
        successes: per-episode success flags.
        episode_lengths: per-episode step counts.
        seeds: per-episode reset seeds.
        diagnostics: means over the *failed* episodes (empty when none failed) of the family
            tracker's entries, e.g. ``final_dist/A-B`` (distance between named positions A and B
            at the last step), ``min_dist/OBJ-TARGET`` (closest approach during the episode),
            ``frac_never_moved/OBJ`` (fraction of failed episodes); the panda-gym and RLBench-like
            lists are in :mod:`~torchrl_rlingua.controllers.rollout` and
            :mod:`~torchrl_rlingua.controllers.rlbench_rollout`.
        controller_errors: episodes cut short because the controller raised or returned a bad
            action (wrong shape, non-finite values).
        first_error: text (traceback or message) of the first such error, else ``None``.
        error_episodes: indices of those episodes.
        failure_notes: one line per failed episode (seed and final distances), for replaying.
    """

    task: str
    episodes: int
    success_rate: float
    mean_episode_length: float
    successes: list = field(default_factory=list)
    episode_lengths: list = field(default_factory=list)
    seeds: list = field(default_factory=list)
    diagnostics: dict = field(default_factory=dict)
    controller_errors: int = 0
    first_error: Optional[str] = None
    error_episodes: list = field(default_factory=list)
    failure_notes: list = field(default_factory=list)

    @property
    def failed_seeds(self) -> list:
        return [s for s, ok in zip(self.seeds, self.successes) if not ok]

    def summary(self, max_failures: int = 5) -> str:
        """A short human-readable account (a few lines)."""
        lines = [
            f"{self.task}: success {self.success_rate:.2f} over {self.episodes} episodes "
            f"(seeds {self.seeds[0] if self.seeds else '-'}..{self.seeds[-1] if self.seeds else '-'}), "
            f"mean episode length {self.mean_episode_length:.1f}"
        ]
        if self.diagnostics:
            diag = ", ".join(f"{k}={v:.3f}" for k, v in self.diagnostics.items())
            lines.append(f"failed episodes: {diag}")
        if self.failure_notes:
            shown = "; ".join(self.failure_notes[:max_failures])
            more = len(self.failure_notes) - max_failures
            lines.append(f"failures: {shown}" + (f"; ... {more} more" if more > 0 else ""))
        if self.controller_errors:
            first = (self.first_error or "").strip().splitlines()
            lines.append(
                f"controller errors in {self.controller_errors} episode(s); first: "
                + (first[-1] if first else "?")
            )
        return "\n".join(lines)


class _ControllerCall:
    """Works out, once, which named inputs a controller takes and how to pass them."""

    def __init__(self, controller: Callable, names: tuple):
        self.controller = controller
        self.names = names
        self.positional: list = []
        self.keyword: list = []
        self.take_all = False
        self.problem: Optional[str] = None
        try:
            params = inspect.signature(controller).parameters.values()
        except (TypeError, ValueError) as err:  # builtins without a signature
            self.problem = f"cannot inspect the controller's signature: {err}"
            return
        unknown = []
        for p in params:
            if p.kind is p.VAR_KEYWORD:
                self.take_all = True
            elif p.kind is p.VAR_POSITIONAL:
                continue
            elif p.name in names:
                (self.positional if p.kind is p.POSITIONAL_ONLY else self.keyword).append(p.name)
            elif p.default is p.empty:
                unknown.append(p.name)
        if unknown:
            self.problem = (
                f"controller asks for unknown input(s) {unknown}; this task provides {list(names)}"
            )

    def __call__(self, inputs: dict):
        args = [inputs[n].copy() for n in self.positional]
        if self.take_all:
            kwargs = {n: v.copy() for n, v in inputs.items() if n not in self.positional}
        else:
            kwargs = {n: inputs[n].copy() for n in self.keyword}
        return self.controller(*args, **kwargs)


def _check_action(action, dim: int) -> np.ndarray:
    try:
        action = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ValueError(f"controller returned {type(action).__name__}, not a numeric array: {err}") from err
    if action.shape != (dim,):
        raise ValueError(f"controller returned an action of shape {action.shape}; expected ({dim},)")
    if not np.all(np.isfinite(action)):
        raise ValueError(f"controller returned non-finite values: {action.tolist()}")
    return action


class EpisodeTracker(Protocol):
    """Per-family bookkeeping of one episode, for the failure diagnostics."""

    def start(self, inputs: dict) -> None:
        """Called after each reset with the first named inputs."""

    def observe(self, inputs: dict) -> None:
        """Called after every env step."""

    def diagnose(self, inputs: dict) -> dict:
        """``{name: float}`` for a failed episode (``final_dist/A-B`` entries also go into its note)."""


def run_controller_episodes(task: str, env, observation_layout, action_layout, controller: Callable,
                            tracker: EpisodeTracker, is_success: Callable[[dict], bool], *,
                            episodes: int, seed: int) -> ControllerReport:
    """Run ``controller`` alone in the gymnasium ``env`` for ``episodes`` episodes seeded ``seed + i``.

    ``is_success(info)`` reads the env's success flag; ``env`` is closed at the end.
    """
    call = _ControllerCall(controller, observation_layout.names)
    successes, lengths, seeds, notes = [], [], [], []
    errors, error_episodes, first_error = 0, [], None
    per_failure: list = []
    try:
        for i in range(episodes):
            ep_seed = seed + i
            seeds.append(ep_seed)
            obs, _ = env.reset(seed=ep_seed)
            inputs = observation_layout.extract_numpy(obs)
            tracker.start(inputs)
            success, steps, error = False, 0, call.problem
            while error is None:
                try:
                    action = _check_action(call(inputs), action_layout.dim)
                except Exception:  # the controller's own bug: record it, end the episode
                    error = traceback.format_exc()
                    break
                obs, _, terminated, truncated, info = env.step(action_layout.to_normalized(action).astype(np.float32))
                steps += 1
                inputs = observation_layout.extract_numpy(obs)
                tracker.observe(inputs)
                success = success or is_success(info)
                if terminated or truncated:
                    break
            if error is not None:
                errors += 1
                error_episodes.append(i)
                first_error = first_error or error
            successes.append(bool(success))
            lengths.append(steps)
            if not success:
                diag = tracker.diagnose(inputs)
                per_failure.append(diag)
                finals = ", ".join(f"{k.split('/', 1)[1]}={v:.3f}" for k, v in diag.items()
                                   if k.startswith("final_dist/"))
                why = " (controller error)" if error is not None else ""
                notes.append(f"seed {ep_seed}{why}: {finals}")
    finally:
        env.close()

    diagnostics = {key: float(np.mean([d[key] for d in per_failure])) for key in per_failure[0]} if per_failure else {}
    n = max(len(successes), 1)
    return ControllerReport(
        task=task, episodes=len(successes), success_rate=float(sum(successes)) / n,
        mean_episode_length=float(np.mean(lengths)) if lengths else 0.0, successes=successes,
        episode_lengths=lengths, seeds=seeds, diagnostics=diagnostics, controller_errors=errors,
        first_error=first_error, error_episodes=error_episodes, failure_notes=notes,
    )
