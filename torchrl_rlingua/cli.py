"""``rlingua`` command line.

::

    rlingua train --task PandaPush                    # the task's best preset (40 000 steps)
    rlingua train --task PandaPush --preset paper --total-steps 20000 --seed 1
    rlingua eval runs/PandaPush-rlingua-s0 --episodes 200 --video push.gif
    rlingua tasks                                   # registered tasks (and their prompt files)
    rlingua controller PandaPush --episodes 100     # a controller alone (--variant, --controller FILE, --random)

    rlingua synthesize PandaPush --llm http://127.0.0.1:8080/v1 --model qwen2.5-coder --feedback auto --rounds 2 --out out/push
    rlingua synthesize PandaPush --replay torchrl_rlingua/llm/dialogues --out out/push      # recorded dialogue
    rlingua synthesize push_button --replay torchrl_rlingua/llm/dialogues --out out/button  # RLBench-like, code template
    rlingua prompt PandaPush [--design code_template] [--stage 1|2]
    rlingua check out/push/controller.py [--task PandaPush] [--episodes 100]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path


def _client(args):
    from .llm.clients import OpenAIChatClient, ReplayClient

    if args.replay and args.llm:
        raise SystemExit("rlingua: use either --llm or --replay, not both")
    if args.replay:
        return ReplayClient(args.replay)
    base_url = args.llm or os.environ.get("OPENAI_BASE_URL")
    if not base_url and not os.environ.get("OPENAI_API_KEY"):
        raise SystemExit("rlingua: no LLM: pass --llm URL --model M (any OpenAI-compatible endpoint), set "
                         "OPENAI_API_KEY for OpenAI, or --replay DIR for a recorded dialogue")
    api_key = os.environ.get(args.api_key_env) if args.api_key_env else None
    return OpenAIChatClient(model=args.model, base_url=base_url, api_key=api_key, temperature=args.temperature,
                            max_tokens=args.max_tokens, timeout=args.timeout, max_retries=args.retries,
                            seed=args.llm_seed)


def cmd_synthesize(args) -> int:
    from .llm.clients import LLMError
    from .llm.pipeline import NoUsableCodeError, synthesize
    from .llm.tasks import load_task

    task = load_task(args.task, design=args.design, task_file=args.task_file)
    client = _client(args)
    feedback = args.feedback or ("replay" if args.replay else "auto")
    try:
        result = synthesize(task, client, feedback=feedback, rounds=args.rounds, episodes=args.episodes, seed=args.seed,
                            out_dir=args.out, max_repairs=args.repairs)
    except NoUsableCodeError as err:
        print(f"rlingua: {err}\n(the transcript so far is in {Path(args.out) / 'transcript.json'})", file=sys.stderr)
        return 2
    except LLMError as err:
        print(f"rlingua: {err}", file=sys.stderr)
        return 3
    print(result.summary())
    print(f"wrote {Path(args.out) / 'controller.py'}, transcript.json, summary.json")
    return 0


def cmd_tasks(args) -> int:
    from .llm.tasks import list_tasks
    from .tasks import get_task, task_names

    prompt_files = set(list_tasks())
    for name in task_names():
        spec = get_task(name)
        prompts = spec.prompt_task if spec.prompt_task in prompt_files else "-"
        print(f"{name:38s} family={spec.family:8s} success={spec.success_at:5s} "
              f"controllers={','.join(spec.controller_variants) or '-':24s} prompts={prompts}")
    registered = {get_task(n).prompt_task for n in task_names()}
    prompts_only = sorted(prompt_files - registered)
    if prompts_only:
        print(f"prompt files of tasks with no simulator here (rlingua prompt works on them): {', '.join(prompts_only)}")
    return 0


def cmd_train(args) -> int:
    from .controllers import ControllerFailure
    from .train import ConfigError, resolve, train
    from .train.config import overrides_from_namespace

    try:
        summary = train(resolve(overrides_from_namespace(args)), argv=["rlingua", *sys.argv[1:]])
    except ConfigError as err:
        print(f"rlingua train: error: {err}", file=sys.stderr)
        return 2
    except ControllerFailure as err:  # the controller failed call after call: a bad controller file, not a crash
        hint = f"; `rlingua check {args.controller} --task {args.task}` explains" if args.controller else ""
        print(f"rlingua train: error: {err}{hint}", file=sys.stderr)
        return 2
    _print_to_a_reader_that_may_be_gone(json.dumps(summary))
    return 0


def _print_to_a_reader_that_may_be_gone(text: str) -> None:
    """Print a result line; if the reading end of stdout has closed (a sweep stopped with Ctrl-C), the run's
    files already hold it, so end quietly instead of with a BrokenPipeError traceback."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at interpreter exit


