"""Process helpers: whether a process lives, and this process's peak memory."""

from __future__ import annotations

import os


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
