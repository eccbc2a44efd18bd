"""How often a task counts as solved when the robot does nothing: the floor under every curve.

    python benchmarks/free_success.py --tasks PandaPush PandaStack --blocks 20

panda-gym's goal tasks can start solved or be solved by gravity alone: PandaStack checks the 6-D
distance of both cubes to their targets against 0.1 m, so a start with the cubes near their
targets counts as a success. This evaluates the zero action (no motion, fingers unchanged) on
exactly the episodes a training run's evals see (``eval_round_seed(--seed, k)`` for the first
``--blocks`` eval rounds of ``--episodes`` each), and writes ``<results>/free_success.md``: per task the mean success
and the range over blocks. Read a learnt policy's eval success against this floor.
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import torch
from tensordict.nn import TensorDictModule

from torchrl_rlingua.envs import make_task_env
from torchrl_rlingua.evaluation import eval_round_seed, evaluate_policy

ROOT = Path(__file__).resolve().parents[1]


def zero_action_policy(env) -> TensorDictModule:
    """``[*B, A]`` zeros for any observation: the do-nothing policy."""
    dim = env.action_spec.shape[-1]
    return TensorDictModule(lambda obs: torch.zeros(*obs.shape[:-1], dim), in_keys=["observation"],
                            out_keys=["action"])


def free_success(task: str, seed: int, blocks: int, episodes: int) -> list[float]:
    """Zero-action success of each of a run's first ``blocks`` eval rounds."""
    env = make_task_env(task)
    policy = zero_action_policy(env)
    return [evaluate_policy(env, policy, episodes, seed=eval_round_seed(seed, k)).success_rate for k in range(blocks)]


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--tasks", nargs="+", default=["PandaReach", "PandaPush", "PandaPickAndPlace", "PandaSlide",
                                                  "PandaStack"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--blocks", type=int, default=20, help="eval blocks (a 20-eval run sees 20)")
    p.add_argument("--episodes", type=int, default=50, help="episodes per block")
    p.add_argument("--results", default=str(ROOT / "benchmarks" / "results"), help="writes <results>/free_success.md")
    args = p.parse_args(argv)
    lines = [f"Zero-action success, seed {args.seed}: {args.blocks} blocks of {args.episodes} eval episodes",
             "", "| task | mean | min–max over blocks |", "|---|---|---|"]
    for task in args.tasks:
        rates = free_success(task, args.seed, args.blocks, args.episodes)
        lines.append(f"| {task} | {statistics.mean(rates):.3f} | {min(rates):.2f}–{max(rates):.2f} |")
        print(lines[-1], flush=True)
    out = Path(args.results)
    out.mkdir(parents=True, exist_ok=True)
    command = "python benchmarks/free_success.py " + " ".join(argv if argv is not None else sys.argv[1:])
    (out / "free_success.md").write_text("\n".join(lines) + f"\n\nCommand: `{command.strip()}`\n")


if __name__ == "__main__":
    main()
