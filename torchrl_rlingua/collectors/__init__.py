"""Mixed controller/policy collection (RLingua's rollouts) on top of TorchRL collectors."""
from .mixed import LLMMixedCollector
from .mixer import ControllerMixer
from .router import TransitionRouter
from .selector import DecayingBernoulliSelector

__all__ = ["ControllerMixer", "DecayingBernoulliSelector", "LLMMixedCollector", "TransitionRouter"]
