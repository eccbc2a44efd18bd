"""A controller alone in its task's simulator: success, episode lengths, and where failures stall.

One evaluator for every registered task (panda-gym, the RLBench-like robosuite tasks, Fetch, or
your own): :func:`evaluate_controller` builds the task's plain gymnasium env from the registry,
resets episode ``i`` with seed ``seed + i`` (a report is reproducible and a failing seed can be
replayed), decodes each observation into the named inputs, calls the controller with the inputs
its signature names (a ``**kwargs`` controller gets all of them), converts the physical action with
the task's action layout and steps the env. An episode is solved per the task's ``success_at``:
the success flag at any step (``"ever"``) or at the last step (``"final"``).

A controller that raises, or returns an action of the wrong shape or with non-finite values, does
not crash the evaluation: the episode ends there as a failure and the report keeps the count and
the first traceback. The failure diagnostics (:mod:`.diagnostics`: final distances, closest
approaches, whether objects moved, were lifted or fell off the table) are meant as feedback, e.g.
for an LLM revising the controller.

Command line::

    python -m torchrl_rlingua.controllers.evaluate PandaPush --episodes 100
    python -m torchrl_rlingua.controllers.evaluate push_button --episodes 20 --controller my_controller.py
    python -m torchrl_rlingua.controllers.evaluate PandaPush --variant draft
    python -m torchrl_rlingua.controllers.evaluate open_drawer --random --episodes 50
"""
from __future__ import annotations

import argparse
import inspect
import traceback
from dataclasses import dataclass, field
from typing import Callable, Optional, Protocol

import numpy as np

from ..sandbox.errors import controller_error_summary
from ..tasks import TaskSpec, get_task

__all__ = ["ControllerReport", "EpisodeTracker", "RandomController", "evaluate_controller", "run_controller_episodes"]


