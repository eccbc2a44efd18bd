"""Diagnostic: which action dimensions does a run's actor get wrong?

    python benchmarks/action_swap.py --run benchmarks/results/PandaStack/stack-100k-label5/rlingua-s0

Loads the run's final checkpoint and evaluates, on the same ``--rounds`` × ``--episodes`` seeded
episodes (eval rounds 1000, 1001, ... of the run's seed, which no training-time eval uses), the
live actor with some action dimensions replaced at every step by the controller's command:

* ``policy``: the actor alone (what training-time evals measure);
* ``controller <group>``: the controller commands ``<group>``'s dimensions, the actor the rest;
* ``controller``: the controller alone.

If handing one group to the controller restores its success, the actor's error is in that group;
if neither group alone does, the errors are spread (or compound between the groups). Groups default
to the gripper displacement (``xyz``, dimensions 0–2) and, for 4-D actions, the ``fingers``
(dimension 3).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import torch
from tensordict.nn import TensorDictModuleBase

from torchrl_rlingua.controllers import ControllerModule
from torchrl_rlingua.controllers import load_task_controller
from torchrl_rlingua.evaluation import eval_round_seed, evaluate_policy
from torchrl_rlingua.train import load_run
from torchrl_rlingua.train.heldout import FIRST_HELDOUT_ROUND


class ActionSwap(TensorDictModuleBase):
    """``actor``'s action with the dimensions ``dims`` taken from ``controller``'s action.

    Both modules read the same tensordict; the controller writes to ``"controller_action"`` so the
    actor's ``"action"`` survives until the swap. ``action`` ``[A]`` (or ``[*B, A]``).
    """

    def __init__(self, actor, controller: ControllerModule, dims: list[int]):
        super().__init__()
        self.actor, self.controller, self.dims = actor, controller, list(dims)
        self.in_keys = sorted(set(actor.in_keys) | set(controller.in_keys), key=str)
        self.out_keys = ["action"]

    def forward(self, td):
        if not self.dims:
            return self.actor(td)
        self.controller(td)
        self.actor(td)
        action = td["action"].clone()
        action[..., self.dims] = td["controller_action"][..., self.dims].to(action.dtype)
        td["action"] = action
        return td


def default_groups(action_dim: int) -> dict[str, list[int]]:
    groups = {"xyz": [0, 1, 2]}
    if action_dim == 4:
        groups["fingers"] = [3]
    return groups


def parse_groups(specs: list[str] | None, action_dim: int) -> dict[str, list[int]]:
    """``["xyz=0,1,2", "fingers=3"]`` → ``{"xyz": [0, 1, 2], "fingers": [3]}``, checked against ``action_dim``."""
    if not specs:
        return default_groups(action_dim)
    groups = {}
    for spec in specs:
        name, sep, dims = spec.partition("=")
        try:
            indices = [int(d) for d in dims.split(",")]
        except ValueError:
            indices = []
        if not sep or not name or not indices or any(not 0 <= d < action_dim for d in indices):
            raise SystemExit(f"--groups {spec!r}: expected NAME=D[,D...] with dimensions in 0..{action_dim - 1}")
        groups[name] = indices
    return groups


def swap_success(run: Path, groups: dict[str, list[int]] | None, rounds: int, episodes: int) -> dict[str, float]:
    """Success of the actor, of each swap, and of the controller alone on the same episodes."""
    record = load_run(run)
    config = record.config
    env = record.make_env()
    actor, weights = record.load_actor(env)
    action_dim = env.action_spec.shape[-1]
    groups = groups or default_groups(action_dim)
    controller = ControllerModule(load_task_controller(config.task, config.controller, sha256=config.controller_sha256,
                                                       variant=config.controller_variant),
                                  env.observation_layout, env.action_layout, out_key="controller_action")
    policies = {"policy": ActionSwap(actor, controller, [])}
    policies.update({f"controller {name}": ActionSwap(actor, controller, dims) for name, dims in groups.items()})
    policies["controller"] = ActionSwap(actor, controller, list(range(action_dim)))
    seeds = [eval_round_seed(config.seed, FIRST_HELDOUT_ROUND + k) for k in range(rounds)]
    with weights["live"].to_module(actor):  # the live actor
        return {name: sum(evaluate_policy(env, policy, episodes, seed=s).success_rate for s in seeds) / rounds
                for name, policy in policies.items()}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--run", required=True, help="a run folder (rlingua train's --out) with a checkpoint")
    p.add_argument("--groups", nargs="+", default=None, metavar="NAME=D,D",
                   help="action-dimension groups to hand to the controller one at a time (default: xyz=0,1,2 "
                        "and, for 4-D actions, fingers=3)")
    p.add_argument("--rounds", type=int, default=2)
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--threads", type=int, default=1)
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    run = Path(args.run)
    groups = parse_groups(args.groups, load_run(run).make_env().action_spec.shape[-1])
    rates = swap_success(run, groups, args.rounds, args.episodes)
    print(f"{run} ({args.rounds} x {args.episodes} episodes): "
          + ", ".join(f"{name} {rate:.3f}" for name, rate in rates.items()))


if __name__ == "__main__":
    main()
