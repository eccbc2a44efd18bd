"""Write the P-8 feedback message from rollout statistics (the ``--feedback auto`` mode).

The message says what a person watching the rollouts would say: how often the controller
succeeded, whether it crashed (with the offending line), and for the failed episodes where things
ended: distances between gripper, objects and targets, whether the object ever moved, was lifted
or fell off the table, whether the gripper stood still, was blocked or went back and forth, which
phase the controller was in, and whether the episodes simply ran out of time. The task file's P-8
notes are appended.
"""
from __future__ import annotations

from typing import Optional

from .evaluation import CandidateResult, controller_error_summary
from .tasks import PromptTask

__all__ = ["auto_feedback"]

_NAMES = {
    "gripper": "gripper", "object": "object", "object1": "first object", "object2": "second object",
    "target": "target", "target1": "first target", "target2": "second target",
}
SUCCESS_DIST = 0.05  # panda-gym's distance threshold (m)


def _n(name: str) -> str:
    return _NAMES.get(name, name.replace("_", " "))


def _pct(x: float) -> str:
    return f"{100 * x:.0f}%"


def auto_feedback(task: PromptTask, result: CandidateResult, phases: Optional[dict] = None) -> str:
    """The feedback text for one evaluated candidate (``phases``: ``{number: description}`` from stage 1)."""
    r = result.report
    a = result.analysis or {}
    n, ok = r.episodes, int(sum(r.successes))
    failed = n - ok
    lines = [f"The controller succeeded in {ok} of {n} episodes ({_pct(ok / max(n, 1))})."]
    succ_lens = [length for length, s in zip(r.episode_lengths, r.successes) if s]
    final = getattr(task, "success_at", "ever") == "final"
    if final:
        lines[-1] += (f" Every episode runs its full {result.max_steps} steps, and an episode counts as a success "
                      "only if the goal is met at its last step.")
        ever = getattr(r, "ever_successes", None) or r.successes
        lost = sum(1 for e, s in zip(ever, r.successes) if e and not s)
        if lost:
            lines[-1] += (f" In {lost} of the failed episodes the goal was met at some step but was lost again "
                          "before the end.")
    elif succ_lens:
        lines[-1] += (f" Successful episodes took {sum(succ_lens) / len(succ_lens):.0f} steps on average "
                      f"(an episode is cut off after {result.max_steps} steps).")
    else:
        lines[-1] += f" (An episode is cut off after {result.max_steps} steps.)"

    if r.controller_errors:
        err = controller_error_summary(r.first_error, result.code)
        lines.append("")
        lines.append(
            f"In {r.controller_errors} episode(s) the controller crashed or returned an invalid action, which ends the "
            f"episode at once. The first error was: {err}. Fix this first."
        )
        if r.controller_errors == n:
            return _finish(task, lines)

    if failed:
        lines.append("")
        lines.append(f"What I saw in the {failed} failed episode(s) (averages over them):")
        lines.extend("- " + b for b in _failure_bullets(task, result, phases))
        if r.failure_notes:
            examples = "; ".join(note for note in r.failure_notes[:3])
            lines.append(f"Examples (reset seed: final distances in m): {examples}.")
    if ok and failed and ok / n >= 0.5:
        lines.append("")
        lines.append("Most episodes already succeed, so keep the overall approach and fix the failure cases above.")
    over = a.get("frac_actions_over_limit", 0.0)
    if failed and over > 0.5 and a.get("stalls", {}).get("oscillating"):
        lines.append(f"Note: {_pct(over)} of the commands were beyond the limits and were cut to them; commanding "
                     "more than the remaining distance makes the gripper overshoot near a goal.")
    return _finish(task, lines)


def _finish(task: PromptTask, lines: list) -> str:
    if task.feedback_notes:
        lines.append("")
        lines.append("Notes from the task author:")
        lines.extend(f"- {note}" for note in task.feedback_notes)
    return "\n".join(lines)


def _failure_bullets(task: PromptTask, result: CandidateResult, phases: Optional[dict]) -> list:
    r, a = result.report, result.analysis or {}
    d = r.diagnostics
    failed = max(1, int(sum(not s for s in r.successes)))
    has_objects = any(k.startswith("frac_never_moved/") for k in d)
    if task.simulator == "robosuite":
        return _rlbench_object_bullets(d) + _behaviour_bullets(task, result, phases, True, failed)
    grasp_task = any(k.startswith("frac_lifted/") for k in d)
    out = []

    finals = {k.split("/", 1)[1]: v for k, v in d.items() if k.startswith("final_dist/")}
    mins = {k.split("/", 1)[1]: v for k, v in d.items() if k.startswith("min_dist/")}
    for pair, dist in finals.items():
        x, y = pair.split("-", 1)
        text = f"at the end the {_n(x)} was {dist:.3f} m from the {_n(y)}"
        if y.startswith("target") and x.startswith("gripper") and not has_objects:
            text += f" (it has to be within {SUCCESS_DIST:.2f} m)"
        if pair in mins:
            m = mins[pair]
            if m < SUCCESS_DIST and dist > SUCCESS_DIST:
                text += (f"; it had come within {m:.3f} m, close enough to succeed, but did not stay there "
                         "(pushed past the target or knocked away afterwards)")
            else:
                text += f"; the closest it ever got was {m:.3f} m"
        out.append(text)

    for key, value in d.items():
        kind, _, obj = key.partition("/")
        if kind == "frac_never_moved" and value >= 0.3:
            how = "grasp" if grasp_task else "push"
            out.append(f"in {_pct(value)} of them the {_n(obj)} never moved at all: the gripper did not {how} it")
        elif kind == "frac_lifted" and value < 0.7:
            out.append(f"the {_n(obj)} was lifted off the table in only {_pct(value)} of them, so the grasp usually "
                       "failed (the fingers must be open while going down around it and close only when it is between them)")
        elif kind == "frac_off_table" and value > 0:
            out.append(f"in {_pct(value)} of them the {_n(obj)} fell off the table (it was pushed, struck or "
                       "dropped too hard, or in the wrong direction)")

    return out + _behaviour_bullets(task, result, phases, has_objects, failed)