def whole(low: int):
    """An argparse type: a whole number >= ``low`` (a bad one is argparse's one-line error naming the flag)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}, got {value}")
        return value
    return parse


def number(low: float, strict: bool = False):
    """An argparse type: a number >= ``low`` (> ``low`` with ``strict``)."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        if not (value > low if strict else value >= low):
            raise argparse.ArgumentTypeError(f"must be {'>' if strict else '>='} {low}, got {value}")
        return value
    return parse


def cmd_eval(args) -> int:
    import torch

    from .train import load_run
    from .train.failures import format_failures
    from .train.heldout import heldout_controller, heldout_success, record_video, video_writer_problem

    if args.video and (problem := video_writer_problem(Path(args.video))):  # before any episode is played
        print(f"rlingua eval: error: --video {args.video}: {problem}", file=sys.stderr)
        return 2
    torch.set_num_threads(args.threads)
    try:
        run = load_run(args.run)
    except FileNotFoundError as err:
        print(f"rlingua eval: error: {err}", file=sys.stderr)
        return 2
    if not (run.path / "checkpoint" / "manifest.json").exists():
        print(f"rlingua eval: error: {run.path} has no checkpoint", file=sys.stderr)
        return 2
    result = {"run": str(run.path), "step": int(run.evals[-1]["step"]) if run.evals else None}
    if args.episodes > 0:
        result["heldout"] = heldout_success(run, args.episodes)
        result["deployed"] = run.deployed
        if args.controller and run.config.plays_controller:
            result["controller"] = heldout_controller(run, args.episodes)
        path = run.path / "heldout.json"
        earlier = []
        if path.exists():  # a run measured again at a later step keeps its earlier figures
            old = json.loads(path.read_text())
            earlier = old.get("earlier", [])
            if "heldout" in old and old.get("step") != result["step"]:
                earlier.append({"step": old.get("step"), "heldout": old["heldout"]})
        path.write_text(json.dumps({**result, **({"earlier": earlier} if earlier else {})}, indent=2))
        played = {**result["heldout"], **({"controller": result["controller"]} if "controller" in result else {})}
        for name, r in played.items():
            mark = " (deployed)" if name == result["deployed"] else ""
            print(f"{name + mark:19s} {r['success']:.3f} ± {r['stderr']:.3f} over {r['episodes']} held-out episodes "
                  f"(final step {r['success_final']:.3f}, ever {r['success_ever']:.3f})")
        for name, r in played.items():
            print(format_failures(name, r["failures"]))
    if args.against_controller:
        from .train.deviation import action_dim_names, format_deviations, policy_against_controller

        try:
            deviations = policy_against_controller(run, args.against_controller,
                                                   [args.weights] if args.weights else None)
        except ValueError as err:
            print(f"rlingua eval: error: {err}", file=sys.stderr)
            return 2
        print(format_deviations(deviations, action_dim_names(run.make_env().action_layout)))
        result["against_controller"] = [vars(d) for d in deviations]
        (run.path / "against_controller.json").write_text(json.dumps(
            {"step": result["step"], "deviations": result["against_controller"]}, indent=2))
    if args.video:
        path = record_video(run, args.video, episodes=args.video_episodes, weights=args.weights)
        print(f"wrote {path}")
    return 0


def cmd_report(args) -> int:
    from .results import ExperimentError
    from .results.report import run

    try:
        written = run(args)
    except ExperimentError as err:
        print(f"rlingua report: error: {err}", file=sys.stderr)
        return 2
    print(f"wrote {len(written)} files (summary.csv, INDEX.md, figures and tables under benchmarks/results/)")
    return 0


def cmd_controller(args) -> int:
    from .controllers.evaluate import main as evaluate_main

    evaluate_main(args.rest, prog="rlingua controller")
    return 0


