"""Check a candidate controller before accepting it (dry run) and evaluate it alone in the simulator.

Every registered task (:mod:`torchrl_rlingua.tasks`): panda-gym, the RLBench-like robosuite tasks, Fetch, ...

:func:`dry_run` calls the controller on observations sampled from the real env and checks the
output's shape, finiteness and limits. :func:`evaluate_candidate` runs N seeded episodes through
:func:`torchrl_rlingua.controllers.evaluate.evaluate_controller` with a tracer around the controller
that records, per call, the positions it was given, the action it returned and (if the code sets a
module-level ``phase``) the phase; from that it works out where failed episodes stalled.
"""
from __future__ import annotations

import inspect
import time
import traceback
from collections import Counter
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from ..controllers.diagnostics import is_place_name
from ..sandbox.errors import controller_error_summary
from .tasks import PromptTask

__all__ = ["DryRunReport", "dry_run", "CandidateResult", "evaluate_candidate", "controller_error_summary",
           "sample_observations"]


def _wanted(fn: Callable, names) -> Optional[list]:
    """Input names ``fn`` takes (None: it takes ``**kwargs``, i.e. everything)."""
    params = inspect.signature(fn).parameters.values()
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return None
    return [p.name for p in params if p.name in names]


def _env_task(task: PromptTask):
    from ..tasks import get_task

    return get_task(task.name)


def _env_names(task: PromptTask):
    return _env_task(task).observations


def _make_env(task: PromptTask):
    return _env_task(task).gym_env()


def sample_observations(task: PromptTask, n: int = 24, seed: int = 10_000) -> list:
    """``n`` named-input dicts from the real env: a few seeded resets, then random actions."""
    layout = _env_names(task)
    env = _make_env(task)
    rng = np.random.default_rng(seed)
    out = []
    try:
        per_reset = 6
        k = 0
        while len(out) < n:
            obs, _ = env.reset(seed=seed + k)
            k += 1
            for _ in range(per_reset):
                out.append(layout.extract_numpy(obs))
                if len(out) >= n:
                    break
                obs, *_ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
    finally:
        env.close()
    return out


@dataclass
class DryRunReport:
    ok: bool
    problems: list = field(default_factory=list)  # reasons to reject
    notes: list = field(default_factory=list)     # worth telling, not fatal (e.g. clipped outputs)
    calls: int = 0
    mean_call_us: float = 0.0

    def text(self) -> str:
        return "\n".join(self.problems + self.notes)


def dry_run(task: PromptTask, fn: Callable, *, samples: int = 24, seed: int = 10_000, source: Optional[str] = None,
            observations: Optional[list] = None) -> DryRunReport:
    """Call ``fn`` on sampled real observations; reject on exceptions, wrong shapes or non-finite output.

    Outputs beyond the action limits are not rejected (the env wrapper clips them, and the shipped
    controllers rely on that) but reported in ``notes``.
    """
    obs_list = observations if observations is not None else sample_observations(task, samples, seed)
    names = task.inputs if task.inputs else list(obs_list[0])
    wanted = _wanted(fn, list(obs_list[0]))
    limits = task.action_limits
    problems, notes = [], []
    over = 0
    worst = None
    t_total = 0.0
    for i, obs in enumerate(obs_list):
        args = {k: obs[k].copy() for k in (wanted if wanted is not None else names)}
        t0 = time.perf_counter()
        try:
            out = fn(**args)
        except Exception as err:  # noqa: BLE001 - reported to the LLM
            tb = traceback.format_exc()
            problems.append(f"calling the controller raised {controller_error_summary(tb, source) or repr(err)} "
                            f"(sampled observation {i}: " + ", ".join(f"{k}={np.round(v, 3).tolist()}" for k, v in args.items()) + ")")
            break
        t_total += time.perf_counter() - t0
        try:
            a = np.asarray(out, dtype=np.float64)
        except (TypeError, ValueError):
            problems.append(f"the controller returned {type(out).__name__}, not an array of numbers")
            break
        if a.shape != (task.action_dim,):
            problems.append(f"the controller returned an array of shape {a.shape}; it must be ({task.action_dim},)")
            break
        if not np.all(np.isfinite(a)):
            problems.append(f"the controller returned non-finite values {a.tolist()} (sampled observation {i})")
            break
        excess = np.abs(a) / limits
        if np.any(excess > 1 + 1e-6):
            over += 1
            j = int(np.argmax(excess))
            if worst is None or excess[j] > worst[0]:
                worst = (float(excess[j]), j, float(a[j]))
    n = len(obs_list) if not problems else i + 1
    if over and not problems:
        ratio, j, val = worst
        notes.append(
            f"{over} of {n} sampled outputs exceeded the action limits (largest: entry {j} = {val:+.3f}, "
            f"limit +-{limits[j]:g}); they are clipped to the limits."
        )
    return DryRunReport(ok=not problems, problems=problems, notes=notes, calls=n,
                        mean_call_us=1e6 * t_total / max(n, 1))


