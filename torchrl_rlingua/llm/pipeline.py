"""The RLingua synthesis loop: prompts -> LLM -> sandboxed controller -> simulator -> feedback.

::

    from torchrl_rlingua.llm.pipeline import synthesize
    from torchrl_rlingua.llm.clients import OpenAIChatClient
    result = synthesize("PandaPush", OpenAIChatClient(model="qwen2.5-coder-7b-instruct",
                                                      base_url="http://127.0.0.1:8080/v1"),
                        feedback="auto", rounds=2, out_dir="out/push")
    result.controller      # the sandboxed function of the best round

Stages (the names used in transcripts, replay and errors): ``task_description`` (stage 1: P-1..P-5),
``code_guidelines`` (stage 2: P-6, P-7, [P-9]), ``feedback_<k>`` (round k: P-8); a reply that has no
usable code is answered with a repair request, stage ``<stage>/repair_<j>`` (at most
``max_repairs`` per stage, then :class:`NoUsableCodeError`).
"""
from __future__ import annotations

import json
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional, Union

from .clients import LLMClient
from .evaluation import CandidateResult, DryRunReport, dry_run, evaluate_candidate
from .extract import NoCodeError, extract_code
from .feedback import auto_feedback
from .prompts import build_prompts, feedback_prompt, parse_phases, repair_prompt
from ..sandbox import ControllerTimeoutError, SandboxResourceError, UnsafeCodeError, compile_controller
from ..atomic_files import write_text_atomic
from ..sandbox.errors import bounded_text
from .tasks import PromptTask, load_task
from .transcript import Exchange, Transcript, now_iso

_HEADER_LINE = re.compile(r"^#\s*rlingua-(task|inputs|design):.*\n?", re.MULTILINE)

__all__ = ["synthesize", "SynthesisResult", "NoUsableCodeError", "accept_reply", "controller_file_text",
           "FEEDBACK_MODES"]

FEEDBACK_MODES = ("auto", "interactive", "replay")


class NoUsableCodeError(ValueError):
    """The LLM gave no usable controller at a stage, even after the repair requests."""

    def __init__(self, task: str, stage: str, problem: str, attempts: int):
        self.task, self.stage, self.problem, self.attempts = task, stage, problem, attempts
        super().__init__(f"no usable code from the LLM for task {task!r} at stage {stage!r} after {attempts} "
                         f"attempt(s); last problem: {problem}")


class _Rejected(Exception):
    pass


@dataclass
class SynthesisResult:
    task: str
    transcript: Transcript
    rounds: list = field(default_factory=list)  # CandidateResult per round (index = round)
    best: Optional[CandidateResult] = None
    controller: Optional[Callable] = None
    code: Optional[str] = None
    out_dir: Optional[Path] = None
    stopped_because: str = ""

    def summary(self) -> str:
        lines = [f"{self.task}: {len(self.rounds)} round(s); {self.stopped_because}"]
        for r in self.rounds:
            lines.append(f"  round {r.round_index}: success {r.success_rate:.2f} over {r.report.episodes} episodes, "
                         f"mean episode length {r.report.mean_episode_length:.1f}")
        if self.best is not None:
            lines.append(f"  written: round {self.best.round_index} (success {self.best.success_rate:.2f})")
        return "\n".join(lines)


def _sandbox_kwargs(task: PromptTask, extra: Optional[dict]) -> dict:
    kw = dict(extra or {})
    if task.design == "code_template":
        from .primitives import available_primitives

        kw.setdefault("allowed_names", available_primitives())
    return kw


def accept_reply(task: PromptTask, reply: str, *, entry: str = "controller", sandbox: Optional[dict] = None,
                 check: bool = True, observations=None):
    """Extract, compile (sandboxed) and dry-run a reply; return ``(code, fn, dry_report)``.

    Raises NoCodeError / UnsafeCodeError / _Rejected (dry run failed) / errors of the module body.
    """
    code = extract_code(reply, entry)
    fn = compile_controller(code, entry=entry, inputs=task.inputs, **_sandbox_kwargs(task, sandbox))
    dry = None
    if check and task.simulated:
        dry = dry_run(task, fn, source=code, observations=observations)
        if not dry.ok:
            raise _Rejected("; ".join(dry.problems))
    return code, fn, dry


def _problem_text(err: BaseException) -> str:
    if isinstance(err, UnsafeCodeError):
        return "the sandbox refused the code:\n" + "\n".join(str(v) for v in err.violations[:10])
    if isinstance(err, NoCodeError):
        return str(err)
    if isinstance(err, _Rejected):
        return f"the code ran but failed its check on sampled observations: {err}"
    if isinstance(err, (ControllerTimeoutError, SandboxResourceError)):
        return f"running the module body failed: {err}"
    return f"running the code failed: {type(err).__name__}: {err}"


