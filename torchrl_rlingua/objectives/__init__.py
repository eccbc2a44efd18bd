"""Loss modules: TD3 + imitation of the controller (RLingua), and the imitation term alone."""
from .imitation import ImitationLoss, imitation_mse
from .sampling import sample_mixed_batch
from .td3_bc import TD3BCLoss

__all__ = ["ImitationLoss", "TD3BCLoss", "imitation_mse", "sample_mixed_batch"]