# ------------------------------------------------------------------------------------------
# evaluation with traces
# ------------------------------------------------------------------------------------------
class _Tracer:
    def __init__(self, fn: Callable, names):
        self.fn = fn
        self.wanted = _wanted(fn, names)
        self.get_phase = getattr(fn, "get_global", None)
        self.calls: list = []

    def __call__(self, **inputs):
        rec = {k: v.copy() for k, v in inputs.items()
               if is_place_name(k) or k in ("gripper_finger_distance", "gripper_fingers")}
        self.calls.append(rec)
        try:
            out = self.fn(**(inputs if self.wanted is None else {k: inputs[k] for k in self.wanted}))
        finally:
            if self.get_phase is not None:
                rec["phase"] = self.get_phase("phase")
        try:
            rec["action"] = np.asarray(out, dtype=np.float64).copy()
        except (TypeError, ValueError):
            pass
        return out


@dataclass
class CandidateResult:
    """One evaluated candidate (a round of the loop)."""

    round_index: int
    code: str
    report: object  # controllers.evaluate.ControllerReport
    max_steps: int
    dry: Optional[DryRunReport] = None
    analysis: dict = field(default_factory=dict)

    @property
    def success_rate(self) -> float:
        return float(self.report.success_rate)

    def summary(self) -> str:
        lines = [f"round {self.round_index}: " + self.report.summary()]
        a = self.analysis
        if a.get("stalls"):
            lines.append("stalls in failed episodes: " + ", ".join(f"{k} {v}x" for k, v in a["stalls"].items()))
        if a.get("last_phases"):
            lines.append("phase at the end of failed episodes: " + ", ".join(f"{k}: {v}x" for k, v in a["last_phases"].items()))
        return "\n".join(lines)

    def to_dict(self) -> dict:
        r = self.report
        return {
            "round": self.round_index, "success_rate": r.success_rate, "episodes": r.episodes,
            "mean_episode_length": r.mean_episode_length, "max_steps": self.max_steps,
            "controller_errors": r.controller_errors, "diagnostics": r.diagnostics, "analysis": _jsonable(self.analysis),
            "dry_run_notes": list(self.dry.notes) if self.dry else [],
        }


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    return x


def _max_steps(task: PromptTask) -> int:
    """The task's episode length (its env's ``horizon``, or the gymnasium time limit)."""
    env = _make_env(task)
    try:
        steps = getattr(env.unwrapped, "horizon", None) or (env.spec.max_episode_steps if env.spec else None)
    finally:
        env.close()
    return int(steps or 0)


def _split_episodes(calls: list, report) -> Optional[list]:
    """Per-episode call lists, from the episode lengths (an errored episode has one extra call)."""
    errors = set(report.error_episodes)
    out, idx = [], 0
    for i, n_steps in enumerate(report.episode_lengths):
        n = n_steps + (1 if i in errors else 0)
        out.append(calls[idx: idx + n])
        idx += n
    return out if idx == len(calls) else None