def cmd_prompt(args) -> int:
    from .llm.prompts import build_prompts
    from .llm.tasks import load_task

    ps = build_prompts(load_task(args.task, design=args.design, task_file=args.task_file))
    if args.stage in (None, "1"):
        print(f"=== system ===\n{ps.system}\n\n=== stage 1: task description (P-1..P-5) ===\n{ps.stage1}\n")
    if args.stage in (None, "2"):
        parts = "P-6, P-7, P-9" if "P-9" in ps.components else "P-6, P-7"
        print(f"=== stage 2: code guidelines ({parts}) ===\n{ps.stage2}")
    return 0


def cmd_check(args) -> int:
    from .llm.evaluation import dry_run, evaluate_candidate
    from .controllers.loading import header_task, load_controller_file, read_controller_source
    from .llm.tasks import load_task

    source = read_controller_source(args.file)
    task_name = args.task or header_task(source)
    if not task_name:
        raise SystemExit("rlingua: which task? pass --task (the file has no '# rlingua-task:' header)")
    task = load_task(task_name)
    fn = load_controller_file(args.file, task=task.name)
    dry = dry_run(task, fn, source=source)
    print("dry run: " + ("ok" if dry.ok else "FAILED") + (f"\n  {dry.text()}" if dry.text() else "")
          + f"\n  mean call time {dry.mean_call_us:.1f} us")
    if not dry.ok:
        return 1
    res = evaluate_candidate(task, fn, code=source, episodes=args.episodes, seed=args.seed, dry=dry)
    print(res.summary())
    return 0


def build_parser() -> argparse.ArgumentParser:
    from .train.config import OneLineArgumentParser

    p = OneLineArgumentParser(prog="rlingua", description="LLM-written robot controllers (RLingua)")
    sub = p.add_subparsers(dest="command", required=True, parser_class=OneLineArgumentParser)

    s = sub.add_parser("synthesize", help="ask an LLM for a controller, evaluate it, give feedback, write it out")
    s.add_argument("task", help="task name: PandaReach, PandaPush, PandaPickAndPlace, PandaSlide, PandaStack, or an "
                                "RLBench-like robosuite task (push_button, open_drawer, ...; see `rlingua tasks`)")
    s.add_argument("--llm", metavar="URL", help="OpenAI-compatible base URL, e.g. http://127.0.0.1:8080/v1 "
                                                "(default $OPENAI_BASE_URL, else api.openai.com)")
    s.add_argument("--model", help="model name (default $RLINGUA_MODEL or $OPENAI_MODEL)")
    s.add_argument("--replay", metavar="DIR", help="answer from recorded transcripts (a directory or a .json file)")
    s.add_argument("--feedback", choices=("interactive", "auto", "replay"),
                   help="who writes the feedback rounds (default: auto; replay with --replay)")
    s.add_argument("--rounds", type=whole(0), default=2, help="most feedback rounds (default 2)")
    s.add_argument("--out", required=True, metavar="DIR", help="output directory")
    s.add_argument("--episodes", type=whole(1), default=20, help="seeded evaluation episodes per round (default 20)")
    s.add_argument("--seed", type=whole(0), default=0, help="first evaluation seed (default 0)")
    s.add_argument("--design", choices=("human_feedback", "code_template"), help="prompt design (default: the task file's)")
    s.add_argument("--task-file", help="a task .toml file instead of the shipped one")
    s.add_argument("--repairs", type=whole(0), default=2, help="repair requests per stage when a reply has no usable code")
    s.add_argument("--temperature", type=number(0.0), default=0.2)
    s.add_argument("--max-tokens", type=whole(1), default=2048)
    s.add_argument("--timeout", type=number(0.0, strict=True), default=120.0, help="seconds per LLM request, in all (an endpoint that drips its answer is cut off)")
    s.add_argument("--retries", type=whole(0), default=4, help="retries of transient LLM errors")
    s.add_argument("--llm-seed", type=int, default=None, help="sampling seed sent to the endpoint (if it supports one)")
    s.add_argument("--api-key-env", metavar="VAR", help="read the API key from this environment variable "
                                                        "instead of OPENAI_API_KEY")
    s.set_defaults(func=cmd_synthesize)

    t = sub.add_parser("tasks", help="list the registered tasks (family, success convention, controllers, prompt file)")
    t.set_defaults(func=cmd_tasks)

    from .train.config import TrainConfig, add_config_arguments

    tr = sub.add_parser("train", help="train RLingua (or --no-controller: TD3) on a task, with a preset",
                        description=TrainConfig.__doc__ + " Flags override the preset (default: the task's best).")
    add_config_arguments(tr)
    tr.set_defaults(func=cmd_train)

    ev = sub.add_parser("eval", help="held-out evaluation of a run's checkpoint (live, target and averaged actors), "
                                     "and a video")
    ev.add_argument("run", help="a run folder (rlingua train's --out)")
    ev.add_argument("--episodes", type=whole(0), default=200, help="held-out episodes per weight set (0: none)")
    ev.add_argument("--no-controller", dest="controller", action="store_false",
                    help="don't also play the run's controller alone on the held-out episodes (heldout.json's "
                         "'controller'; runs trained without one never do)")
    ev.add_argument("--video", metavar="FILE", help="write a video of a few episodes (.gif, or .mp4 with imageio)")
    ev.add_argument("--video-episodes", type=whole(1), default=3)
    ev.add_argument("--weights", choices=("live", "target", "average", "best"),
                    help="actor of the video (default: the one the run hands over, summary.json's deployed) and of "
                         "--against-controller (default: every set)")
    ev.add_argument("--against-controller", type=whole(0), nargs="?", const=20, default=0, metavar="N",
                    help="also play N held-out episodes (default 20) and print, per action dimension, how far the "
                         "actor's actions are from the controller's at the states it visits (against_controller.json)")
    ev.add_argument("--threads", type=whole(1), default=1)
    ev.set_defaults(func=cmd_eval)

    from .results.report import add_report_arguments

    rp = sub.add_parser("report", help="the benchmark report: summary.csv, INDEX.md, figures and tables of the "
                                       "experiments in benchmarks/experiments/")
    add_report_arguments(rp)
    rp.set_defaults(func=cmd_report)

    # its arguments are controllers.evaluate's own, forwarded by main() (argparse.REMAINDER drops a leading --help)
    ct = sub.add_parser("controller", help="a controller alone in its task (success, where it fails)", add_help=False)
    ct.set_defaults(func=cmd_controller)

    pr = sub.add_parser("prompt", help="print the assembled prompts of a task")
    pr.add_argument("task")
    pr.add_argument("--design", choices=("human_feedback", "code_template"))
    pr.add_argument("--task-file")
    pr.add_argument("--stage", choices=("1", "2"))
    pr.set_defaults(func=cmd_prompt)

    c = sub.add_parser("check", help="compile a controller file in the sandbox, dry-run and evaluate it")
    c.add_argument("file")
    c.add_argument("--task")
    c.add_argument("--episodes", type=whole(1), default=100)
    c.add_argument("--seed", type=whole(0), default=0)
    c.set_defaults(func=cmd_check)
    return p


