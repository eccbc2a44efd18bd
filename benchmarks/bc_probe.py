"""Diagnostic: how good is pure behaviour cloning of a run's controller transitions (R_LLM)?

    python benchmarks/bc_probe.py --run benchmarks/results/PandaPush/push-40k-im5/rlingua-s0

Loads ``<run>/checkpoint``'s R_LLM buffer, trains a fresh actor of the same shape on
``mean ‖π(s) − a_ctrl‖²`` alone (no critic), and prints the fit (MSE over the whole buffer) and
the eval success every ``--eval-every`` updates. It tells whether the imitation term by itself
could carry the policy to the controller's success on that data: R_LLM holds the controller's
actions on the states of *mixed* episodes (the controller acts on a fraction p of the steps), not
whole demonstrations. ``--with-labels`` (runs trained with ``--lambda-label``) adds R_RL's policy
steps with the controller's label as target: the DAgger-style data set, cloned with no critic.

``--task T --demos N`` clones N whole episodes of the task's controller acting alone instead (no
run needed): whether the controller can be cloned at all when the data cover every phase of it.
``--dagger-rounds K`` then adds, K times, the clone's own states labelled by the controller (DAgger,
Ross et al. 2011), training ``--updates`` more after each.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from torchrl_rlingua.controllers import ControllerModule
from torchrl_rlingua.controllers import load_task_controller
from torchrl_rlingua.envs import make_task_env
from torchrl_rlingua.evaluation import eval_round_seed, evaluate_policy
from torchrl_rlingua.models import SB3_TD3_HIDDEN, InputNormalizer, make_td3_actor_critic, observation_keys
from torchrl_rlingua.objectives.imitation import action_mse
from torchrl_rlingua.results.diagnostics import finger_report, load_buffer

DEMO_SEED = 123_456_789  # the demonstrations' episodes, apart from eval_round_seed's rounds


def cloning_data(run: Path, keys: list, with_labels: bool):
    """Observations and target actions: R_LLM's, plus R_RL's labelled steps with ``with_labels``."""
    llm = load_buffer(run, "llm_buffer")[:]
    obs, target = [llm.select(*keys)], [llm["action"]]
    if with_labels:
        rl = load_buffer(run, "rl_buffer")[:]
        if "controller_action" not in rl.keys():
            raise KeyError(f"{run}'s R_RL has no controller labels: was it trained with --lambda-label?")
        ok = rl["controller_ok"].reshape(-1)
        obs.append(rl[ok].select(*keys))
        target.append(rl["controller_action"][ok])
    return torch.cat(obs), torch.cat(target)


def controller_actions(env, task: str, path: str, obs) -> torch.Tensor:
    """``[N, A]`` actions of the controller file at ``path`` on the states ``obs`` (``[N]``)."""
    controller = ControllerModule(load_task_controller(task, path), env.observation_layout, env.action_layout)
    with torch.no_grad():
        return torch.cat([controller(chunk.clone())["action"] for chunk in obs.split(4096)])


def controller_demos(env, task: str, episodes: int, keys: list):
    """Observations ``[N]`` and actions ``[N, A]`` of ``episodes`` whole episodes of the task's
    controller acting alone; seeded apart from every eval round."""
    controller = ControllerModule(load_task_controller(task), env.observation_layout, env.action_layout)
    steps = rollout_steps(env, controller, episodes, seed=DEMO_SEED)
    return steps.select(*keys), steps["action"]


def rollout_steps(env, policy, episodes: int, seed: int):
    """The steps ``[N]`` of ``episodes`` deterministic episodes of ``policy``, from ``env.set_seed(seed)``."""
    env.set_seed(seed)
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        return torch.cat([env.rollout(10_000, policy, break_when_any_done=True) for _ in range(episodes)])


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--run", default=None, help="a run folder (rlingua train's --out) with a checkpoint")
    p.add_argument("--task", default=None, help="with --demos and no --run: the task whose controller to clone")
    p.add_argument("--demos", type=int, default=0, metavar="N",
                   help="clone N whole episodes of the controller acting alone instead of the run's buffers")
    p.add_argument("--updates", type=int, default=4000)
    p.add_argument("--eval-every", type=int, default=1000)
    p.add_argument("--eval-episodes", type=int, default=50)
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--with-labels", action="store_true", help="also clone R_RL's controller labels")
    p.add_argument("--hidden", type=int, nargs="+", default=None, help="the clone's hidden sizes (default: the run's actor's)")
    p.add_argument("--relabel-with", default=None, metavar="CONTROLLER_PY",
                   help="replace every target by this controller's action on the stored state (it must be "
                        "stateless): how well would the clone fit another controller's labels on the same states")
    p.add_argument("--obs-norm", action="store_true", help="z-score the clone's inputs (statistics of the data set)")
    p.add_argument("--dagger-rounds", type=int, default=0, metavar="K",
                   help="then K DAgger rounds: roll out the clone, label its states with the controller, add "
                        "them and train --updates more")
    p.add_argument("--dagger-episodes", type=int, default=100, help="episodes of the clone per DAgger round")
    p.add_argument("--dim-weights", type=float, nargs="+", default=None,
                   help="weight of each action dimension in the cloning loss (default: all 1)")
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)

    if args.run is None and not (args.task and args.demos):
        p.error("give --run, or --task with --demos")
    run = Path(args.run) if args.run else None
    config = json.loads((run / "config.json").read_text()) if run else {"task": args.task}
    task = config["task"]
    env = make_task_env(task)
    keys = observation_keys(env)
    if args.demos:
        obs, target = controller_demos(env, task, args.demos, keys)
    else:
        obs, target = cloning_data(run, keys, args.with_labels)
    if args.relabel_with:
        target = controller_actions(env, task, args.relabel_with, obs)
    normalizer = None
    if args.obs_norm:
        normalizer = InputNormalizer(keys)
        normalizer.update(obs)
    hidden = args.hidden or config.get("actor_hidden") or config.get("hidden", SB3_TD3_HIDDEN)
    actor, _ = make_td3_actor_critic(env, hidden, normalizer=normalizer)
    optim = torch.optim.Adam(actor.parameters(), lr=1e-3)
    dim_weights = None if args.dim_weights is None else torch.tensor(args.dim_weights)
    if dim_weights is not None and dim_weights.shape != target.shape[-1:]:
        raise ValueError(f"--dim-weights needs {target.shape[-1]} values (one per action dimension), "
                         f"got {len(dim_weights)}")
    source = f"{args.demos} controller episodes" if args.demos else run
    print(f"{task}: {len(obs)} controller actions to clone from {source}")
    fit(actor, optim, env, obs, target, args, dim_weights, first_update=0)
    for k in range(args.dagger_rounds):
        new_obs = rollout_steps(env, actor, args.dagger_episodes, seed=DEMO_SEED + 1 + k).select(*keys)
        obs, target = torch.cat([obs, new_obs]), torch.cat([target, controller_actions(env, task, None, new_obs)])
        print(f"DAgger round {k + 1}: {len(new_obs)} states of the clone labelled by the controller, {len(obs)} in all")
        fit(actor, optim, env, obs, target, args, dim_weights, first_update=(k + 1) * args.updates)


def fit(actor, optim, env, obs, target, args, dim_weights, first_update: int) -> None:
    """``args.updates`` cloning updates on ``(obs, target)``, printing the fit and the eval success
    every ``args.eval_every`` updates (counted from ``first_update``, so every eval has its own round)."""
    for update in range(first_update, first_update + args.updates + 1):
        if update % args.eval_every == 0 and (update > first_update or first_update == 0):
            with torch.no_grad():
                pred = actor(obs.clone())["action"]
            seed = eval_round_seed(0, update // args.eval_every)
            success = evaluate_policy(env, actor, args.eval_episodes, seed=seed).success_rate
            print(f"updates {update:6d}  fit mse {action_mse(pred, target):.4f}  eval success {success:.2f}; "
                  + "; ".join(finger_report(pred, target)), flush=True)
        if update == first_update + args.updates:
            break
        idx = torch.randint(len(obs), (args.batch_size,))
        loss = action_mse(actor(obs[idx].clone())["action"], target[idx], dim_weights=dim_weights)
        optim.zero_grad()
        loss.backward()
        optim.step()


if __name__ == "__main__":
    main()