def controller_file_text(task: PromptTask, code: str, *, round_index: int, success_rate: Optional[float], episodes: int,
                         responder: str) -> str:
    score = f"success {success_rate:.2f} over {episodes} seeded episodes" if success_rate is not None else "not evaluated"
    head = [
        f"# rlingua controller for {task.name} (round {round_index}; {score})",
        f"# rlingua-task: {task.name}",
        f"# rlingua-design: {task.design}",
        f"# rlingua-inputs: {', '.join(task.inputs)}",
        f"# answered by: {responder}",
        "# Load it with torchrl_rlingua.llm.load_controller_file(path): it is compiled in the sandbox.",
        "",
    ]
    code = _HEADER_LINE.sub("", code)  # only the header written here describes the file
    return "\n".join(head) + code.rstrip("\n") + "\n"


def _default_interact(prompt: str) -> Optional[str]:
    # the prompt quotes the model's own text (its phases): terminal escapes are shown, not obeyed
    print("\n".join(bounded_text(line, 20_000) for line in prompt.split("\n")), flush=True)
    lines = []
    while True:
        try:
            line = input("> " if not lines else "  ")
        except EOFError:
            return None if not lines else "\n".join(lines)
        if not line.strip():
            break
        lines.append(line)
    text = "\n".join(lines).strip()
    if text.lower() in ("", "stop", "q", "quit"):
        return None
    return text


