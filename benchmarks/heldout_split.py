"""Held-out success split by a condition on each episode's first observation: which episodes a run's
weight sets and its controller solve, on the same held-out episodes as ``rlingua eval``.

    python benchmarks/heldout_split.py benchmarks/results/PandaPush/push-arctan-heading-60k/rlingua-s0 \
        "target_position[0] < object_position[0]"

The condition is a Python expression over the task's named inputs (numpy arrays of the first step,
e.g. ``object_position``; ``np`` is numpy). Prints, for each weight set (live, target, average where
saved) and the controller, the success where the condition holds and where it does not.
"""
from __future__ import annotations

import argparse

import numpy as np
import torch


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("run", help="a run folder (rlingua train's --out)")
    p.add_argument("condition", help="a Python expression over the named inputs of an episode's first step")
    p.add_argument("--episodes", type=int, default=200)
    args = p.parse_args(argv)

    from torchrl_rlingua.evaluation import evaluate_policy
    from torchrl_rlingua.train.builders import make_controller
    from torchrl_rlingua.train.heldout import heldout_rounds
    from torchrl_rlingua.train.run_dir import load_run

    torch.set_num_threads(1)
    run = load_run(args.run)
    env = run.make_env()
    layout = env.observation_layout
    condition = compile(args.condition, "<condition>", "eval")
    rounds = heldout_rounds(run, args.episodes)

    def play(policy) -> list[tuple[bool, bool]]:
        rows = []

        def on_episode(trajectory, solved):
            first = {k: v[0] for k, v in layout.extract_float64(trajectory[:1]).items()}
            rows.append((bool(eval(condition, {"__builtins__": {}, "np": np}, first)), bool(solved)))

        for n, seed in rounds:
            evaluate_policy(env, policy, n, seed=seed, on_episode=on_episode)
        return rows

    actor, weights = run.load_actor(env)
    played = {}
    for name, params in weights.items():
        with params.to_module(actor):
            played[name] = play(actor)
    if run.config.uses_controller:
        played["controller"] = play(make_controller(run.config, env))
    env.close()

    print(f"{args.run}: held-out success over {args.episodes} episodes, split by {args.condition!r}")
    for name, rows in played.items():
        parts = []
        for holds in (True, False):
            solved = [s for c, s in rows if c == holds]
            rate = f"{np.mean(solved):.3f}" if solved else "-"
            parts.append(f"{'holds' if holds else 'does not'}: {rate} of {len(solved)}")
        print(f"  {name:10s} {np.mean([s for _, s in rows]):.3f}   {'; '.join(parts)}")


if __name__ == "__main__":
    main()