def main(argv=None) -> int:
    import logging

    logging.getLogger("torchrl").setLevel(logging.WARNING)  # its INFO lines (buffer shapes) are noise here
    parser = build_parser()
    args, rest = parser.parse_known_args(argv)
    if args.func is cmd_controller:
        args.rest = rest
    elif rest:
        parser.error(f"unrecognized arguments: {' '.join(rest)}")
    try:
        return int(args.func(args) or 0)
    except user_errors() as err:
        print(f"rlingua {args.command}: error: {describe_user_error(err)}", file=sys.stderr)
        return 2


def user_errors() -> tuple[type[BaseException], ...]:
    """What a user's input can raise (a task, variant, task file, experiment or path that does not exist,
    a controller file the sandbox refuses): one line each, never a traceback."""
    from .controllers import ControllerFileError, UnknownVariantError
    from .llm.tasks import TaskFileError
    from .llm.transcript import TranscriptError
    from .results.experiments import ExperimentError
    from .sandbox import UnsafeCodeError
    from .tasks.registry import UnknownTaskError
    from .train.config import ConfigError
    from .train.run_dir import RunFolderError

    return (UnknownTaskError, UnknownVariantError, ControllerFileError, RunFolderError, TaskFileError, ExperimentError,
            TranscriptError, ConfigError, UnsafeCodeError, FileNotFoundError, FileExistsError, IsADirectoryError,
            NotADirectoryError)


def describe_user_error(err: BaseException) -> str:
    if isinstance(err, OSError) and err.filename is not None:
        return f"{err.strerror.lower()}: {err.filename}"
    return str(err.args[0]) if isinstance(err, KeyError) and err.args else str(err)


if __name__ == "__main__":
    sys.exit(main())
