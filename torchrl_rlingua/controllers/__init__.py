"""Rule-based controllers (the LLM's output) as TensorDict modules, and their named layouts.

The names below load on first use: the sandbox worker imports
:mod:`torchrl_rlingua.controllers.rlbench.primitives` and must not pull torch in with it.
"""
from importlib import import_module

_EXPORTS = {"ActionLayout": "..layouts", "ObservationLayout": "..layouts",
            "load_controller_file": ".loading", "load_task_controller": ".loading",
            "read_controller_header": ".loading", "read_controller_source": ".loading",
            "UnknownVariantError": ".loading", "ControllerFileError": ".loading", "ControllerFailure": ".module", "ControllerModule": ".module",
            "ControllerCompetence": ".competence", "CompetenceFit": ".competence", "fit_competence": ".competence"}
__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(_EXPORTS[name], __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted({*globals(), *_EXPORTS})
