"""Where a controller is competent: fit C(s) as ``--schedule competence`` does, then compare it with the
controller's success on fresh episodes, split by a condition on each episode's first observation.

    python benchmarks/competence_split.py PandaPush --variant arctan-heading \
        "target_position[0] < object_position[0]"

The condition is a Python expression over the task's named inputs (numpy arrays of the first step;
``np`` is numpy). Prints the fit's figures (``progress.json``'s ``competence`` of a run), then, for
the episodes where the condition holds and where it does not: how many, the mean C at their first
step and how many the controller solved. A C that tracks the success on both sides is one the
schedule can use.
"""
from __future__ import annotations

import argparse
import json

import numpy as np
import torch


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("task")
    p.add_argument("condition", help="a Python expression over the named inputs of an episode's first step")
    p.add_argument("--variant", default=None, help="the controller variant (default: the polished controller)")
    p.add_argument("--fit-episodes", type=int, default=200, help="episodes C is fitted on (as --competence-episodes)")
    p.add_argument("--episodes", type=int, default=100, help="fresh episodes the split is measured on")
    p.add_argument("--seed", type=int, default=0, help="the run seed whose fit is reproduced")
    args = p.parse_args(argv)

    from torchrl_rlingua.evaluation import eval_round_seed, evaluate_policy
    from torchrl_rlingua.train import builders as B
    from torchrl_rlingua.train import resolve
    from torchrl_rlingua.train.config import config_parser, overrides_from_namespace
    from torchrl_rlingua.train.evaluator import COMPETENCE_ROUND

    torch.set_num_threads(1)
    flags = ["--task", args.task, "--schedule", "competence", "--competence-episodes", str(args.fit_episodes),
             "--seed", str(args.seed), *(["--controller-variant", args.variant] if args.variant else [])]
    cfg = resolve(overrides_from_namespace(config_parser().parse_args(flags))).config
    env = B.make_env(cfg)
    competence = B.make_competence(cfg, env)
    fit = B.fit_controller_competence(cfg, competence, B.make_controller(cfg, env), env,
                                      eval_round_seed(cfg.seed, COMPETENCE_ROUND))
    print(json.dumps(fit))

    layout = env.observation_layout
    condition = compile(args.condition, "<condition>", "eval")
    rows = []

    def on_episode(trajectory, solved):
        first = trajectory[:1]
        named = {k: v[0] for k, v in layout.extract_float64(first).items()}
        holds = bool(eval(condition, {"__builtins__": {}, "np": np}, named))
        rows.append((holds, float(competence(first.clone())["controller_competence"]), bool(solved)))

    evaluate_policy(env, B.make_controller(cfg, env), args.episodes, seed=eval_round_seed(cfg.seed + 1, COMPETENCE_ROUND),
                    on_episode=on_episode)
    env.close()
    print(f"{args.task} ({args.variant or 'polished'}): {args.episodes} fresh episodes split by {args.condition!r}")
    for holds in (True, False):
        side = [(c, s) for h, c, s in rows if h == holds]
        if side:
            print(f"  {'holds' if holds else 'does not':9s} {len(side):4d} episodes: mean C at the first step "
                  f"{np.mean([c for c, _ in side]):.3f}, the controller solved {np.mean([s for _, s in side]):.3f}")
        else:
            print(f"  {'holds' if holds else 'does not':9s}    0 episodes")


if __name__ == "__main__":
    main()
