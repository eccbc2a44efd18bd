"""`StopRequest`: Ctrl-C or SIGTERM during training ends the run at the next batch with a checkpoint."""
from __future__ import annotations

import signal
import sys
import threading


class StopRequest:
    """While entered, SIGINT and SIGTERM only ask the loop to stop; :attr:`signal_name` says which came.

    The training loop reads it after every batch, saves a checkpoint and returns as ``--stop-at`` does, so
    nothing since the last periodic checkpoint is lost and ``--resume`` continues the run. A second
    signal restores the previous handlers and acts at once (Ctrl-C twice: ``KeyboardInterrupt``).
    Outside the main thread, where Python cannot install signal handlers, it does nothing.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.signal_name: str | None = None
        self._previous: dict = {}

    def __enter__(self) -> "StopRequest":
        if threading.current_thread() is threading.main_thread():
            self._previous = {sig: signal.signal(sig, self._handle) for sig in self.SIGNALS}
        return self

    def __exit__(self, *exc) -> None:
        self._restore()

    def __bool__(self) -> bool:
        return self.signal_name is not None

    def _restore(self) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous = {}

    def _handle(self, signum: int, frame) -> None:
        name = signal.Signals(signum).name
        if self.signal_name is not None:
            self._restore()
            signal.raise_signal(signum)
            return
        self.signal_name = name
        print(f"\n{name}: the run stops after this batch with a checkpoint (continue it with --resume); "
              f"send it again to stop at once", file=sys.stderr, flush=True)
