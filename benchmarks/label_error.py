"""Diagnostic: where does a run's actor disagree with the controller's labels, action dim by dim?

    python benchmarks/label_error.py --run benchmarks/results_stack/PandaStack/rlingua-label5-s0

For a run trained with ``--lambda-label``: loads the actor from ``<run>/checkpoint`` and R_RL's
newest ``--last`` labelled steps (the states the policy visited, with the controller's action on
each), and prints the squared error per action dimension, then, for the finger command (the last
dimension), its error and how often π(s) has the label's sign, split into saturated labels
(|a| ≥ 0.5: open or close) and gentle ones (|a| < 0.5: e.g. a controller squeezing a held cube by
a few mm). A sign agreement near 0.5 on gentle labels means the policy opens a hand the controller
keeps closed.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch
from torchrl.checkpoint import Checkpoint

from bc_probe import finger_report, load_buffer, newest_transitions  # sibling script
from torchrl_rlingua.envs import make_task_env
from torchrl_rlingua.models import SB3_TD3_HIDDEN, InputNormalizer, make_td3_actor_critic, observation_keys
from torchrl_rlingua.objectives import TD3BCLoss


def load_actor(run: Path, env):
    """The run's trained actor (its observation normaliser too, for ``--obs-norm`` runs)."""
    config = json.loads((run / "config.json").read_text())
    components = {}
    normalizer = None
    if config.get("obs_norm"):
        normalizer = components["normalizer"] = InputNormalizer(observation_keys(env))
    actor, critic = make_td3_actor_critic(env, config.get("hidden", SB3_TD3_HIDDEN), normalizer=normalizer)
    components["loss"] = TD3BCLoss(actor, critic, action_spec=env.action_spec, deactivate_vmap=True)
    Checkpoint(**components).load(run / "checkpoint", components=list(components))
    return actor


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--run", required=True, help="a train_rlingua.py output folder trained with --lambda-label")
    p.add_argument("--last", type=int, default=20_000, help="how many of the newest R_RL steps to read")
    args = p.parse_args(argv)
    run = Path(args.run)
    env = make_task_env(json.loads((run / "config.json").read_text())["task"], seed=0)
    actor = load_actor(run, env)
    data = newest_transitions(load_buffer(run, "rl_buffer"), args.last)
    if "controller_action" not in data.keys():
        raise KeyError(f"{run}'s R_RL has no controller labels: was it trained with --lambda-label?")
    data = data[data["controller_ok"].reshape(-1)]
    with torch.no_grad():
        pred = actor(data.select(*actor.in_keys).clone())["action"]
    label = data["controller_action"]
    err = (pred - label).pow(2)
    print(f"{run}: {len(data)} labelled steps; squared error per action dim "
          f"{[round(e, 3) for e in err.mean(0).tolist()]}, summed {err.sum(-1).mean():.3f}")
    for line in finger_report(pred, label):
        print("  " + line)


if __name__ == "__main__":
    main()
