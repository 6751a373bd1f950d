"""Compiled CasADi Functions, kept out of the working tree.

Two ways to compile:

- :func:`compiled_function` (what the integrators use): the Function's generated C
  is compiled once into a shared library in :func:`compiled_root`, named by a hash
  of the C source, the flags, the compiler and the CasADi version, and loaded
  with ``casadi.external``. Later runs and other processes (sweep workers) load
  the same library instead of compiling again; a library of other code has
  another name, so the cache never hands back another graph's code.
- :func:`jit_options`: CasADi's own jit, one compile per process (kept for the
  integrator study's evaluation-cost table, which measures it).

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
import hashlib
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca

from arecibo_casadi.errors import ConfigError
from arecibo_casadi.infra.process import pid_alive


def jit_root() -> Path:
    env = os.environ.get("ARECIBO_JIT_DIR")
    return Path(env) if env else Path.home() / ".cache" / "arecibo_casadi" / "jit"


def compiled_root() -> Path:
    """Where the compiled radau5-adaptive kernels are kept, shared by processes and runs (simulate.radau_compiled)."""
    return jit_root() / "compiled"


def compiler() -> str | None:
    """The C compiler: ``$CC``, else gcc (CasADi's jit compiler) on the PATH; None if there is none."""
    return shutil.which(os.environ.get("CC") or "gcc")


def compile_shared(sources: dict[str, str], commands: list[list[str]], target: Path, what: str) -> float:
    """Build ``target`` from ``sources`` (file name -> text) with ``commands`` (the compiler is ``{cc}``).

    The build runs in a temporary folder ``build-<pid>-*`` beside ``target`` whose last command writes ``lib.so``;
    that is renamed onto ``target`` (atomic: a process that loads it sees a whole library or none). Build folders
    left by killed processes are removed first. Returns the seconds it took.
    A missing or failing compiler is a :class:`ConfigError` on ``jit`` naming ``what``.
    """
    cc = compiler()
    if cc is None:
        raise ConfigError("jit", True, f"a C compiler (gcc on the PATH, or $CC) for {what}")
    target.parent.mkdir(parents=True, exist_ok=True)
    _remove_dead(target.parent, "build-*")  # the build folders of killed compiles
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(dir=target.parent, prefix=f"build-{os.getpid()}-") as tmp:
        tmp = Path(tmp)
        for name, text in sources.items():
            (tmp / name).write_text(text)
        for cmd in commands:
            cmd = [cc if part == "{cc}" else part for part in cmd]
            proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True)
            if proc.returncode != 0:
                last = (proc.stderr.strip().splitlines() or ["no message"])[-1]
                raise ConfigError("jit", True, f"a C compiler that builds {what} ({cc} said: {last})")
        os.replace(tmp / "lib.so", target)
    return time.perf_counter() - t0


def compiled_function(f: ca.Function, *flags: str) -> ca.Function:
    """``f`` compiled with ``flags`` into the shared cache and loaded (``casadi.external``); same inputs and outputs.

    The library is ``compiled_root()/fn-<name>-<hash>.so``; the hash covers the generated C, the flags, the
    compiler path and the CasADi version. Compiled on the first call for a graph, loaded on every later one, in
    this process or another. No derivatives: the integrators only evaluate these Functions.
    """
    cg = ca.CodeGenerator(f"{f.name()}.c", {"with_header": False})
    cg.add(f)
    source = cg.dump()
    cc = compiler() or ""
    key = hashlib.sha256("\0".join([source, " ".join(flags), cc, ca.__version__]).encode()).hexdigest()[:24]
    target = compiled_root() / f"fn-{f.name()}-{key}.so"
    if not target.exists():
        compile_shared(
            {"f.c": source},
            [["{cc}", *flags, "-fPIC", "-shared", "f.c", "-o", "lib.so", "-lm"]],
            target,
            f"the compiled {f.name()}",
        )
    return ca.external(f.name(), str(target))


def _remove_dead(folder: Path, pattern: str) -> None:
    """Remove the folders ``pattern`` (named ``<word>-<pid>-...``) of processes that are no longer alive."""
    for old in folder.glob(pattern):
        try:
            pid = int(old.name.split("-")[1])
        except (IndexError, ValueError):
            continue
        if pid != os.getpid() and not pid_alive(pid):
            shutil.rmtree(old, ignore_errors=True)


@functools.lru_cache(maxsize=1)
def process_jit_dir() -> Path:
    """This process's compile folder (created once; stale folders of dead processes are removed first)."""
    root = jit_root()
    root.mkdir(parents=True, exist_ok=True)
    _remove_dead(root, "pid-*")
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


__all__ = [
    "compile_shared",
    "compiled_function",
    "compiled_root",
    "compiler",
    "jit_options",
    "jit_root",
    "process_jit_dir",
]