def _behaviour_bullets(task: PromptTask, result: CandidateResult, phases: Optional[dict], has_objects: bool,
                       failed: int) -> list:
    """How the gripper behaved at the end of the failed episodes (stalls, phases, time): both simulators."""
    r, a = result.report, result.analysis or {}
    out = []
    if not has_objects and a.get("moved_away"):
        out.append(f"in {a['moved_away']} of them the gripper ended farther from the target than it started: "
                   "it moves in the wrong direction")

    stalls = a.get("stalls", {})
    examples = {e["kind"]: e for e in a.get("stall_examples", [])}

    def example(kind):
        e = examples.get(kind)
        if not e:
            return ""
        pos = ", ".join(f"{_n(k[:-9])} at {v}" for k, v in e["positions"].items())
        return f" (e.g. seed {e['seed']} from step {e['step']}: {pos})"

    if stalls.get("idle"):
        out.append(f"in {stalls['idle']} of them the gripper stood still at the end although the task was not done: the "
                   "controller returned (almost) zero motion, so it probably believes it is finished or a condition for "
                   "the next phase is never met" + example("idle"))
    if stalls.get("blocked"):
        out.append(f"in {stalls['blocked']} of them the controller kept commanding motion but the gripper did not move: "
                   "it is pressing against the table, an object or the edge of the workspace" + example("blocked"))
    if stalls.get("oscillating"):
        out.append(f"in {stalls['oscillating']} of them the gripper went back and forth without getting anywhere: the "
                   "phase decision may be flipping between two phases, or the commands overshoot" + example("oscillating"))

    last_phases = a.get("last_phases", {})
    if last_phases:
        parts = []
        for p, k in sorted(last_phases.items(), key=lambda kv: -kv[1]):
            desc = ""
            if phases:
                try:
                    desc = phases.get(int(p), "")
                except (TypeError, ValueError):
                    desc = ""
            parts.append(f"phase {p}{f' ({desc})' if desc else ''} in {k}")
        out.append("the controller was still in " + ", ".join(parts) + " of them when the episode ended")

    if getattr(task, "success_at", "ever") == "final":
        return out  # every episode runs to the step limit: its length says nothing
    full = sum(1 for length, s in zip(r.episode_lengths, r.successes) if not s and length >= result.max_steps)
    wrong_way = (not has_objects) and a.get("moved_away", 0) >= 0.5 * failed
    if full >= 0.8 * failed and not stalls and not wrong_way:
        out.append(f"{'all' if full == failed else 'most'} of them used all {result.max_steps} steps without stalling: "
                   "the controller is too slow (a step may move up to 0.05 m per axis; command the full "
                   "remaining distance and let the limit cut it)")
    elif full >= 0.8 * failed:
        out.append(f"{full} of them ran until the {result.max_steps}-step limit")
    return out


def _rlbench_object_bullets(d: dict) -> list:
    """Distances and object motion of the failed episodes of an RLBench-like task (from
    :mod:`torchrl_rlingua.controllers.diagnostics`'s diagnostics)."""
    out = []
    main = next((k.split("/", 1)[1] for k in d if k.startswith("moved/")), None)
    for key, dist in d.items():
        if not key.startswith("final_dist/gripper-"):
            continue
        obj = key.split("-", 1)[1]
        text = f"at the end the gripper was {dist:.3f} m from the {_n(obj)}"
        if obj == main and f"min_dist/gripper-{obj}" in d:
            text += f" (the closest it got was {d[f'min_dist/gripper-{obj}']:.3f} m)"
        out.append(text)
    if main is None:
        return out
    never = d.get(f"frac_never_moved/{main}", 0.0)
    if never >= 0.3:
        out.append(f"in {_pct(never)} of them the {_n(main)} never moved at all: the gripper did not get it to move")
    out.append(f"the {_n(main)} ended {d.get(f'moved/{main}', 0.0):.3f} m from where it started, and its highest "
               f"rise above its starting height was {d.get(f'max_rise/{main}', 0.0):.3f} m")
    for key, dist in d.items():
        if key.startswith("final_dist/") and not key.startswith("final_dist/gripper-"):
            x, y = key.split("/", 1)[1].split("-", 1)
            text = f"at the end the {_n(x)} was {dist:.3f} m (horizontally) from the {_n(y)}"
            if f"min_dist/{x}-{y}" in d:
                text += f"; the closest it ever got was {d[f'min_dist/{x}-{y}']:.3f} m"
            out.append(text)
    off = d.get(f"frac_off_table/{main}", 0.0)
    if off > 0:
        out.append(f"in {_pct(off)} of them the {_n(main)} fell off the table")
    closed = d.get("frac_ended_closed")
    if closed is not None:
        out.append(f"at the end the fingers were closed in {_pct(closed)} of them and open in the others")
    return out
