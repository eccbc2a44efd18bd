"""How many floating-point operations one update of a preset costs, and the env steps/s that this
core's GEMM throughput allows at one update per env step.

    python benchmarks/update_flops.py                                   # push_button, best (512×3 actor)
    python benchmarks/update_flops.py --task open_drawer --preset paper  # the paper's [400, 300] actor
    python benchmarks/update_flops.py --json out.json

Builds the run exactly as ``rlingua train`` does (the package's builders and ``TD3Learner``), fills
both buffers with ``--collect`` mixed-collector steps, then:

* counts the FLOPs of ``--updates`` consecutive updates (a multiple of the policy delay, so actor
  steps are counted at their real rate) with ``torch.utils.flop_counter.FlopCounterMode``: matmuls
  and their backward passes, which is where the work is; elementwise ops are not counted. Beside
  it, :func:`td3_gflop_per_update`, the count that TD3 cannot go below with these layers: equal
  figures mean that the update does no redundant matmul;
* times the same updates (median of ``--rounds``), giving the GFLOP/s the update sustains;
* times plain ``torch.mm`` at the update's largest GEMM shape, this core's GEMM throughput with
  the same thread count, the practical ceiling for the update's GFLOP/s.

``ceiling steps/s`` = GEMM GFLOP/s ÷ GFLOP per env step (``utd`` updates per step), before
any env, collection, Python or optimiser time: a training loop at these settings cannot be faster.
Run it on an idle core; a loaded machine lowers both timings alike.
"""
from __future__ import annotations

import argparse
import json
import statistics
import time

import torch
from torch.utils.flop_counter import FlopCounterMode

from torchrl_rlingua.train import builders as B
from torchrl_rlingua.train import resolve
from torchrl_rlingua.train.learner import TD3Learner


def gemm_gflops(m: int, k: int, n: int, repeats: int = 200) -> float:
    """Sustained GFLOP/s of ``[m, k] @ [k, n]`` float32 on this process's threads."""
    a, b = torch.randn(m, k), torch.randn(k, n)
    for _ in range(20):
        torch.mm(a, b)
    started = time.perf_counter()
    for _ in range(repeats):
        torch.mm(a, b)
    return 2 * m * k * n * repeats / (time.perf_counter() - started) / 1e9


def linear_shapes(module: torch.nn.Module) -> list[tuple[int, int]]:
    return [(m.in_features, m.out_features) for m in module.modules() if isinstance(m, torch.nn.Linear)]


