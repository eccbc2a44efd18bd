"""Rule-based controllers (the LLM's output) as TensorDict modules, and their named layouts."""
from .layout import ActionLayout, ObservationLayout
from .module import ControllerFailure, ControllerModule

__all__ = ["ActionLayout", "ControllerFailure", "ControllerModule", "ObservationLayout"]
