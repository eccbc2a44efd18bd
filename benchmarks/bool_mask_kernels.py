"""Why `CompiledTD3Update` compiles with `RecomputeBoolMasks`: inductor's CPU code for boolean tensors.

    OMP_NUM_THREADS=1 python benchmarks/bool_mask_kernels.py [--rounds 5]

Times, in process-CPU time with one thread: (1) a [256, 400] ReLU, the mask ``x <= 0`` and a
``where`` on a stored mask, eager and compiled; (2) TD3's actor step (forward and backward of
Q(s, tanh(actor(s))) with the critic's weights detached, [400, 300] MLPs, batch 256) eager, compiled
as inductor partitions it, and compiled with :class:`~torchrl_rlingua.train.compiled.RecomputeBoolMasks`,
in alternating rounds (medians). Prints one JSON line.
"""
from __future__ import annotations

import argparse
import json
import statistics
import time

import torch
from torch import nn
from torch.func import functional_call

from torchrl_rlingua.train.compiled import RecomputeBoolMasks


def us_per_call(fn, *args, n: int = 500) -> float:
    for _ in range(10):
        fn(*args)
    started = time.process_time()
    for _ in range(n):
        fn(*args)
    return (time.process_time() - started) / n * 1e6


def mlp(inputs: int, outputs: int) -> nn.Module:
    return nn.Sequential(nn.Linear(inputs, 400), nn.ReLU(), nn.Linear(400, 300), nn.ReLU(), nn.Linear(300, outputs))


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rounds", type=int, default=5)
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    x, grad = torch.randn(256, 400), torch.randn(256, 400)
    mask = x <= 0
    kernels_us = {
        "relu_eager": us_per_call(torch.relu, x),
        "relu_compiled": us_per_call(torch.compile(lambda t: torch.relu(t)), x),
        "mask_eager": us_per_call(lambda t: t <= 0, x),
        "mask_compiled": us_per_call(torch.compile(lambda t: t <= 0), x),
        "float_mask_compiled": us_per_call(torch.compile(lambda t: (t > 0).float()), x),
        "where_on_stored_mask_eager": us_per_call(lambda m, g: torch.where(m, 0, g), mask, grad),
        "where_on_stored_mask_compiled": us_per_call(torch.compile(lambda m, g: torch.where(m, 0, g)), mask, grad),
    }

    torch.manual_seed(0)
    actor, critic = mlp(9, 3), mlp(12, 1)
    obs = torch.randn(256, 9)
    actor_params, critic_params = dict(actor.named_parameters()), dict(critic.named_parameters())

    def actor_loss(a_params, c_params, states):
        action = torch.tanh(functional_call(actor, a_params, (states,)))
        detached = {k: v.detach() for k, v in c_params.items()}
        return -functional_call(critic, detached, (torch.cat([states, action], -1),)).mean()

    steps = {"eager": actor_loss,
             "compiled": torch.compile(actor_loss, fullgraph=True),
             "compiled_recompute_bool_masks": torch.compile(
                 actor_loss, fullgraph=True, options={"custom_partitioner_fn": RecomputeBoolMasks()})}

    def step(fn):
        fn(actor_params, critic_params, obs).backward()

    saved = {}
    for name, fn in steps.items():
        for _ in range(5):
            step(fn)
        dtypes = set()
        with torch.autograd.graph.saved_tensors_hooks(lambda t: dtypes.add(str(t.dtype)) or t, lambda t: t):
            loss = fn(actor_params, critic_params, obs)
        loss.backward()
        saved[name] = sorted(dtypes)
    rounds = {name: [] for name in steps}
    for _ in range(args.rounds):
        for name, fn in steps.items():
            rounds[name].append(us_per_call(step, fn, n=100) / 1e3)
    print(json.dumps({"kernels_us_per_call": kernels_us,
                      "actor_step_ms": {k: statistics.median(v) for k, v in rounds.items()},
                      "actor_step_rounds_ms": rounds, "saved_for_backward_dtypes": saved,
                      "command": f"OMP_NUM_THREADS=1 python benchmarks/bool_mask_kernels.py --rounds {args.rounds}"}))


if __name__ == "__main__":
    main()
