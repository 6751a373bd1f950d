"""Process helpers: whether a process lives, this process's peak memory, standard output kept for the answer."""

from __future__ import annotations

import contextlib
import io
import os
import sys


def pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def peak_rss_mb() -> float | None:
    """This process's peak resident memory so far, MB (Linux VmHWM); None where /proc is not there.

    VmHWM, not ``resource.getrusage().ru_maxrss``: after a fork and exec ru_maxrss keeps the parent's peak.
    """
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return None


#: the real standard output while :func:`answer_on_stdout` holds it (None: ``sys.stdout`` is the answer's stream)
_answer: io.TextIOWrapper | None = None


def answer():
    """Where a command writes its answer (a table, a JSON object): the real standard output, also while
    :func:`answer_on_stdout` sends everything else to standard error."""
    return _answer if _answer is not None else sys.stdout


@contextlib.contextmanager
def answer_on_stdout():
    """Keep standard output for the answer (issue 38 item 1: ``--json`` is strict JSON whatever a solver prints).

    Inside, whatever is not written to :func:`answer` goes to standard error: what a C library writes to file
    descriptor 1 (OSQP's "Polishing not needed") and what reaches ``sys.stdout`` (CasADi prints its plugins'
    output, IPOPT's banner or a CVODES warning, through Python's ``sys.stdout``; a study's progress lines).
    Does nothing where ``sys.stdout`` has no file descriptor (a test capturing it in memory, an embedding program).
    """
    global _answer
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        fd = None
    if fd is None or _answer is not None:
        yield
        return
    sys.stdout.flush()
    saved_1 = os.dup(1)
    answer_fd = os.dup(fd)  # fd is 1 but where a caller (pytest's capfd) points sys.stdout at another file
    old = sys.stdout
    _answer = io.TextIOWrapper(
        io.BufferedWriter(io.FileIO(answer_fd, "w", closefd=False)),
        encoding=old.encoding,
        errors=old.errors,
        line_buffering=old.line_buffering,
    )
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    flushed = False
    try:
        yield
        _answer.flush()  # inside: a closed pipe raises here, for the caller's handler
        flushed = True
    finally:
        answer_stream, _answer = _answer, None
        _flush_c_stdio()  # what a C library still buffers for fd 1 is chatter: out before fd 1 is the answer's again
        sys.stdout = old
        os.dup2(saved_1, 1)
        os.close(saved_1)
        if flushed:
            answer_stream.detach().detach().close()
            os.close(answer_fd)
        else:
            # the answer could not be written (a closed pipe): what it still holds goes nowhere, at exit too
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, answer_fd)
            os.close(devnull)


def _flush_c_stdio() -> None:
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # no C library to ask (not POSIX): nothing of it buffered either
        pass
