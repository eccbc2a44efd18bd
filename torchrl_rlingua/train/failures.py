"""How a trained policy fails: the controllers' failure diagnostics, on the policy's failed episodes.

The controller evaluator's trackers (:mod:`torchrl_rlingua.controllers.diagnostics`: object never
moved, pushed off the table, final distances, ...) read the named inputs of each step. Here they
replay the trajectories of a policy evaluation, so a run's held-out failures can be set beside its
controller's on the very same episodes (``rlingua eval``): which of the controller's failure modes
the policy repaired, and which it inherited.
"""
from __future__ import annotations

import numpy as np

from ..controllers.diagnostics import tracker_for


class FailureDiagnostics:
    """An ``on_episode`` callback of :func:`~torchrl_rlingua.evaluation.evaluate_policy` that keeps the
    family tracker's figures of every failed episode.

    Args:
        env: the TorchRL env of the evaluation (built by :func:`~torchrl_rlingua.envs.make_task_env`: it
            carries ``task_spec`` and ``observation_layout``).
    """

    def __init__(self, env):
        self.spec, self.layout = env.task_spec, env.observation_layout
        self.failed: list[dict] = []
        self.episodes = 0

    def __call__(self, trajectory, solved: bool) -> None:
        self.episodes += 1
        if solved:
            return
        tracker = tracker_for(self.spec)
        tracker.start({k: v[0] for k, v in self.layout.extract_float64(trajectory[:1]).items()})
        steps = self.layout.extract_float64(trajectory.get("next"))  # {name: [T, size]}, one conversion per entry
        n = len(trajectory)
        for t in range(n):
            tracker.observe({k: v[t] for k, v in steps.items()})
        self.failed.append(tracker.diagnose({k: v[n - 1] for k, v in steps.items()}))

    def summary(self) -> dict:
        """``{"episodes", "failed", "diagnostics": {name: mean over the failed episodes}}`` (the
        ``frac_*`` entries are shares of the failed episodes)."""
        means = {k: float(np.mean([d[k] for d in self.failed])) for k in self.failed[0]} if self.failed else {}
        return {"episodes": self.episodes, "failed": len(self.failed), "diagnostics": means}


def format_failures(name: str, failures: dict) -> str:
    """One line: ``name: F of N failed; frac_off_table/object=0.45, ...`` (the shares first)."""
    diag = failures["diagnostics"]
    keys = sorted(diag, key=lambda k: (not k.startswith("frac_"), k))
    shown = ", ".join(f"{k}={diag[k]:.3f}" for k in keys)
    return f"{name}: {failures['failed']} of {failures['episodes']} failed" + (f"; {shown}" if shown else "")
