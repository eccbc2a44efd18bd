"""torchrl-rlingua: LLM-written controllers that make TD3 cheaper on robot manipulation (RLingua)."""
__version__ = "0.1.0"
