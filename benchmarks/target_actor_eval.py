"""Superseded by ``rlingua eval RUN --episodes 200`` (which also writes the run's ``heldout.json``).

    python benchmarks/target_actor_eval.py --runs benchmarks/results/PandaSlide/slide-200k-label5-avg/rlingua-s{0,1}

Kept so the commands that measured the README's held-out figures still run: for each run's final
checkpoint, the live actor, TD3's target actor and (``--eval-average`` runs) the averaged actor on the
same ``--rounds`` × ``--episodes`` episodes, eval rounds 1000, 1001, ... of the run's seed (the
episodes ``rlingua eval`` plays, 50 per round), through the package's ``Run.load_actor``.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import torch

from torchrl_rlingua.evaluation import eval_round_seed, evaluate_policy
from torchrl_rlingua.train import load_run
from torchrl_rlingua.train.heldout import FIRST_HELDOUT_ROUND


def compare(run: Path, rounds: int, episodes: int) -> dict:
    """``{weights: mean success}`` over ``rounds`` × ``episodes`` held-out episodes."""
    record = load_run(run)
    env = record.make_env()
    actor, weights = record.load_actor(env)
    seeds = [eval_round_seed(record.config.seed, FIRST_HELDOUT_ROUND + k) for k in range(rounds)]
    result = {}
    for name, params in weights.items():
        with params.to_module(actor):
            rates = [evaluate_policy(env, actor, episodes, seed=s).success_rate for s in seeds]
        result[name] = sum(rates) / len(rates)
    env.close()
    return result


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", nargs="+", required=True, help="rlingua train output folders with a checkpoint")
    p.add_argument("--rounds", type=int, default=4)
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--threads", type=int, default=1)
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    for run in map(Path, args.runs):
        step = load_run(run).evals[-1]["step"]
        rates = compare(run, args.rounds, args.episodes)
        shown = ", ".join(f"{name} {rate:.3f}" for name, rate in rates.items())
        print(f"{run} at {step} steps, {args.rounds * args.episodes} episodes: {shown}", flush=True)


if __name__ == "__main__":
    main()