@dataclass
class ControllerReport:
    """What :func:`evaluate_controller` measured.

    Attributes:
        task: canonical task name, e.g. ``"PandaPush"`` or ``"push_button"``.
        episodes: number of episodes run; ``seeds[i]`` reset episode ``i``.
        success_rate: fraction of episodes solved (the task's ``success_at``: the success flag at
            some step, or at the last step).
        mean_episode_length: mean number of env steps per episode (tasks that terminate on success end
            their episodes there; Fetch's always run their 50 steps).
        successes: per-episode success flags.
        episode_lengths: per-episode step counts.
        seeds: per-episode reset seeds.
        diagnostics: means over the *failed* episodes (empty when none failed) of the family
            tracker's entries, e.g. ``final_dist/A-B`` (distance between named positions A and B
            at the last step), ``min_dist/OBJ-TARGET`` (closest approach during the episode),
            ``frac_never_moved/OBJ`` (fraction of failed episodes); see :mod:`.diagnostics`.
        controller_errors: episodes cut short because the controller raised or returned a bad
            action (wrong shape, non-finite values).
        first_error: text (traceback or message) of the first such error, else ``None``.
        controller_source: the controller's code where it has one (a file or LLM reply), so that
            :meth:`summary` can quote the line an error points at.
        error_episodes: indices of those episodes.
        failure_notes: one line per failed episode (seed and final distances), for replaying.
        success_at: the convention ``successes`` follow (``"ever"`` or ``"final"``).
        ever_successes: per-episode "the success flag was set at some step" (equal to
            ``successes`` for ``"ever"`` tasks; reported beside the final-step rate for ``"final"`` ones).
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
    controller_source: Optional[str] = None
    error_episodes: list = field(default_factory=list)
    failure_notes: list = field(default_factory=list)
    success_at: str = "ever"
    ever_successes: list = field(default_factory=list)

    @property
    def ever_success_rate(self) -> float:
        """Fraction of episodes whose success flag was set at some step."""
        flags = self.ever_successes or self.successes
        return float(sum(flags)) / max(len(flags), 1)

    @property
    def failed_seeds(self) -> list:
        return [s for s, ok in zip(self.seeds, self.successes) if not ok]

    def summary(self, max_failures: int = 5) -> str:
        """A short human-readable account (a few lines)."""
        at = (f" at the final step (ever succeeded {self.ever_success_rate:.2f})"
              if self.success_at == "final" else "")
        lines = [
            f"{self.task}: success {self.success_rate:.2f}{at} over {self.episodes} episodes "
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
            first = controller_error_summary(self.first_error, self.controller_source)
            lines.append(f"controller errors in {self.controller_errors} episode(s); first: {first or '?'}")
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
                            episodes: int, seed: int, success_at: str = "ever",
                            action_noise: float = 0.0) -> ControllerReport:
    """Run ``controller`` alone in the gymnasium ``env`` for ``episodes`` episodes seeded ``seed + i``.

    ``is_success(info)`` reads the env's success flag; ``success_at`` is ``"ever"`` (any step
    counts) or ``"final"`` (the last step's flag decides); ``env`` is closed at the end.
    ``action_noise`` σ > 0 adds Gaussian noise of that std to every normalised action (then clipped to
    the action limits), drawn from ``numpy.random.default_rng(seed + i + 20_000)`` in episode ``i``: how precisely a
    policy must reproduce the controller's actions to keep its success.
    """
    call = _ControllerCall(controller, observation_layout.names)
    successes, ever_successes, lengths, seeds, notes = [], [], [], [], []
    errors, error_episodes, first_error = 0, [], None
    per_failure: list = []
    try:
        for i in range(episodes):
            ep_seed = seed + i
            seeds.append(ep_seed)
            obs, _ = env.reset(seed=ep_seed)
            inputs = observation_layout.extract_numpy(obs)
            tracker.start(inputs)
            success, ever, steps, error = False, False, 0, call.problem
            if hasattr(controller, "start_episode"):
                controller.start_episode(ep_seed)
            noise = np.random.default_rng(ep_seed + 20_000) if action_noise > 0 else None
            while error is None:
                try:
                    action = _check_action(call(inputs), action_layout.dim)
                except Exception:  # the controller's own bug: record it, end the episode
                    error = traceback.format_exc()
                    break
                normalized = action_layout.to_normalized(action)
                if noise is not None:
                    limit = action_layout.limit
                    normalized = np.clip(normalized + noise.normal(0.0, action_noise, normalized.shape), -limit, limit)
                obs, _, terminated, truncated, info = env.step(normalized.astype(np.float32))
                steps += 1
                inputs = observation_layout.extract_numpy(obs)
                tracker.observe(inputs)
                flag = is_success(info)
                ever = ever or flag
                success = flag if success_at == "final" else ever
                if terminated or truncated:
                    break
            if error is not None:
                errors += 1
                error_episodes.append(i)
                first_error = first_error or error
            if error is not None and success_at == "final":
                success = False  # an episode cut short by a controller error did not reach its last step
            successes.append(bool(success))
            ever_successes.append(bool(ever))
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
        first_error=first_error, controller_source=getattr(controller, "source", None) if first_error else None,
        error_episodes=error_episodes, failure_notes=notes, success_at=success_at,
        ever_successes=ever_successes,
    )


class RandomController:
    """Uniform random normalized actions, as physical units (the do-something baseline).

    Episode ``i`` draws from ``numpy.random.default_rng(seed + 10_000)`` where ``seed`` is that
    episode's reset seed, so a run is reproducible.
    """

    def __init__(self, action_layout):
        self.action_layout = action_layout
        self.rng = np.random.default_rng(0)

    def start_episode(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed + 10_000)

    def __call__(self, **_inputs) -> np.ndarray:
        return self.action_layout.to_physical(self.rng.uniform(-1.0, 1.0, self.action_layout.dim))


def _info_flag(key: str) -> Callable[[dict], bool]:
    def is_success(info: dict) -> bool:
        return bool(np.asarray(info.get(key, False)).reshape(-1)[0])

    return is_success


def evaluate_controller(task: str | TaskSpec, controller: Callable, *, episodes: int = 100, seed: int = 0,
                        max_steps: Optional[int] = None, action_noise: float = 0.0) -> ControllerReport:
    """Run ``controller`` alone for ``episodes`` seeded episodes of a registered ``task``.

    Args:
        task: a registered task name (``"PandaPush"``, ``"push"``, ``"push_button"``, ...) or spec.
        controller: ``f(<named inputs>) -> physical action``; see the module docstring.
        episodes: how many episodes; episode ``i`` is reset with seed ``seed + i``.
        seed: first reset seed.
        max_steps: episode step limit; ``None`` keeps the task's own horizon.
        action_noise: std of Gaussian noise added to each normalised action (see
            :func:`run_controller_episodes`); 0 plays the controller as it is.

    Returns:
        a :class:`ControllerReport`.
    """
    from .diagnostics import tracker_for

    spec = task if isinstance(task, TaskSpec) else get_task(task)
    layout = spec.observations
    env = spec.gym_env(**({} if max_steps is None else {"max_episode_steps": int(max_steps)}))
    return run_controller_episodes(spec.name, env, layout, spec.actions, controller, tracker_for(spec),
                                   _info_flag(spec.success_key), episodes=episodes, seed=seed,
                                   success_at=spec.success_at, action_noise=action_noise)


def main(argv=None, prog=None) -> None:
    from .loading import load_task_controller

    parser = argparse.ArgumentParser(prog=prog, description="Evaluate a task's rule-based controller alone (the shipped one by default).")
    parser.add_argument("task", help="a registered task: PandaReach, PandaPush, ..., push_button, open_drawer, ...")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=None)
    parser.add_argument("--action-noise", type=float, default=0.0, metavar="SIGMA",
                        help="add Gaussian noise of this std to every normalised action: how precise a policy "
                             "imitating the controller must be")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--controller", default=None, help="a controller .py file (loaded sandboxed)")
    which.add_argument("--variant", default=None, help="a shipped controller variant (default: the polished one)")
    which.add_argument("--random", action="store_true", help="uniform random actions instead of a controller")
    parser.add_argument("--traceback", action="store_true",
                        help="also print the first controller error's whole traceback (the summary gives its last "
                             "line and the line of controller code it points at)")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    if not args.action_noise >= 0:
        parser.error(f"--action-noise must be >= 0, got {args.action_noise}")

    spec = get_task(args.task)
    controller = (RandomController(spec.actions) if args.random
                  else load_task_controller(spec, args.controller, variant=args.variant))
    report = evaluate_controller(spec, controller, episodes=args.episodes, seed=args.seed, max_steps=args.max_steps,
                                 action_noise=args.action_noise)
    print(report.summary())
    if report.first_error and args.traceback:
        print("first controller error:\n" + report.first_error)


if __name__ == "__main__":
    main()
