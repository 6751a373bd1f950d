"""Options for CasADi's jit compiler that keep its output out of the working tree.

CasADi's ``shell`` compiler writes ``jit_tmp*.c`` and
``tmp_casadi_compiler_shell*.o/.so`` into ``jit_options["directory"]`` (the
current folder by default) and removes them when the Function is destroyed.
Here each process compiles into its own folder under :func:`jit_root`
(``$ARECIBO_JIT_DIR`` or ``~/.cache/arecibo_casadi/jit``); a folder left by a
process that was killed mid-compile is removed by the next process that
compiles. No compiler output ever lands in the current folder.
"""

from __future__ import annotations

import atexit
import functools
import os
import shutil
from pathlib import Path

from .outputs import pid_alive


def jit_root() -> Path:
    env = os.environ.get("ARECIBO_JIT_DIR")
    return Path(env) if env else Path.home() / ".cache" / "arecibo_casadi" / "jit"


def compiled_root() -> Path:
    """Where the compiled radau5-adaptive kernels are kept, shared by processes and runs (simulate.radau_compiled)."""
    return jit_root() / "compiled"


@functools.lru_cache(maxsize=1)
def process_jit_dir() -> Path:
    """This process's compile folder (created once; stale folders of dead processes are removed first)."""
    root = jit_root()
    root.mkdir(parents=True, exist_ok=True)
    for old in root.glob("pid-*"):
        try:
            pid = int(old.name.split("-")[1])
        except (IndexError, ValueError):
            continue
        if pid != os.getpid() and not pid_alive(pid):
            shutil.rmtree(old, ignore_errors=True)
    mine = root / f"pid-{os.getpid()}"
    mine.mkdir(exist_ok=True)
    atexit.register(_remove_if_empty, mine)
    return mine


def _remove_if_empty(path: Path) -> None:
    try:
        path.rmdir()
    except OSError:
        pass  # files of live Functions: CasADi removes them, the next compiling process removes the folder


def jit_options(*flags: str) -> dict:
    """Function options that jit-compile with ``flags`` (e.g. ``"-O1"``) into :func:`process_jit_dir`."""
    return {
        "jit": True,
        "compiler": "shell",
        "jit_options": {"flags": list(flags), "directory": str(process_jit_dir())},
    }


__all__ = ["compiled_root", "jit_options", "jit_root", "process_jit_dir"]