def synthesize(
    task: Union[str, PromptTask],
    client: LLMClient,
    *,
    feedback: Union[str, Callable] = "auto",
    rounds: int = 2,
    episodes: int = 20,
    seed: int = 0,
    design: Optional[str] = None,
    out_dir=None,
    max_repairs: int = 2,
    entry: str = "controller",
    sandbox: Optional[dict] = None,
    stop_at_target: bool = True,
    interact: Callable[[str], Optional[str]] = _default_interact,
    echo: Callable[[str], None] = lambda s: print(s, file=sys.stderr, flush=True),
    responder: Optional[str] = None,
    transcript_name: str = "transcript.json",
) -> SynthesisResult:
    """Run the two-stage dialogue and up to ``rounds`` feedback rounds; write the results to ``out_dir``.

    Args:
        task: task name or a loaded :class:`PromptTask`.
        client: any :class:`LLMClient` (live, replay or scripted).
        feedback: ``"auto"`` (written from rollout statistics), ``"interactive"`` (typed by the user
            after seeing the rollout summary; an empty answer or ``stop`` ends the loop, ``auto``
            sends the automatic text), ``"replay"`` (the recorded feedback of a ReplayClient), or
            ``fn(task, result, phases) -> str | None``.
        rounds: most feedback rounds after the first candidate.
        episodes, seed: the seeded evaluation of every candidate (episode i uses seed + i).
        out_dir: where to write ``controller.py`` (best round), ``round_<k>.py``, the transcript and
            ``summary.json``/``summary.txt``; None writes nothing.
        max_repairs: repair requests per stage when a reply has no usable code.
        sandbox: extra keyword arguments of :func:`compile_controller`.
        stop_at_target: stop once a round reaches the task's ``success_target``.
        responder: who answers, for the transcript (default: what the client reports).
    """
    spec = task if isinstance(task, PromptTask) else load_task(task, design=design)
    if not spec.simulated:
        raise NotImplementedError(f"synthesis needs a simulated task to evaluate candidates; {spec.name!r} "
                                  f"(family {spec.family.name}) has prompts only so far")
    if isinstance(feedback, str) and feedback not in FEEDBACK_MODES:
        raise ValueError(f"feedback must be one of {FEEDBACK_MODES} or a function, got {feedback!r}")
    if feedback == "replay" and not hasattr(client, "recorded_feedback"):
        raise ValueError("feedback='replay' needs a ReplayClient")
    prompts = build_prompts(spec, entry)
    out = Path(out_dir) if out_dir is not None else None
    transcript = Transcript(task=spec.name, design=spec.design, responder=responder or "")
    transcript.notes = {"episodes": episodes, "seed": seed, "feedback": feedback if isinstance(feedback, str) else "custom",
                        "client": client.describe(), "success_target": spec.success_target}
    result = SynthesisResult(task=spec.name, transcript=transcript, out_dir=out)
    messages = prompts.messages_stage1()
    observations = None

    def save():
        if out is not None:
            transcript.save(out / transcript_name)

    def ask(stage: str) -> str:
        c = client.complete(messages, task=spec.name, stage=stage)
        transcript.add(Exchange(stage=stage, messages=[dict(m) for m in messages], response=c.text, model=c.model,
                                params=c.params, timestamp=now_iso(), responder=responder or c.responder,
                                latency_s=c.latency_s, usage=c.usage))
        if not transcript.responder:
            transcript.responder = responder or c.responder
        messages.append({"role": "assistant", "content": c.text})
        save()
        return c.text

    def get_candidate(stage: str):
        nonlocal observations
        reply = ask(stage)
        for attempt in range(max_repairs + 1):
            try:
                if observations is None and spec.simulated:
                    from .evaluation import sample_observations

                    observations = sample_observations(spec)
                return accept_reply(spec, reply, entry=entry, sandbox=sandbox, observations=observations)
            except (NoCodeError, UnsafeCodeError, _Rejected, Exception) as err:  # noqa: BLE001
                problem = _problem_text(err)
                echo(f"[{spec.name}/{stage}] reply not usable: {' '.join(problem.split())[:300]}")
                if attempt == max_repairs:
                    save()
                    raise NoUsableCodeError(spec.name, stage, problem, attempt + 1) from err
                messages.append({"role": "user", "content": repair_prompt(problem, entry)})
                reply = ask(f"{stage}/repair_{attempt + 1}")

    # stage 1: the phases
    answer = ask("task_description")
    phases = parse_phases(answer)
    # stage 2: the code
    messages.append({"role": "user", "content": prompts.stage2})
    code, fn, dry = get_candidate("code_guidelines")
    fns = {}

    def run_round(k: int, code: str, fn, dry: Optional[DryRunReport]) -> CandidateResult:
        res = evaluate_candidate(spec, fn, code=code, round_index=k, episodes=episodes, seed=seed, dry=dry)
        result.rounds.append(res)
        fns[k] = fn
        transcript.rounds.append(res.to_dict())
        echo(res.summary())
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            write_text_atomic(out / f"round_{k}.py", controller_file_text(
                spec, code, round_index=k, success_rate=res.success_rate, episodes=res.report.episodes,
                responder=transcript.responder))
        save()
        return res

    res = run_round(0, code, fn, dry)
    result.stopped_because = f"ran all {rounds} feedback round(s)"
    for k in range(1, rounds + 1):
        if stop_at_target and res.success_rate >= spec.success_target:
            result.stopped_because = f"round {res.round_index} reached the success target {spec.success_target:.2f}"
            break
        stage = f"feedback_{k}"
        if feedback == "replay":
            try:
                content = client.recorded_feedback(spec.name, stage)
            except Exception:  # noqa: BLE001 - the record simply has no more rounds
                result.stopped_because = f"the recorded dialogue has no feedback round {k}"
                break
        else:
            if feedback == "auto":
                text = auto_feedback(spec, res, phases)
            elif feedback == "interactive":
                suggestion = auto_feedback(spec, res, phases)
                text = interact(
                    f"\n{res.summary()}\n\nSuggested feedback (type 'auto' to send it):\n{suggestion}\n\n"
                    f"Type your feedback for round {k} (end with an empty line; empty or 'stop' accepts the controller):"
                )
                if text is not None and text.strip().lower() == "auto":
                    text = suggestion
            else:
                text = feedback(spec, res, phases)
            if not text:
                result.stopped_because = f"no feedback given for round {k}"
                break
            content = feedback_prompt(text, k)
        messages.append({"role": "user", "content": content})
        code, fn, dry = get_candidate(stage)
        res = run_round(k, code, fn, dry)
    else:
        if stop_at_target and res.success_rate >= spec.success_target:
            result.stopped_because = f"round {res.round_index} reached the success target {spec.success_target:.2f}"

    best = max(result.rounds, key=lambda r: (r.success_rate, r.round_index))
    result.best, result.code, result.controller = best, best.code, fns[best.round_index]
    transcript.final_code, transcript.final_round = best.code, best.round_index
    save()
    if out is not None:
        write_text_atomic(out / "controller.py", controller_file_text(
            spec, best.code, round_index=best.round_index, success_rate=best.success_rate,
            episodes=best.report.episodes, responder=transcript.responder))
        summary = {"task": spec.name, "design": spec.design, "stopped_because": result.stopped_because,
                   "best_round": best.round_index, "rounds": [r.to_dict() for r in result.rounds],
                   "responder": transcript.responder, "client": client.describe()}
        write_text_atomic(out / "summary.json", json.dumps(summary, indent=2) + "\n")
        write_text_atomic(out / "summary.txt", result.summary() + "\n")
    return result
