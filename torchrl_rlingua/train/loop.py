"""`train`: one RLingua (or TD3) run from a resolved config, top to bottom.

env → controller → networks → buffers (+HER) → mixed collector → loss → loop: collect a batch
(already routed into R_LLM / R_RL), ``utd`` updates per env step, evaluate, checkpoint. Resumable:
``--resume`` continues from the run folder's last checkpoint with nothing lost (buffers, episodes in
flight, the selector's p, optimisers, RNG, eval rounds).
"""
from __future__ import annotations

import json
import time
from typing import Optional

import torch
from torchrl.checkpoint import CheckpointError
from tqdm import tqdm

from ..controllers.competence import CompetenceFit
from ..evaluation import eval_round_seed
from ..plotting import plot_learning_curve
from . import builders as B
from .best_weights import BestWeights
from .config import ConfigError
from .evaluator import COMPETENCE_ROUND, CONTROLLER_EVAL_ROUND, INITIAL_EVAL_ROUND, TrainingEvaluator, deployed_weights, success_of
from .interrupt import StopRequest
from .learner import TD3Learner
from .presets import ResolvedConfig
from .run_dir import RunDir
from .trust import ControllerTrust


def plain_torchrl_log() -> None:
    """TorchRL's console logger without its INFO chatter, and without colour codes unless stdout is a
    terminal (a run's ``log.txt`` is usually a redirected stdout)."""
    import logging
    import sys

    log = logging.getLogger("torchrl")
    log.setLevel(max(log.level, logging.WARNING))
    if not sys.stdout.isatty():
        for handler in log.handlers:
            handler.setFormatter(logging.Formatter("%(asctime)s [%(name)s][%(levelname)s] %(message)s"))


