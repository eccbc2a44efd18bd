"""Drawing one training batch from RLingua's two replay buffers."""
from __future__ import annotations

from tensordict import TensorDictBase
from torchrl.data import ReplayBuffer


def sample_mixed_batch(rl_buffer: ReplayBuffer, llm_buffer: ReplayBuffer, batch_size: int, *,
                       controller_key: str = "controller") -> TensorDictBase:
    """An RL batch ``[batch_size]`` with a controller batch ``[batch_size]`` nested under ``controller_key``.

    This is the input :class:`~torchrl_rlingua.objectives.TD3BCLoss` (and ``ImitationLoss``) expect.
    While ``rl_buffer`` is empty (p close to 1 early on) the RL batch comes from ``llm_buffer``;
    while ``llm_buffer`` is empty the controller batch is left out, so the imitation term is 0.

    Raises:
        RuntimeError: both buffers are empty.
    """
    n_rl, n_llm = len(rl_buffer), len(llm_buffer)
    if n_rl == 0 and n_llm == 0:
        raise RuntimeError("both replay buffers are empty: collect some frames before sampling")
    batch = (rl_buffer if n_rl else llm_buffer).sample(batch_size)
    if n_llm:
        batch.set(controller_key, llm_buffer.sample(batch_size))
    return batch
