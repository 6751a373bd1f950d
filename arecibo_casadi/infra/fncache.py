"""Built CasADi Functions kept on disk between processes, keyed by the code that built them.

Building the model graph costs 0.06-0.15 s at 5 elements (seconds at 40), more than the
equilibrium solve itself; CasADi can serialise a built Function and read it back in a
few milliseconds (``Function.serialize`` / ``Function.deserialize``). A stored entry is
keyed by the package's code fingerprint (:func:`arecibo_casadi.infra.provenance.code_fingerprint`),
the CasADi version and a description of what was built (the model structure), so a
change to any model file, or a new CasADi, is a miss: the cache never hands back a
graph of other code. Entries of other code fingerprints are removed when a new entry is
stored.

The store is ``$ARECIBO_FUNCTION_CACHE_DIR`` or ``~/.cache/arecibo_casadi/functions``;
``ARECIBO_FUNCTION_CACHE=off`` turns it off (every process builds its own graph). It is bounded:
above :func:`max_bytes` (``$ARECIBO_FUNCTION_CACHE_MAX_MB``, default 256 MiB) the least recently used
entries are removed when a new one is stored (an entry read back counts as used).
Writes are atomic (a temporary file renamed into place), so parallel sweep workers can
share the store. An unreadable entry is removed and rebuilt.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

import casadi as ca


def cache_dir() -> Path:
    """``$ARECIBO_FUNCTION_CACHE_DIR`` or ``~/.cache/arecibo_casadi/functions``."""
    env = os.environ.get("ARECIBO_FUNCTION_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "arecibo_casadi" / "functions"


#: the default bound of the store, MiB (an entry is 0.1-4 MB: at 40 elements as built, 3.7 MB)
DEFAULT_MAX_MB = 256.0


def max_bytes() -> float:
    """The store's bound in bytes: ``$ARECIBO_FUNCTION_CACHE_MAX_MB`` (a number > 0) or :data:`DEFAULT_MAX_MB`."""
    text = os.environ.get("ARECIBO_FUNCTION_CACHE_MAX_MB")
    try:
        value = float(text) if text else DEFAULT_MAX_MB
    except ValueError:
        value = DEFAULT_MAX_MB
    return (value if value > 0 else DEFAULT_MAX_MB) * 1024**2


def enabled() -> bool:
    """False when ``ARECIBO_FUNCTION_CACHE`` is ``off``, ``0`` or ``no``."""
    return os.environ.get("ARECIBO_FUNCTION_CACHE", "on").strip().lower() not in ("off", "0", "no", "false")


def _fingerprint() -> str:
    from arecibo_casadi.infra.provenance import code_fingerprint

    return code_fingerprint()


def entry_path(kind: str, description: str) -> Path:
    """The file of one entry: ``<code fingerprint>-<kind>-<hash of CasADi version and description>.json``."""
    digest = hashlib.sha256(f"{ca.__version__}\0{kind}\0{description}".encode()).hexdigest()[:20]
    return cache_dir() / f"{_fingerprint()}-{kind}-{digest}.json"


def load(kind: str, description: str) -> list[ca.Function] | None:
    """The Functions stored for ``(kind, description)`` by this code, or None (a miss, or the cache is off)."""
    if not enabled():
        return None
    path = entry_path(kind, description)
    try:
        entry = json.loads(path.read_text())
    except FileNotFoundError:
        return None
    except (OSError, ValueError):
        path.unlink(missing_ok=True)
        return None
    if entry.get("description") != description or entry.get("casadi") != ca.__version__:
        return None  # a hash collision or a hand-edited file: build instead
    try:
        functions = [ca.Function.deserialize(text) for text in entry["functions"]]
    except (RuntimeError, KeyError, TypeError):
        path.unlink(missing_ok=True)
        return None
    try:
        os.utime(path)  # used now: the bound removes the least recently used entries first
    except OSError:
        pass
    return functions


def store(kind: str, description: str, functions: list[ca.Function]) -> None:
    """Store ``functions`` for ``(kind, description)``; entries of other code fingerprints are removed.

    A store that cannot be written (read-only home, full disk) is skipped: the cache only saves time.
    """
    if not enabled():
        return
    path = entry_path(kind, description)
    entry = {
        "code_fingerprint": _fingerprint(),
        "casadi": ca.__version__,
        "kind": kind,
        "description": description,
        "functions": [f.serialize() for f in functions],
    }
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".json")
        with os.fdopen(fd, "w") as fh:
            json.dump(entry, fh)
        os.replace(tmp, path)
        for old in path.parent.glob("*.json"):
            if not old.name.startswith(_fingerprint() + "-"):
                old.unlink(missing_ok=True)
        _bound(path.parent, keep=path)
    except OSError:
        return


def _bound(root: Path, keep: Path) -> None:
    """Remove the least recently used entries until the store is within :func:`max_bytes` (never ``keep``)."""
    files = sorted(root.glob("*.json"), key=lambda p: p.stat().st_mtime)
    total = sum(p.stat().st_size for p in files)
    for old in files:
        if total <= max_bytes():
            break
        if old != keep:
            total -= old.stat().st_size
            old.unlink(missing_ok=True)


def entries() -> list[Path]:
    """The stored entries (every code fingerprint)."""
    root = cache_dir()
    return sorted(root.glob("*.json")) if root.is_dir() else []
