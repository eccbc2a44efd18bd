"""What the Q-filter keeps: on a run's last checkpoint, the share of rows where the first critic rates the
controller's action above the actor's own (``Q₁(s, a_ctrl) > Q₁(s, π(s))``).

    python benchmarks/q_filter_gate.py benchmarks/results/PandaPush/push-40k-label5-qfilter/rlingua-s0

Prints the share over the labelled rows of R_RL (the controller's labels at the policy's states) and over
R_LLM (the controller's own steps), each from ``--batches`` mixed batches of ``--batch-size``, as the
loss samples them (HER-relabelled rows included). Works on any run with a controller, filtered or not.
For a run whose buffers hold each step's episode outcome (``--label-failures``, ``--imitate-successes``)
it also prints the share of the labelled rows whose episode was not solved: the labels
``--label-failures`` keeps.
"""
from __future__ import annotations

import argparse

import torch


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("run", help="a run folder (rlingua train's --out)")
    p.add_argument("--batches", type=int, default=10)
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)

    from torchrl.checkpoint import Checkpoint
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from torchrl_rlingua.objectives.sampling import sample_mixed_batch
    from torchrl_rlingua.train import builders as B
    from torchrl_rlingua.train.run_dir import load_run

    torch.set_num_threads(1)
    torch.manual_seed(args.seed)
    run = load_run(args.run)
    env = B.make_env(run.config, seed=args.seed)
    nets = B.make_networks(run.config, env)
    buffers = B.make_replay_buffers(run.config, env, capacity=run.replay_capacity)
    loss, _ = B.make_loss(run.config, nets.actor, nets.critic, env)
    Checkpoint(loss=loss, rl_buffer=buffers.rl_buffer, llm_buffer=buffers.llm_buffer).load(
        run.path / "checkpoint", components=["loss", "rl_buffer", "llm_buffer"])
    keys = loss.tensor_keys
    kept = {"labels": [0.0, 0], "controller steps": [0.0, 0]}
    unsolved = [0, 0]
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        for _ in range(args.batches):
            rl, ctrl = loss._split(sample_mixed_batch(buffers.rl_buffer, buffers.llm_buffer, args.batch_size))
            if rl.get(keys.controller_label, None) is not None:
                with loss.actor_network_params.to_module(loss.actor_network):
                    actions = loss.actor_network(rl.select(*loss.actor_network.in_keys, strict=False).clone())
                ok = rl.get(keys.controller_label_ok).reshape(-1).bool()
                gate = loss._prefers_demo(rl, rl.get(keys.controller_label), actions.get(keys.action))
                kept["labels"][0] += float(gate[ok].sum())
                kept["labels"][1] += int(ok.sum())
                solved = rl.get(keys.episode_success, None)
                if solved is not None:
                    unsolved[0] += int((ok & ~solved.reshape(-1).bool()).sum())
                    unsolved[1] += int(ok.sum())
            if ctrl is not None:
                gate = loss._q_filter_weight(ctrl)
                kept["controller steps"][0] += float(gate.sum())
                kept["controller steps"][1] += gate.numel()
    step = run.evals[-1]["step"] if run.evals else "?"
    for name, (n_kept, n) in kept.items():
        share = f"{n_kept / n:.3f}" if n else "–"
        print(f"{name}: the critic prefers the controller's action on {share} of {n} rows (checkpoint at step {step})")
    if unsolved[1]:
        print(f"labels: {unsolved[0] / unsolved[1]:.3f} of {unsolved[1]} labelled rows are of episodes that were not solved")


if __name__ == "__main__":
    main()
