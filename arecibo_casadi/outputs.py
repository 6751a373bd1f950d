"""Output folders: checked before any computation, and a report folder that never keeps stale files.

* :func:`ensure_writable_dir` creates a folder and proves it writable (a probe file), or raises a ConfigError
  naming the flag: an existing file, a folder under ``/proc``, a read-only file system are found before any
  graph is built.
* :func:`fallback_dir` is where a finished result goes when its folder failed after all (the result is never
  lost; the CLI says where it went and exits 6).
* :class:`ReportFolder` records which files a study wrote (a manifest ``.NAME.manifest.json`` in the folder),
  removes the files its previous run wrote and this one did not, and says what it replaced.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

from .errors import ConfigError


def ensure_writable_dir(flag: str, path: str | Path) -> Path:
    """``path`` as an existing, writable folder (created with its parents), or ConfigError naming ``flag``."""
    if not str(path).strip():
        raise ConfigError(flag, str(path), "a folder name (it is empty)")
    p = Path(path).expanduser()
    if p.exists() and not p.is_dir():
        raise ConfigError(flag, str(p), "a folder (this is an existing file)")
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-probe-", dir=p)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ConfigError(flag, str(p), f"a folder that can be created and written ({exc.strerror or exc})") from None
    return p


def fallback_dir(prefix: str) -> Path:
    """A fresh folder in the system's temporary directory for results whose own folder failed."""
    return Path(tempfile.mkdtemp(prefix=f"arecibo-{prefix}-"))


class ReportFolder:
    """The files one study writes into ``folder``, and the stale ones of its previous run.

    Use as a context manager around the study; on success it removes the files that the previous run of
    ``name`` wrote there and this one did not (only those: other studies' files are left alone), writes the
    manifest, and prints what it wrote and replaced. On failure it changes nothing.
    """

    def __init__(self, folder: Path, name: str, command: str, *, stream=None):
        self.folder = Path(folder)
        self.name = name
        self.command = command
        self.stream = stream if stream is not None else sys.stdout
        self.manifest = self.folder / f".{name}.manifest.json"
        self.written: list[str] = []
        self.removed: list[str] = []
        self.replaced: list[str] = []

    def _files(self) -> dict[str, int]:
        return {
            p.relative_to(self.folder).as_posix(): p.stat().st_mtime_ns
            for p in self.folder.rglob("*")
            if p.is_file() and not p.name.endswith(".manifest.json")
        }

    def previous(self) -> list[str]:
        try:
            return list(json.loads(self.manifest.read_text())["files"])
        except (OSError, ValueError, KeyError, TypeError):
            return []

    def __enter__(self):
        self._before = self._files()
        self._started = time.time()
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            return False
        after = self._files()
        self.written = sorted(k for k, m in after.items() if self._before.get(k) != m)
        old = set(self.previous())
        self.replaced = sorted(old & set(self.written))
        for rel in sorted(old - set(self.written)):
            target = self.folder / rel
            if target.is_file() and self.folder.resolve() in target.resolve().parents:
                target.unlink()
                self.removed.append(rel)
        from .provenance import code_fingerprint

        self.manifest.write_text(
            json.dumps(
                {
                    "study": self.name,
                    "command": self.command,
                    "code_fingerprint": code_fingerprint(),
                    "finished": datetime.now(timezone.utc).isoformat(timespec="seconds"),
                    "wall_time_s": round(time.time() - self._started, 1),
                    "files": self.written,
                },
                indent=1,
            )
        )
        line = f"{self.name}: wrote {len(self.written)} file(s) in {self.folder}"
        if self.replaced:
            line += f", replacing {len(self.replaced)} from its previous run"
        if self.removed:
            line += f"; removed {len(self.removed)} stale: " + ", ".join(self.removed)
        print(line, file=self.stream)
        return False


__all__ = ["ReportFolder", "ensure_writable_dir", "fallback_dir"]