def td3_gflop_per_update(actor: torch.nn.Module, critic: torch.nn.Module, batch_size: int, policy_delay: int) -> float:
    """The matmul GFLOP that one TD3(+imitation) update cannot do without, from the layer shapes.

    Per row, with A and C the multiply-adds of one actor and one critic forward pass and A₁, C₁
    those of their first layers: the critic step is the target actor (A), both target critics (2C),
    both critics forward (2C) and backward (weights 2C, inputs 2(C − C₁): no gradient into the
    data); every ``policy_delay`` updates the actor step is the actor on the RL and the controller
    batch (2A) and backward (2A + 2(A − A₁)), and Q₁ forward and back to the action (2C). Controller
    labels on the RL rows reuse the actor's forward pass, so they add nothing."""
    a, c = linear_shapes(actor), linear_shapes(critic)
    big_a, big_c = sum(i * o for i, o in a), sum(i * o for i, o in c)
    first_a, first_c = a[0][0] * a[0][1], c[0][0] * c[0][1]
    critic_step = big_a + 8 * big_c - 2 * first_c
    actor_step = 6 * big_a - 2 * first_a + 2 * big_c
    return 2 * batch_size * (critic_step + actor_step / policy_delay) / 1e9


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="push_button")
    p.add_argument("--preset", default="best")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--collect", type=int, default=1000, help="mixed-collector steps that fill the buffers")
    p.add_argument("--updates", type=int, default=20, help="updates per count and per timing round")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--json", default=None, help="also write the figures to this file")
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)

    cfg = resolve({"task": args.task, "preset": args.preset, "total_steps": args.collect,
                   "learning_starts": args.collect + 1, "progress": False}).config
    if args.updates % cfg.policy_delay:
        p.error(f"--updates must be a multiple of the policy delay ({cfg.policy_delay})")
    torch.manual_seed(0)
    env = B.make_env(cfg, seed=0)
    controller = B.make_controller(cfg, env)
    nets = B.make_networks(cfg, env)
    buffers = B.make_replay_buffers(cfg, env)
    collector = B.make_collector(cfg, nets.exploration_policy, controller, B.make_selector(cfg), buffers,
                                 B.make_collector_env_factory(cfg))
    for _ in collector:
        pass
    collector.shutdown()
    loss, target_update = B.make_loss(cfg, nets.actor, nets.critic, env)
    optim_actor, optim_critic = B.make_optimizers(cfg, loss)
    learner = TD3Learner(loss, optim_actor, optim_critic, target_update, batch_size=cfg.batch_size,
                         policy_delay=cfg.policy_delay, average=B.make_weight_average(cfg, loss),
                         sample_ahead=cfg.sample_ahead)

    def updates() -> None:
        learner.update(buffers.rl_buffer, buffers.llm_buffer, args.updates)

    updates()  # warm-up: lazy buffers, optimiser state
    counter = FlopCounterMode(display=False)
    with counter:
        updates()
    gflop_per_update = counter.get_total_flops() / args.updates / 1e9
    minimum = td3_gflop_per_update(nets.actor, nets.critic, cfg.batch_size, cfg.policy_delay)
    rounds = []
    for _ in range(args.rounds):
        started = time.perf_counter()
        updates()
        rounds.append((time.perf_counter() - started) / args.updates * 1e3)
    ms_per_update = statistics.median(rounds)
    widest = max([*(cfg.actor_hidden or []), *cfg.hidden])
    gemm = gemm_gflops(cfg.batch_size, widest, widest)
    gflop_per_step = gflop_per_update * cfg.utd
    result = {
        "task": args.task, "preset": args.preset, "threads": args.threads, "batch_size": cfg.batch_size,
        "actor_hidden": list(cfg.actor_hidden or cfg.hidden), "critic_hidden": list(cfg.hidden),
        "utd": cfg.utd, "policy_delay": cfg.policy_delay,
        "gflop_per_update": round(gflop_per_update, 4), "td3_minimum_gflop_per_update": round(minimum, 4), "ms_per_update": round(ms_per_update, 2),
        "update_gflops": round(gflop_per_update / ms_per_update * 1e3, 1),
        "gemm_shape": [cfg.batch_size, widest, widest], "gemm_gflops": round(gemm, 1),
        "ceiling_steps_per_s": round(gemm / gflop_per_step, 1),
        "updates_only_steps_per_s": round(1e3 / (ms_per_update * cfg.utd), 1),
        "flops_by_op": {str(op): n for op, n in counter.get_flop_counts()["Global"].items()},
    }
    print(f"{args.task}, preset {args.preset}: actor {result['actor_hidden']}, critics {result['critic_hidden']}, "
          f"batch {cfg.batch_size}, utd {cfg.utd}, {args.threads} thread(s)")
    print(f"  {gflop_per_update:.3f} GFLOP per update (TD3's minimum for these layers: {minimum:.3f}), "
          f"{ms_per_update:.2f} ms per update "
          f"({result['update_gflops']} GFLOP/s; updates alone allow {result['updates_only_steps_per_s']} steps/s)")
    print(f"  torch.mm {result['gemm_shape']}: {result['gemm_gflops']} GFLOP/s -> ceiling "
          f"{result['ceiling_steps_per_s']} env steps/s before env, collection and Python")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)
    return result


if __name__ == "__main__":
    main()
