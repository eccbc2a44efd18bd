"""Collection throughput of the mixed collector: in this process vs TorchRL's Ray backend with N workers.

    OMP_NUM_THREADS=1 python benchmarks/ray_collection_speed.py --workers 1 2 4 --frames 4000

PandaPush, p = 0.25, routing into two HER buffers, the policy acting (a 400-300 actor); env steps per
second of the collection loop after a warm-up batch (worker start-up left out). Prints one JSON line.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import time

os.environ.setdefault("RAY_worker_niceness", "0")


def rate(backend: dict, frames: int, fpb: int) -> float:
    import functools

    import torch
    from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

    from torchrl_rlingua.collectors import DecayingBernoulliSelector, LLMMixedCollector
    from torchrl_rlingua.controllers import ControllerModule, load_task_controller
    from torchrl_rlingua.data import GoalRelabel, GoalStore
    from torchrl_rlingua.envs import make_task_env
    from torchrl_rlingua.models import make_td3_actor_critic
    from torchrl_rlingua.tasks import goal_reached, sparse_goal_reward

    torch.set_num_threads(1)
    make_env = functools.partial(make_task_env, "PandaPush", seed=0)
    env = make_env()
    controller = ControllerModule(load_task_controller("PandaPush"), env.observation_layout, env.action_layout)
    policy, _ = make_td3_actor_critic(env)
    store = GoalStore(4 * frames, 3)
    relabel = GoalRelabel(store, sparse_goal_reward, goal_reached, her_ratio=0.8)
    llm, rl = (TensorDictReplayBuffer(storage=LazyTensorStorage(2 * frames), transform=relabel) for _ in range(2))
    collector = LLMMixedCollector(make_env, policy, controller, DecayingBernoulliSelector(0.25, 1.0),
                                  frames_per_batch=fpb, total_frames=frames + fpb, llm_buffer=llm, rl_buffer=rl,
                                  goal_store=store, **backend)
    it = iter(collector)
    next(it)  # warm-up: workers started, weights synced
    started, n = time.perf_counter(), 0
    for batch in it:
        n += batch.numel()
    elapsed = time.perf_counter() - started
    collector.shutdown()
    return n / elapsed


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2, 4])
    p.add_argument("--frames", type=int, default=4000)
    p.add_argument("--frames-per-batch", type=int, default=200)
    args = p.parse_args()
    out = {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(),
           "load_before": os.getloadavg()[0], "frames": args.frames}
    out["in_process"] = rate({}, args.frames, args.frames_per_batch)
    import ray

    ray.init(num_cpus=max(args.workers), include_dashboard=False, log_to_driver=False)
    for n in args.workers:
        out[f"ray_{n}"] = rate({"backend": "ray", "num_collectors": n, "sync": True}, args.frames, args.frames_per_batch)
    ray.shutdown()
    out["load_after"] = os.getloadavg()[0]
    print(json.dumps(out))


if __name__ == "__main__":
    main()