def train(resolved: ResolvedConfig, *, argv: Optional[list[str]] = None) -> dict:
    """Train; return the summary (also printed as the last JSON line by ``rlingua train``).

    A run stopped by ``stop_after`` or ``stop_at`` returns ``{"frames", "finished": False, "out"}``.
    """
    cfg = resolved.config
    run = RunDir(cfg.out or f"runs/{cfg.run_name}")
    has_checkpoint = (run.checkpoint / "manifest.json").exists()
    if cfg.resume and not has_checkpoint:
        raise ConfigError(f"--resume: {run.path} has no checkpoint to resume from")
    if has_checkpoint and not cfg.resume:
        raise ConfigError(f"--out {run.path} already holds a run: pass --resume to continue it, or choose another --out")
    if not cfg.resume:
        run.write_metadata(resolved, argv)
    plain_torchrl_log()
    torch.manual_seed(cfg.seed)
    torch.set_num_threads(cfg.threads)

    # Env and controller. The td3 method keeps the controller in the loop with p = 0, so both
    # methods run the same code.
    env = B.make_env(cfg, seed=cfg.seed)
    controller = B.make_controller(cfg, env)
    selector = B.make_selector(cfg)
    nets = B.make_networks(cfg, env)
    buffers = B.make_replay_buffers(cfg, env, capacity=resolved.replay_capacity)
    competence = B.make_competence(cfg, env)
    collector = B.make_collector(cfg, nets.exploration_policy, controller, selector, buffers,
                                 B.make_collector_env_factory(cfg), competence)
    loss, target_update = B.make_loss(cfg, nets.actor, nets.critic, env)
    optim_actor, optim_critic = B.make_optimizers(cfg, loss)
    average = B.make_weight_average(cfg, loss)
    checkpoint = B.make_checkpoint(loss=loss, collector=collector, llm_buffer=buffers.llm_buffer,
                                   rl_buffer=buffers.rl_buffer, optim_actor=optim_actor, optim_critic=optim_critic,
                                   normalizer=nets.normalizer, actor_average=average, competence=competence)
    progress = {"updates": 0, "evals": []}
    if cfg.resume:
        saved = json.loads((run.checkpoint / "manifest.json").read_text())["components"]
        try:
            checkpoint.load(run.checkpoint, components=list(saved))
        except CheckpointError as err:
            first = str(err).strip().splitlines()[0]
            raise ConfigError(f"--resume: the checkpoint in {run.checkpoint} does not load into this run ({first})") from None
        progress = run.read_progress()
        # Only now: a resume that fails leaves the run's config.json and run.json as they were.
        run.write_metadata(resolved, argv)
    logger = B.make_logger(cfg, run.logs)

    frames = start_frames = collector.frames
    loop_started = time.time()
    evaluator = TrainingEvaluator(B.make_env(cfg), nets.acting_actor, episodes=cfg.eval_episodes, seed=cfg.seed,
                                  average=average, target=loss.target_actor_network_params if cfg.eval_target else None,
                                  logger=logger, started=loop_started - progress.get("elapsed", 0.0))
    if cfg.plays_controller and "controller_success" not in progress:
        # The controller alone, once: the line the policy should pass (and the trust schedule's yardstick).
        plain = B.make_env(cfg, residual=False) if cfg.residual else evaluator.env
        progress["controller_success"] = evaluator.controller_success(B.make_controller(cfg, plain),
                                                                      CONTROLLER_EVAL_ROUND, env=plain)
        if plain is not evaluator.env:
            plain.close()
    if competence is not None and "competence" not in progress:
        # Before the first batch: the mixer reads C(s) from the first step on.
        with evaluator.timed():
            progress["competence"] = B.fit_controller_competence(
                cfg, competence, B.make_controller(cfg, evaluator.env), evaluator.env,
                eval_round_seed(cfg.seed, COMPETENCE_ROUND))
        if cfg.progress:
            tqdm.write(CompetenceFit(**progress["competence"]).summary_line())
    if cfg.uses_controller and not cfg.q_filter and progress["controller_success"] < cfg.q_filter_below:
        loss.q_filter = True  # before the learner, whose compiled step reads it once
    progress["q_filter"] = bool(loss.q_filter)
    learner = TD3Learner(loss, optim_actor, optim_critic, target_update, batch_size=cfg.batch_size,
                         policy_delay=cfg.policy_delay, average=average, updates=progress["updates"],
                         device=B.resolve_device(cfg), compile=cfg.compile,
                         sample_ahead=cfg.sample_ahead)
    trust = None
    if cfg.schedule == "trust" and cfg.uses_controller:
        trust = ControllerTrust(selector, loss, margin=cfg.trust_margin, step=cfg.trust_step, floor=cfg.trust_floor)
        trust.set_controller_success(progress["controller_success"])
        if "trust" in progress:
            trust.load_state_dict(progress["trust"])
    best = BestWeights() if cfg.keep_best and nets.normalizer is None else None
    if best is not None and "best" in progress and not best.load(run.path, progress["best"]):
        tqdm.write(f"{run.path}: best_actor.pt does not hold the weights progress.json names: the best weights are kept anew from here")
        del progress["best"]
    weight_sets = {"live": lambda: loss.actor_network_params, "target": lambda: loss.target_actor_network_params,
                   "average": lambda: average.average}
    bar = tqdm(total=cfg.total_steps, initial=frames, disable=not cfg.progress, unit="step")

    def evaluate(step: int) -> None:
        # The step-0 eval has a round of its own, so round k is the k-th eval after it (as before step-0 evals).
        later = sum(1 for e in progress["evals"] if int(e["step"]) > 0)
        entry = evaluator(step, INITIAL_EVAL_ROUND if step == 0 else later, collector.p)
        if trust is not None and step > 0:
            entry["trust"] = trust.observe(entry["success"])
            progress["trust"] = trust.state_dict()
        progress["evals"].append(entry)
        if best is not None and step > 0 and best.observe(progress["evals"], lambda name: weight_sets[name]().data):
            progress["best"] = best.meta
        bar.set_postfix(p=f"{collector.p:.3f}", success=f"{entry['success']:.2f}")

    def save() -> None:
        B.save_checkpoint(checkpoint, run.checkpoint)
        if best is not None:
            best.save(run.path)
        progress["elapsed"] = time.time() - evaluator.started
        progress["updates"] = learner.updates
        run.write_progress(progress)

    if not progress["evals"]:
        evaluate(frames)  # step 0: where the curve starts
    next_eval = (frames // cfg.eval_interval + 1) * cfg.eval_interval
    next_checkpoint = (frames // cfg.checkpoint_interval + 1) * cfg.checkpoint_interval
    limits = [frames + cfg.stop_after] if cfg.stop_after else []
    if cfg.stop_at:
        limits.append(cfg.stop_at)
    stop_at = min(limits, default=None)
    with StopRequest() as stop_request:  # Ctrl-C / SIGTERM: stop at the next batch, checkpointed
        for batch in (collector if stop_at is None or frames < stop_at else ()):
            n = batch.numel()
            frames += n
            bar.update(n)
            if nets.normalizer is not None:
                nets.normalizer.update(batch)
            # Transitions reach the buffers when their episode ends: the first may still be in flight.
            if frames >= cfg.learning_starts and len(buffers.rl_buffer) + len(buffers.llm_buffer) > 0:
                updates = learner.update(buffers.rl_buffer, buffers.llm_buffer, int(n * cfg.utd),
                                         train_actor=frames >= cfg.actor_learning_starts)
                for name, value in updates.items():
                    logger.log_scalar(f"train/{name}", value, step=frames)
                B.sync_acting_weights(nets)
            logger.log_scalar("train/p_llm", collector.p, step=frames)
            logger.log_scalar("train/from_controller", batch["from_controller"].float().mean().item(), step=frames)
            if frames >= next_eval:
                evaluate(frames)
                next_eval += cfg.eval_interval
            if frames >= next_checkpoint:
                save()
                next_checkpoint += cfg.checkpoint_interval
            if (stop_at is not None and frames >= stop_at) or stop_request:
                break
    loop_seconds, eval_seconds = time.time() - loop_started, evaluator.seconds
    finished = frames >= cfg.total_steps
    if finished and progress["evals"][-1]["step"] != frames:
        evaluate(frames)
    bar.close()
    save()
    collector.shutdown()
    if not finished:
        stopped = {"stopped_by": stop_request.signal_name} if stop_request else {}
        return {"frames": frames, "finished": False, "out": str(run.path), "resume_with": "--resume", **stopped}

    run.write_eval_csv(progress["evals"])
    plot_learning_curve(run.path / "eval.csv", run.path / "learning_curve.png", title=f"{cfg.task} ({cfg.method})")
    deployed = deployed_weights(progress["evals"], best=progress.get("best"))
    final_success = progress["best"]["success"] if deployed == "best" else success_of(progress["evals"][-1], deployed)
    summary = {"final_success": final_success,
               "frames": frames, "finished": True,
               "steps_per_second": (frames - start_frames) / max(loop_seconds, 1e-9),
               # the same without the evaluation rounds (whose cost depends on eval_interval and eval_episodes)
               "training_steps_per_second": (frames - start_frames) / max(loop_seconds - eval_seconds, 1e-9),
               "eval_seconds": eval_seconds, "out": str(run.path),
               "controller_failures": collector.controller_failures, "routed_llm": collector.router.routed_llm,
               "routed_rl": collector.router.routed_rl, "pending": collector.router.pending_frames,
               "controller_success": progress.get("controller_success"), "q_filter": progress["q_filter"],
               **({"competence": progress["competence"]} if "competence" in progress else {}),
               "deployed": deployed, **({"best": progress["best"]} if "best" in progress else {})}
    if learner.compiled is not None:
        summary["compile_seconds"] = learner.compiled.compile_seconds  # within steps_per_second's time
    run.write_summary(summary)
    return summary
