"""`ControllerTrust`: a schedule that lets go of the controller where the evidence says the policy is better.

The paper's p decays blindly and its imitation weight is fixed, so a policy that has overtaken an
imperfect controller keeps being pulled back to it. This schedule follows the evidence instead:

* the controller's own success ``c``, measured alone at the start of the run (the same
  deterministic evaluation as the policy's, on episodes of their own);
* the policy's success ``s``: the mean of its last ``window`` evaluations.

After every evaluation the trust's target ``w* = clamp((c + margin − s) / margin, 0, 1)`` is ``1``
(the paper's schedule) while the policy is at or below the controller and falls to 0 as the policy
passes it by ``margin``. The trust ``w`` moves towards ``w*`` by at most ``step`` per evaluation and
never below ``floor``; it scales p (through the selector's ``scale``) and the imitation and label
weights. ``step = 1, floor = 0`` jumps straight to the target, which was measured to oscillate
(docs/imperfect_controllers.md): the imitation switched off at once and the policy fell back
below the controller; damped (step 0.25, floor 0.25) it fell back all the same. With a polished controller (``c ≈ 1``) the policy cannot pass it, so nothing
changes. Not in the RLingua paper; ``--schedule trust [--trust-step S --trust-floor F]``.
"""
from __future__ import annotations

from ..collectors import DecayingBernoulliSelector
from ..objectives import TD3BCLoss


class ControllerTrust:
    """Scales p and the imitation weights by the measured trust in the controller (module docstring).

    Args:
        selector: the collector's selector (its ``scale`` is set).
        loss: the loss (its ``lambda_im`` and ``lambda_label`` are set from the base values).
        margin: how far past the controller's success the policy must be for ``w`` to reach 0.
        window: evaluations averaged for the policy's success.
        step: the most the trust moves per evaluation.
        floor: the lowest trust.
    """

    def __init__(self, selector: DecayingBernoulliSelector, loss: TD3BCLoss, *, margin: float = 0.1,
                 window: int = 3, step: float = 1.0, floor: float = 0.0):
        if not 0 < margin <= 1:
            raise ValueError(f"margin must be in (0, 1], got {margin}")
        if not 0 < step <= 1:
            raise ValueError(f"step must be in (0, 1], got {step}")
        if not 0 <= floor <= 1:
            raise ValueError(f"floor must be in [0, 1], got {floor}")
        self.selector, self.loss = selector, loss
        self.margin, self.window = float(margin), int(window)
        self.step, self.floor = float(step), float(floor)
        self.base_lambda_im, self.base_lambda_label = loss.lambda_im, loss.lambda_label
        self.controller_success: float | None = None
        self.recent: list[float] = []
        self.trust = 1.0

    def set_controller_success(self, success: float) -> None:
        self.controller_success = float(success)

    def observe(self, policy_success: float) -> float:
        """Record an evaluation of the policy; update and apply the trust; return it."""
        self.recent = (self.recent + [float(policy_success)])[-self.window:]
        if self.controller_success is not None:
            s = sum(self.recent) / len(self.recent)
            target = min(1.0, max(0.0, (self.controller_success + self.margin - s) / self.margin))
            moved = self.trust + min(self.step, max(-self.step, target - self.trust))
            self.trust = min(1.0, max(self.floor, moved))
        self.apply()
        return self.trust

    def apply(self) -> None:
        self.selector.scale.fill_(self.trust)
        self.loss.lambda_im = self.base_lambda_im * self.trust
        self.loss.lambda_label = self.base_lambda_label * self.trust

    def state_dict(self) -> dict:
        return {"controller_success": self.controller_success, "recent": list(self.recent), "trust": self.trust}

    def load_state_dict(self, state: dict) -> None:
        self.controller_success = state["controller_success"]
        self.recent = list(state["recent"])
        self.trust = float(state["trust"])
        self.apply()