def _analyse(task: PromptTask, calls: list, report, max_steps: int) -> dict:
    episodes = _split_episodes(calls, report)
    if episodes is None:
        return {}
    limits = task.action_limits
    stalls: Counter = Counter()
    last_phases: Counter = Counter()
    moved_away = 0
    over = total = 0
    stall_examples = []
    for ep, ok, seed in zip(episodes, report.successes, report.seeds):
        for rec in ep:
            a = rec.get("action")
            if a is not None and a.shape == limits.shape:
                total += 1
                over += bool(np.any(np.abs(a) > limits * (1 + 1e-6)))
        if ok or not ep:
            continue
        if "phase" in ep[-1] and ep[-1]["phase"] is not None:
            last_phases[str(ep[-1]["phase"])] += 1
        g = np.array([r["gripper_position"] for r in ep if "gripper_position" in r])
        if "target_position" in ep[0] and len(g):
            d0 = np.linalg.norm(g[0] - ep[0]["target_position"])
            d1 = np.linalg.norm(g[-1] - ep[-1]["target_position"])
            if d1 > d0 + 0.02:
                moved_away += 1
        w = min(10, len(g) - 1)
        if w >= 5:
            net = float(np.linalg.norm(g[-1] - g[-1 - w]))
            path = float(np.sum(np.linalg.norm(np.diff(g[-1 - w:], axis=0), axis=1)))
            acts = [r["action"] for r in ep[-w:] if r.get("action") is not None and r["action"].shape == limits.shape]
            commanded = float(np.mean([np.linalg.norm(np.clip(x[:3], -limits[:3], limits[:3])) for x in acts])) if acts else 0.0
            if len(limits) >= 6 and acts:
                # turning in place is motion too: count a rotation command as its arc at 0.1 m
                turned = float(np.mean([np.linalg.norm(np.clip(x[3:6], -limits[3:6], limits[3:6])) for x in acts]))
                commanded = max(commanded, 0.1 * turned)
            kind = None
            if net < 0.005 and commanded < 0.002:
                kind = "idle"          # the controller asks for (almost) no motion
            elif net < 0.005 and commanded >= 0.01:
                kind = "blocked"       # it asks for motion, the gripper does not move
            elif path > 0.05 and net < 0.3 * path:
                kind = "oscillating"   # back and forth
            if kind:
                stalls[kind] += 1
                if len(stall_examples) < 3:
                    pos = {k: np.round(v, 3).tolist() for k, v in ep[-1].items() if k.endswith("_position")}
                    stall_examples.append({"seed": seed, "kind": kind, "step": len(ep) - w, "positions": pos,
                                           "phase": ep[-1].get("phase")})
    return {
        "stalls": dict(stalls), "stall_examples": stall_examples, "last_phases": dict(last_phases),
        "moved_away": moved_away, "frac_actions_over_limit": (over / total) if total else 0.0,
        "failed": int(sum(not s for s in report.successes)),
    }


def evaluate_candidate(task: PromptTask, fn: Callable, *, code: str = "", round_index: int = 0, episodes: int = 20,
                       seed: int = 0, dry: Optional[DryRunReport] = None) -> CandidateResult:
    """Run ``fn`` alone for ``episodes`` seeded episodes and analyse the failures."""
    if not task.simulated:
        raise NotImplementedError(f"task {task.name!r} is not a registered task (prompts only): register it "
                                  f"(torchrl_rlingua.tasks.register_task) to evaluate its controllers")
    from ..controllers.evaluate import evaluate_controller

    tracer = _Tracer(fn, _env_names(task).names)
    report = evaluate_controller(task.name, tracer, episodes=episodes, seed=seed)
    max_steps = _max_steps(task)
    return CandidateResult(round_index=round_index, code=code, report=report, max_steps=max_steps, dry=dry,
                           analysis=_analyse(task, tracer.calls, report, max_steps))
