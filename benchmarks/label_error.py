"""Diagnostic: where does a run's actor disagree with the controller's labels, action dim by dim?

    python benchmarks/label_error.py --run benchmarks/results/PandaStack/stack-100k-label5/rlingua-s0

For a run trained with ``--lambda-label``: loads the actor from ``<run>/checkpoint`` and R_RL's
newest ``--last`` labelled steps (the states the policy visited, with the controller's action on
each), and prints the squared error per action dimension, then, for the finger command (the last
dimension), its error and how often π(s) has the label's sign, split into saturated labels
(|a| ≥ 0.5: open or close) and gentle ones (|a| < 0.5: e.g. a controller squeezing a held cube by
a few mm). A sign agreement near 0.5 on gentle labels means the policy opens a hand the controller
keeps closed. For those flipped gentle labels it also prints how many of their nearest labelled
states carry an open label: a policy that blurs a nearby phase switch shows a large share.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import torch

from torchrl_rlingua.results.diagnostics import finger_report, load_buffer, newest_transitions
from torchrl_rlingua.train import load_run


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--run", required=True, help="a run folder (rlingua train's --out) trained with --lambda-label")
    p.add_argument("--last", type=int, default=20_000, help="how many of the newest R_RL steps to read")
    args = p.parse_args(argv)
    run = Path(args.run)
    record = load_run(run)
    env = record.make_env(seed=0)
    actor, weights = record.load_actor(env)
    data = newest_transitions(load_buffer(run, "rl_buffer"), args.last)
    if "controller_action" not in data.keys():
        raise KeyError(f"{run}'s R_RL has no controller labels: was it trained with --lambda-label?")
    data = data[data["controller_ok"].reshape(-1)]
    with torch.no_grad(), weights["live"].to_module(actor):  # the live actor
        pred = actor(data.select(*actor.in_keys).clone())["action"]
    label = data["controller_action"]
    err = (pred - label).pow(2)
    print(f"{run}: {len(data)} labelled steps; squared error per action dim "
          f"{[round(e, 3) for e in err.mean(0).tolist()]}, summed {err.sum(-1).mean():.3f}")
    for line in finger_report(pred, label):
        print("  " + line)
    inputs = torch.cat([data[k] for k in actor.in_keys], -1)
    gentle = label[:, -1].abs() < 0.5
    flipped = (pred[:, -1] > 0) != (label[:, -1] > 0)
    for name, rows in (("flips", gentle & flipped), ("keeps", gentle & ~flipped)):
        if rows.any():
            share = open_label_share_of_neighbours(inputs, label[:, -1], rows)
            print(f"  gentle labels whose sign π(s) {name}: {share:.2f} of their 10 nearest labelled states "
                  f"(z-scored inputs) carry an open command (>= 0.5)")


def open_label_share_of_neighbours(inputs: torch.Tensor, finger: torch.Tensor, rows: torch.Tensor,
                                   k: int = 10, at_most: int = 500) -> float:
    """Of the ``k`` nearest other states of (up to ``at_most`` of) ``rows``, the share whose finger
    label opens: near 1 means the policy smooths over a nearby open command, near 0 that it does not."""
    z = (inputs - inputs.mean(0)) / inputs.std(0).clamp_min(1e-2)
    query = torch.nonzero(rows).squeeze(-1)[:at_most]
    dist = torch.cdist(z[query], z)
    dist[torch.arange(len(query)), query] = float("inf")  # not its own neighbour
    neighbours = dist.topk(k, largest=False).indices
    return (finger[neighbours] >= 0.5).float().mean().item()


if __name__ == "__main__":
    main()
