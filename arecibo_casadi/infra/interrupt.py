"""Ctrl-C during a run: recognised however the solver reports it, and turned into :class:`Interrupted`.

CasADi polls for Ctrl-C inside its integrators; when it sees one it aborts the
solve and reports a solver failure (``CV_RHSFUNC_FAIL``) or leaves Python with
a ``SystemError``. Inside :func:`sigint_guard` a Ctrl-C is first recorded and
then raised as usual, so the run loop can tell an interrupt from a real
failure whatever exception reaches it (:func:`pending`), and report the time
reached instead of a solver error.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from pathlib import Path

_pending = threading.Event()


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep: the pending cases were cancelled; ``kept`` of ``total`` cases are in ``cache_dir``."""

    def __init__(self, kept: int, total: int, cache_dir: Path):
        self.kept, self.total, self.cache_dir = kept, total, cache_dir
        super().__init__(f"interrupted: kept {kept} of {total} cases in {cache_dir}; rerun to resume")


class Interrupted(KeyboardInterrupt):
    """A run stopped by Ctrl-C. ``time_reached_s`` is the last completed output time (None if not a time run)."""

    def __init__(self, what: str, time_reached_s: float | None = None):
        self.what = what
        self.time_reached_s = time_reached_s
        text = f"{what} interrupted" + (
            f" at t = {time_reached_s:g} s (the last completed output)" if time_reached_s is not None else ""
        )
        super().__init__(text)


@contextlib.contextmanager
def sigint_guard():
    """Record Ctrl-C (then raise KeyboardInterrupt as Python does) while the block runs; no-op off the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)

    def handler(signum, frame):
        _pending.set()
        raise KeyboardInterrupt

    _pending.clear()
    signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


class WriteInterrupted(KeyboardInterrupt):
    """Ctrl-C while a command wrote its ``--out`` folder: ``complete`` files were written whole, the rest not."""

    def __init__(self, folder: Path, complete: list[str]):
        self.folder, self.complete = folder, list(complete)
        done = ", ".join(self.complete) if self.complete else "none"
        super().__init__(f"interrupted while writing {folder}: complete files: {done}; the others are not written")


#: what the command is doing now (named in the line printed for a Ctrl-C)
_phase = {"now": ""}


def set_phase(text: str) -> None:
    """Name the phase of the current command (``building the graph``, ``integration``, ``post-processing``...)."""
    _phase["now"] = text


def reset() -> None:
    """Forget a recorded Ctrl-C and the phase (at the start of a command)."""
    _pending.clear()
    _phase["now"] = ""


def phase() -> str:
    return _phase["now"]


def recording_handler(signum, frame):
    """SIGINT handler for a whole command: record the Ctrl-C (so an exception CasADi made of it is recognised),
    then raise KeyboardInterrupt as Python's default handler does."""
    _pending.set()
    raise KeyboardInterrupt


def pending() -> bool:
    """Whether a Ctrl-C arrived inside the current :func:`sigint_guard`."""
    return _pending.is_set()


def was_interrupt(exc: BaseException) -> bool:
    """Whether ``exc`` is (or was caused by) a Ctrl-C."""
    return isinstance(exc, KeyboardInterrupt) or pending()


__all__ = [
    "Interrupted",
    "WriteInterrupted",
    "pending",
    "phase",
    "recording_handler",
    "reset",
    "set_phase",
    "sigint_guard",
    "was_interrupt",
]
