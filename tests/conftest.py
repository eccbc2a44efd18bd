import importlib.util
import os
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

os.environ.setdefault("PYBULLET_EGL", "0")

ROOT = Path(__file__).resolve().parents[1]


def load_repo_script(relative_path: str):
    """Import a script of the repository (``examples/...``, ``benchmarks/...``) as a module."""
    path = ROOT / relative_path
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses (and pickling) look their module up by name
    spec.loader.exec_module(module)
    return module


def reach_controller(gripper_position, target_position):
    return target_position - gripper_position


@pytest.fixture
def reach_env():
    from torchrl_rlingua.envs import make_panda_env

    env = make_panda_env("PandaReach", seed=0)
    yield env
    env.close()


def make_small_policy(env, hidden=(32, 32), sigma=0.1):
    from torchrl_rlingua.models import make_exploration_policy, make_td3_actor_critic

    actor, critic = make_td3_actor_critic(env, hidden=hidden)
    return actor, critic, make_exploration_policy(actor, env.action_spec, sigma=sigma)


def transitions(n, *, relabel=False, labels=False, solved=False, seed=0):
    """``n`` random PandaReach-shaped transitions (observation 6, goal 3, action 3), optionally with HER flags,
    episode outcomes and controller labels."""
    from tensordict import TensorDict

    g = torch.Generator().manual_seed(seed)
    td = TensorDict(
        observation=torch.randn(n, 6, generator=g), desired_goal=torch.randn(n, 3, generator=g),
        action=torch.rand(n, 3, generator=g) * 2 - 1,
        next=TensorDict(observation=torch.randn(n, 6, generator=g), desired_goal=torch.randn(n, 3, generator=g),
                        reward=-torch.rand(n, 1, generator=g), done=torch.rand(n, 1, generator=g) < 0.1,
                        terminated=torch.rand(n, 1, generator=g) < 0.1, batch_size=[n]),
        batch_size=[n])
    if relabel:
        td["her", "relabelled"] = torch.rand(n, 1, generator=g) < 0.5
    if solved:
        td["episode_success"] = torch.rand(n, 1, generator=g) < 0.6
    if labels:
        td["controller_action"] = torch.rand(n, 3, generator=g) * 2 - 1
        td["controller_ok"] = torch.rand(n, 1, generator=g) < 0.8
    return td


def make_loss(env, seed=0, **kwargs):
    """A TD3BCLoss over a small seeded actor and critics for ``env``."""
    from torchrl_rlingua.objectives import TD3BCLoss

    torch.manual_seed(seed)
    actor, critic, _ = make_small_policy(env)
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, deactivate_vmap=True, **kwargs)
    loss.make_value_estimator(gamma=0.98)
    return loss


def make_buffers(capacity=10_000, goal_store=None, her_ratio=0.8):
    from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

    from torchrl_rlingua.data import GoalRelabel
    from torchrl_rlingua.envs import goal_reached, sparse_goal_reward

    transform = None
    if goal_store is not None:
        transform = GoalRelabel(goal_store, sparse_goal_reward, goal_reached, her_ratio=her_ratio)
    return tuple(TensorDictReplayBuffer(storage=LazyTensorStorage(capacity), transform=transform) for _ in range(2))


@pytest.fixture(autouse=True)
def _seed():
    torch.manual_seed(0)
    np.random.seed(0)


def write_experiment(root: Path, name: str, **keys) -> Path:
    """``<root>/benchmarks/experiments/<name>.toml`` with these keys (TOML written by hand, tables last)."""
    import json

    defaults = dict(label=f"{name} label", description="synthetic", preset="paper", tasks=["PandaReach"],
                    methods=["rlingua", "td3", "controller"], seeds=[0, 1], budget=400, eval_interval=100,
                    eval_episodes=50)
    defaults.update(keys)

    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + "}"
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return json.dumps(v)

    tables = {k: defaults.pop(k) for k in ("overrides", "report") if k in defaults}
    lines = [f"{k} = {value(v)}" for k, v in defaults.items()]
    for table, entries in tables.items():
        lines += [f"[{table}]"] + [f"{k} = {value(v)}" for k, v in entries.items()]
    path = root / "benchmarks" / "experiments" / f"{name}.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path


def write_run(root: Path, task: str, experiment: str, run: str, successes, *, step: int = 100, budget=None,
              finished: bool = True, live=None, target=None, config: dict | None = None,
              controller_success: float | None = None) -> Path:
    """A run folder ``benchmarks/results/<task>/<experiment>/<run>`` with evals at step, 2·step, ...

    ``finished=False``: no summary.json, the evals in progress.json (a run stopped at its last
    checkpoint). ``live``: the live actor's evals of an --eval-average run (``success_online``);
    ``target``: TD3's target actor's (``success_target``).
    ``controller_success``: the trainer's own measurement of the controller at the start of the run.
    Controller runs (``controller-s<seed>``) get one eval at step 0.
    """
    import json

    from torchrl_rlingua.train import TrainConfig

    folder = root / "benchmarks" / "results" / task / experiment / run
    folder.mkdir(parents=True)
    if run.startswith("controller"):
        (folder / "eval.csv").write_text(f"step,success,return,wall_time,p\n0,{successes[0]},-1.0,0.0,1.0\n")
        (folder / "summary.json").write_text(json.dumps({"final_success": successes[0], "episodes": 50}))
        return folder
    seed = int(run.rsplit("-s", 1)[1])
    cfg = TrainConfig(task=task, seed=seed, total_steps=budget or step * len(successes),
                      method="td3" if run.startswith("td3") else "rlingua",
                      eval_average=0.001 if live is not None else None, **(config or {}))
    (folder / "config.json").write_text(json.dumps(cfg.to_dict()))
    evals = [{"step": (i + 1) * step, "success": s, "return": -1.0, "wall_time": 0.0, "p": 0.1,
              **({"success_online": live[i]} if live is not None else {}),
              **({"success_target": target[i]} if target is not None else {})} for i, s in enumerate(successes)]
    if finished:
        keys = list(evals[0])
        rows = [",".join(keys)] + [",".join(str(e[k]) for k in keys) for e in evals]
        (folder / "eval.csv").write_text("\n".join(rows) + "\n")
        (folder / "summary.json").write_text(json.dumps({"final_success": successes[-1], "finished": True,
                                                          "steps_per_second": 12.5,
                                                          "controller_success": controller_success}))
    progress = {"updates": 10, "evals": evals}
    if controller_success is not None:
        progress["controller_success"] = controller_success
    if not finished or controller_success is not None:
        (folder / "progress.json").write_text(json.dumps(progress))
    (folder / "command.txt").write_text(f"rlingua train --task {task} --out benchmarks/results/{task}/{experiment}/{run}\n")
    return folder
