"""Reusing the mixed collector with stock TorchRL pieces.

    python examples/compose_with_torchrl.py trainer   # LLMMixedCollector + TD3BCLoss under torchrl.trainers.Trainer
    python examples/compose_with_torchrl.py ddpg      # LLMMixedCollector + DDPGLoss + ImitationLoss, plain loop

Both train PandaReach for a few thousand steps and print the deterministic eval success.
"""
from __future__ import annotations

import torch
from tensordict.nn import TensorDictModule
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.objectives import DDPGLoss, SoftUpdate
from torchrl.trainers import Trainer, TargetNetUpdaterHook
from torchrl.trainers.algorithms.td3 import TD3OptimizationStepper

from torchrl_rlingua.collectors import DecayingBernoulliSelector, LLMMixedCollector
from torchrl_rlingua.controllers import ControllerModule
from torchrl_rlingua.data import GoalRelabel, GoalStore
from torchrl_rlingua.controllers import load_task_controller
from torchrl_rlingua.envs import make_panda_env
from torchrl_rlingua.evaluation import evaluate_policy
from torchrl_rlingua.models import make_exploration_policy, make_td3_actor_critic
from torchrl_rlingua.objectives import ImitationLoss, TD3BCLoss, sample_mixed_batch

TASK = "PandaReach"


def make_collector(policy, frames: int, frames_per_batch: int = 50):
    """Env, controller, two HER buffers and the mixed collector (the parts every variant shares)."""
    env = make_panda_env(TASK, seed=0)
    controller = ControllerModule(load_task_controller(TASK), env.observation_layout, env.action_layout)
    store = GoalStore(2 * frames, 3)
    relabel = GoalRelabel(store, env.goal_reward_fn, env.goal_success_fn)
    llm_buffer, rl_buffer = (TensorDictReplayBuffer(storage=LazyTensorStorage(frames), transform=relabel)
                             for _ in range(2))
    collector = LLMMixedCollector(lambda: make_panda_env(TASK, seed=0), policy, controller,
                                  DecayingBernoulliSelector(0.25, 0.99995), frames_per_batch=frames_per_batch,
                                  total_frames=frames, llm_buffer=llm_buffer, rl_buffer=rl_buffer, goal_store=store)
    return env, collector


def train_with_stock_trainer(frames: int = 2000, batch_size: int = 128, hidden=(256, 256)) -> float:
    """TD3BCLoss driven by ``torchrl.trainers.Trainer`` with TorchRL's own TD3 optimisation stepper."""
    torch.manual_seed(0)
    env = make_panda_env(TASK, seed=0)
    actor, critic = make_td3_actor_critic(env, hidden=hidden)
    env, collector = make_collector(make_exploration_policy(actor, env.action_spec), frames)
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, lambda_im=1.0)
    loss.make_value_estimator(gamma=0.975)
    updater = SoftUpdate(loss, tau=0.005)
    stepper = TD3OptimizationStepper(
        torch.optim.Adam(loss.actor_network_params.values(True, True), lr=1e-3),
        torch.optim.Adam(loss.qvalue_network_params.values(True, True), lr=1e-3),
        policy_update_delay=2,
    )
    trainer = Trainer(collector=collector, total_frames=frames, frame_skip=1, optim_steps_per_batch=50,
                      loss_module=loss, optimization_stepper=stepper, progress_bar=False,
                      save_trainer_interval=10**9, log_interval=10**9)
    # The collector already stored the data: the trainer only needs a sampler for the two buffers.
    trainer.register_op("process_optim_batch",
                        lambda _batch: sample_mixed_batch(collector.rl_buffer, collector.llm_buffer, batch_size))
    TargetNetUpdaterHook(updater).register(trainer, "target_net_updater")
    trainer.train()
    return evaluate_policy(env, actor, episodes=20, seed=123).success_rate


def train_ddpg_with_imitation(frames: int = 2000, batch_size: int = 128, hidden=(256, 256)) -> float:
    """Same collector, a different loss: stock ``DDPGLoss`` plus the imitation term."""
    torch.manual_seed(0)
    env = make_panda_env(TASK, seed=0)
    actor, critic = make_td3_actor_critic(env, hidden=hidden)
    value = TensorDictModule(critic.module, in_keys=critic.in_keys, out_keys=["state_action_value"])
    env, collector = make_collector(make_exploration_policy(actor, env.action_spec), frames)
    ddpg = DDPGLoss(actor, value, loss_function="l2", delay_actor=True, delay_value=True)
    ddpg.make_value_estimator(gamma=0.975)
    imitation = ImitationLoss(actor, lambda_im=1.0)
    updater = SoftUpdate(ddpg, tau=0.005)
    optim_actor = torch.optim.Adam(ddpg.actor_network_params.values(True, True), lr=1e-3)
    optim_value = torch.optim.Adam(ddpg.value_network_params.values(True, True), lr=1e-3)
    for batch in collector:
        for _ in range(batch.numel()):
            td = sample_mixed_batch(collector.rl_buffer, collector.llm_buffer, batch_size)
            loss_value, _ = ddpg.loss_value(td)
            optim_value.zero_grad()
            loss_value.backward()
            optim_value.step()
            loss_actor, _ = ddpg.loss_actor(td)
            optim_actor.zero_grad()
            (loss_actor + imitation.imitation_loss(td)).backward()
            optim_actor.step()
            updater.step()
    collector.shutdown()
    return evaluate_policy(env, actor, episodes=20, seed=123).success_rate


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("which", nargs="?", default="trainer", choices=("trainer", "ddpg"))
    which = parser.parse_args().which
    fn = {"trainer": train_with_stock_trainer, "ddpg": train_ddpg_with_imitation}[which]
    print(f"{which}: eval success {fn():.2f}")
