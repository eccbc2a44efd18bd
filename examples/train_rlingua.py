"""RLingua: TD3 (+ HER on goal tasks) that starts from an LLM-written controller (Chen et al. 2024).

    python examples/train_rlingua.py                                  # PandaReach, the best preset (3 000 steps)
    python examples/train_rlingua.py --task PandaPush                 # 40 000 steps, controller labels (best preset)
    python examples/train_rlingua.py --task PandaPush --preset paper  # the paper's settings
    python examples/train_rlingua.py --task open_drawer --total-steps 25000   # an RLBench-like robosuite task
    python examples/train_rlingua.py --no-controller                  # plain TD3+HER, same code path
    python examples/train_rlingua.py --controller my_ctrl.py          # a controller from `rlingua synthesize`

The same run as ``rlingua train`` (same flags, presets and outputs), spelled out top to bottom from
the package's builders: config → env → controller → networks → buffers (+HER) → mixed collector →
loss → loop. ``rlingua train`` adds resuming (``--resume``, ``--stop-after``) and periodic
checkpoints; this script writes one checkpoint at the end. Outputs go to ``--out`` (default
``runs/<task>-<method>-s<seed>``): config.json, run.json, command.txt, eval.csv, summary.json,
learning_curve.png, checkpoint/, logs/scalars/<train|eval>/<name>.csv.
"""
from __future__ import annotations

import json
import sys
import time

import torch
from tqdm import tqdm

from torchrl_rlingua.plotting import plot_learning_curve
from torchrl_rlingua.train import ConfigError, resolve
from torchrl_rlingua.train import builders as B
from torchrl_rlingua.train.config import config_parser, overrides_from_namespace
from torchrl_rlingua.train.evaluator import INITIAL_EVAL_ROUND, TrainingEvaluator
from torchrl_rlingua.train.learner import TD3Learner
from torchrl_rlingua.train.run_dir import RunDir


def main(argv=None) -> dict:
    args = config_parser("train_rlingua.py", __doc__).parse_args(argv)
    resolved = resolve(overrides_from_namespace(args))  # defaults < paper (family) < best (task) < flags
    cfg = resolved.config
    if cfg.resume or cfg.stop_after:
        raise ConfigError("--resume and --stop-after are rlingua train's: this script runs start to end")
    run = RunDir(cfg.out or f"runs/{cfg.run_name}")
    run.write_metadata(resolved, ["python", "examples/train_rlingua.py", *(sys.argv[1:] if argv is None else argv)])
    torch.manual_seed(cfg.seed)
    torch.set_num_threads(cfg.threads)

    # Env and controller; the td3 method keeps the controller in the loop with p = 0.
    env = B.make_env(cfg, seed=cfg.seed)
    controller = B.make_controller(cfg, env)
    selector = B.make_selector(cfg)  # p = max(p_min, p_llm · λ_annl^t)

    # Deterministic actor with Gaussian exploration noise, twin critics.
    nets = B.make_networks(cfg, env)  # actor and critics on cfg.device, a CPU actor that acts

    # R_LLM and R_RL, sharing a goal store for hindsight relabelling on goal tasks.
    buffers = B.make_replay_buffers(cfg, env)
    collector = B.make_collector(cfg, nets.exploration_policy, controller, selector, buffers,
                                 B.make_collector_env_factory(cfg))

    # TD3 on R_RL + λ_IM · MSE(π(s), a_controller) on R_LLM.
    loss, target_update = B.make_loss(cfg, nets.actor, nets.critic, env)
    optim_actor, optim_critic = B.make_optimizers(cfg, loss)
    average = B.make_weight_average(cfg, loss)
    learner = TD3Learner(loss, optim_actor, optim_critic, target_update, batch_size=cfg.batch_size,
                         policy_delay=cfg.policy_delay, average=average, device=B.resolve_device(cfg),
                         compile=cfg.compile, sample_ahead=cfg.sample_ahead)

    logger = B.make_logger(cfg, run.logs)
    evaluator = TrainingEvaluator(B.make_env(cfg), nets.acting_actor, episodes=cfg.eval_episodes, seed=cfg.seed,
                                  average=average, logger=logger)
    evals = [evaluator(0, INITIAL_EVAL_ROUND, collector.p)]  # step 0, on a round of its own
    frames, started = 0, time.time()
    for batch in tqdm(collector, total=cfg.total_steps // cfg.frames_per_batch, disable=not cfg.progress):
        frames += batch.numel()
        if nets.normalizer is not None:
            nets.normalizer.update(batch)
        # The batch is already routed into the two buffers (an episode's steps once it ends).
        if frames >= cfg.learning_starts and len(buffers.rl_buffer) + len(buffers.llm_buffer) > 0:
            for name, value in learner.update(buffers.rl_buffer, buffers.llm_buffer, int(batch.numel() * cfg.utd)).items():
                logger.log_scalar(f"train/{name}", value, step=frames)
            B.sync_acting_weights(nets)
        logger.log_scalar("train/p_llm", collector.p, step=frames)
        if frames % cfg.eval_interval < batch.numel() or frames >= cfg.total_steps:
            evals.append(evaluator(frames, len(evals) - 1, collector.p))

    checkpoint = B.make_checkpoint(loss=loss, collector=collector, llm_buffer=buffers.llm_buffer,
                                   rl_buffer=buffers.rl_buffer, optim_actor=optim_actor, optim_critic=optim_critic,
                                   normalizer=nets.normalizer, actor_average=average)
    B.save_checkpoint(checkpoint, run.checkpoint)
    collector.shutdown()
    plot_learning_curve(run.write_eval_csv(evals), run.path / "learning_curve.png", title=f"{cfg.task} ({cfg.method})")
    summary = {"final_success": evals[-1]["success"], "frames": frames, "finished": True,
               "steps_per_second": frames / (time.time() - started), "out": str(run.path),
               "routed_llm": collector.router.routed_llm, "routed_rl": collector.router.routed_rl}
    if learner.compiled is not None:
        summary["compile_seconds"] = learner.compiled.compile_seconds  # within steps_per_second's time
    run.write_summary(summary)
    print(json.dumps(summary))
    return summary


if __name__ == "__main__":
    try:
        main()
    except ConfigError as err:
        sys.exit(f"train_rlingua.py: error: {err}")
