"""Diagnostic: does a run's averaged actor do better than its live one, on the same episodes?

    python benchmarks/target_actor_eval.py --runs benchmarks/results_slide/PandaSlide/rlingua-label5-s{0,1,2}

Loads each run's final checkpoint and evaluates, on the same ``--rounds`` × ``--episodes`` seeded
episodes (eval rounds 1000, 1001, ... of the run's seed, which no training-time eval uses), the live
actor, TD3's target actor (a Polyak average of the live weights, τ = ``--tau`` of the run, 0.005) and,
for runs trained with ``--eval-average``, that slower average. When eval success swings from one
eval to the next on a plateau, the averages tell weight noise from a policy that got worse.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from label_error import load_run  # sibling script
from torchrl_rlingua.envs import make_task_env
from torchrl_rlingua.evaluation import eval_round_seed, evaluate_policy

FIRST_ROUND = 1000  # far past any run's own eval rounds


def actor_weights(run: Path, env):
    """The run's actor and its weight sets: ``{"live", "target"[, "average"]: TensorDict}``."""
    actor, components = load_run(run, env)
    loss = components["loss"]
    weights = {"live": loss.actor_network_params.data, "target": loss.target_actor_network_params.data}
    if "actor_average" in components:
        weights["average"] = components["actor_average"].average.data
    return actor, weights


def compare(run: Path, rounds: int, episodes: int) -> dict:
    config = json.loads((run / "config.json").read_text())
    env = make_task_env(config["task"])
    actor, weights = actor_weights(run, env)
    seeds = [eval_round_seed(config["seed"], FIRST_ROUND + k) for k in range(rounds)]
    result = {}
    for name, params in weights.items():
        with params.to_module(actor):
            rates = [evaluate_policy(env, actor, episodes, seed=s).success_rate for s in seeds]
        result[name] = sum(rates) / len(rates)
    return result


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", nargs="+", required=True, help="train_rlingua.py output folders with a checkpoint")
    p.add_argument("--rounds", type=int, default=4)
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--threads", type=int, default=1)
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    for run in map(Path, args.runs):
        step = json.loads((run / "progress.json").read_text())["evals"][-1]["step"]
        rates = compare(run, args.rounds, args.episodes)
        shown = ", ".join(f"{name} {rate:.3f}" for name, rate in rates.items())
        print(f"{run} at {step} steps, {args.rounds * args.episodes} episodes: {shown}", flush=True)


if __name__ == "__main__":
    main()
