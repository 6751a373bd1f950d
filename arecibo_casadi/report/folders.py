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

from arecibo_casadi.errors import ConfigError
from arecibo_casadi.infra.process import pid_alive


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


def write_report(folder, name: str, script: str, argv, run) -> int:
    """Run ``run()``, which writes the report ``name`` into ``folder``, inside a :class:`ReportFolder`.

    For the scripts under ``studies/`` and ``benchmarks/``: they take the folder's lock as the studies do (two
    writers at once would claim each other's files), and their manifest lets ``arecibo study status`` say whether
    the committed code still produces them. ``script`` and ``argv`` (``sys.argv[1:]`` when None) make the command
    recorded. A ConfigError (another writer holds the folder) is one line on stderr and exit 2.
    """
    from arecibo_casadi.errors import ConfigError

    command = " ".join(["python", script, *(sys.argv[1:] if argv is None else argv)])
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with ReportFolder(folder, name, command, script=script):
            return run()
    except ConfigError as exc:
        print(f"{script}: {exc}", file=sys.stderr)
        return 2


#: the manifest a command leaves in its ``--out`` folder: which files it wrote there
RUN_MANIFEST = ".arecibo-out.json"
#: the files the commands write into ``--out`` (one that this run did not write again is stale, and removed)
RUN_FILES = frozenset(
    {
        "timeseries.csv",
        "timeseries.parquet",
        "indicators.csv",
        "states.npz",
        "summary.json",
        "cables.csv",
        "modes.csv",
        "mode_shapes.png",
        "metrics.png",
        "rotation.png",
        "translation.png",
        "towers.png",
        "cable_forces.png",
    }
)

_active: dict = {"writer": None}


def file_done(path: str | Path) -> None:
    """Called by the writers after each file is complete: recorded, and a Ctrl-C held meanwhile is raised now
    (:class:`~arecibo_casadi.infra.interrupt.WriteInterrupted`, naming the complete files)."""
    writer = _active["writer"]
    if writer is not None:
        writer.done(Path(path))


class RunFolder:
    """A command's ``--out`` folder while it is written.

    A Ctrl-C is held until the file being written is complete (:func:`file_done`), then raised as
    :class:`~arecibo_casadi.infra.interrupt.WriteInterrupted` with the complete files named. On success the files of an
    earlier run that this one did not write again (``timeseries.csv`` beside a new ``timeseries.parquet``) are
    removed, the manifest is written, and one line on ``stream`` says what was written and removed.
    """

    def __init__(self, folder: str | Path, what: str, *, stream=None, quiet: bool = False):
        self.folder = Path(folder)
        self.what = what
        self.quiet = quiet
        self.stream = stream if stream is not None else sys.stderr
        self.written: list[str] = []
        self.removed: list[str] = []
        self._interrupted = False

    def done(self, path: Path) -> None:
        name = Path(path).name  # the commands write flat folders
        if name not in self.written:
            self.written.append(name)
        if self._interrupted:
            from arecibo_casadi.infra.interrupt import WriteInterrupted

            raise WriteInterrupted(self.folder, self.written)

    def _handler(self, signum, frame):
        self._interrupted = True

    def __enter__(self):
        import signal
        import threading

        self._previous = None
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handler)
        # what was there before (name -> mtime): a file that is new or changed was written by this run; an mtime
        # against the clock would miss files, since file times are kept at a coarser tick than time.time_ns()
        self._before = {p.name: p.stat().st_mtime_ns for p in self.folder.iterdir() if p.is_file()}
        _active["writer"] = self
        return self

    def __exit__(self, exc_type, exc, tb):
        import signal

        _active["writer"] = None
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
        if exc_type is None and self._interrupted:
            from arecibo_casadi.infra.interrupt import WriteInterrupted

            raise WriteInterrupted(self.folder, self.written)
        if exc_type is None:
            self._finish()
        return False

    def _finish(self) -> None:
        manifest = self.folder / RUN_MANIFEST
        try:
            previous = set(json.loads(manifest.read_text())["files"])
        except (OSError, ValueError, KeyError, TypeError):
            previous = set()
        # files the writers did not announce, but changed while they ran, are theirs too
        for p in self.folder.iterdir():
            if p.is_file() and p.name != RUN_MANIFEST and self._before.get(p.name) != p.stat().st_mtime_ns:
                if p.name not in self.written:
                    self.written.append(p.name)
        for name in sorted((previous | RUN_FILES) - set(self.written)):
            target = self.folder / name
            if target.is_file():
                target.unlink()
                self.removed.append(name)
        manifest.write_text(json.dumps({"command": self.what, "files": sorted(self.written)}, indent=1))
        line = f"arecibo: wrote {len(self.written)} file(s) in {self.folder}: " + ", ".join(sorted(self.written))
        if self.removed:
            line += "; removed stale: " + ", ".join(self.removed)
        if not self.quiet:
            print(line, file=self.stream)


def fallback_dir(prefix: str) -> Path:
    """A fresh folder in the system's temporary directory for results whose own folder failed."""
    return Path(tempfile.mkdtemp(prefix=f"arecibo-{prefix}-"))


class ReportFolder:
    """The files one study writes into ``folder``, and the stale ones of its previous run.

    Use as a context manager around the study; on success it removes the files that the previous run of
    ``name`` wrote there and this one did not (only those: other studies' files are left alone), writes the
    manifest, and prints what it wrote and replaced. On failure it changes nothing.

    What a study wrote is told by the files that changed while it ran, so two studies writing into one folder at
    once would claim each other's files (and stamp each other's reports). A lock file (``.study.lock``, holding
    the writer's process id) refuses a second writer with a ConfigError (exit 2) before it runs; a lock left by
    a process that died is taken over.
    """

    LOCK = ".study.lock"

    def __init__(self, folder: Path, name: str, command: str, *, stream=None, script: str | None = None):
        self.folder = Path(folder)
        self.name = name
        self.command = command
        #: the script outside the package that generated the report (studies/, benchmarks/), whose own text the
        #: manifest fingerprints too (issue 38 item 14: a changed script left its report "fresh")
        self.script = script
        self.stream = stream if stream is not None else sys.stdout
        self.manifest = self.folder / f".{name}.manifest.json"
        self.written: list[str] = []
        self.removed: list[str] = []
        self.replaced: list[str] = []

    def _files(self) -> dict[str, int]:
        return {
            p.relative_to(self.folder).as_posix(): p.stat().st_mtime_ns
            for p in self.folder.rglob("*")
            if p.is_file() and not p.name.endswith(".manifest.json") and p.name != self.LOCK
        }

    def previous(self) -> list[str]:
        try:
            return list(json.loads(self.manifest.read_text())["files"])
        except (OSError, ValueError, KeyError, TypeError):
            return []

    def _lock(self) -> None:
        path = self.folder / self.LOCK
        for _ in range(2):
            try:
                fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                try:
                    pid, holder = path.read_text().split(maxsplit=1)
                    pid = int(pid)
                except (OSError, ValueError):
                    pid, holder = -1, "?"
                if pid == os.getpid():  # this process already writes here (a study run inside another)
                    self._owns_lock = False
                    return
                if pid > 0 and pid_alive(pid):
                    raise ConfigError(
                        "--out",
                        str(self.folder),
                        f"a folder no other study is writing into: {holder.strip()} (process {pid}) is; run the "
                        "studies one after another, or give each its own --out",
                    ) from None
                path.unlink(missing_ok=True)  # left by a process that died
                continue
            with os.fdopen(fd, "w") as fh:
                fh.write(f"{os.getpid()} {self.name}\n")
            self._owns_lock = True
            return
        raise ConfigError("--out", str(self.folder), "a folder whose study lock can be taken")

    def _unlock(self) -> None:
        if getattr(self, "_owns_lock", False):
            (self.folder / self.LOCK).unlink(missing_ok=True)
            self._owns_lock = False

    def __enter__(self):
        self._lock()
        self._before = self._files()
        self._started = time.time()
        return self

    def __exit__(self, exc_type, exc, tb):
        try:
            return self._finish(exc_type)
        finally:
            self._unlock()

    def _finish(self, exc_type):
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
        from arecibo_casadi.infra.provenance import code_fingerprint, library_versions

        finished = datetime.now(timezone.utc).isoformat(timespec="seconds")
        versions = library_versions()
        stamp = (
            f"_Generated by `{self.command}` on {finished} from code {code_fingerprint()} "
            f"(arecibo_casadi {versions['arecibo_casadi']}, casadi {versions['casadi']}); "
            "`arecibo study status` says whether the committed code still produces it._"
        )
        for rel in self.written:
            if rel.endswith(".md"):
                _stamp_report(self.folder / rel, stamp)
        self.manifest.write_text(
            json.dumps(
                {
                    "study": self.name,
                    "command": self.command,
                    "code_fingerprint": code_fingerprint(),
                    **(
                        {"script": self.script, "script_fingerprint": file_fingerprint(self.script)}
                        if self.script
                        else {}
                    ),
                    "finished": finished,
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


STAMP_PREFIX = "_Generated by `arecibo study"


def _stamp_report(path: Path, stamp: str) -> None:
    """Put the provenance line under the report's title (replacing an older one)."""
    lines = [ln for ln in path.read_text().splitlines() if not ln.startswith(STAMP_PREFIX)]
    at = 1 if lines and lines[0].startswith("#") else 0
    lines[at:at] = ["", stamp] if at else [stamp, ""]
    path.write_text("\n".join(lines) + "\n")


def file_fingerprint(path) -> str | None:
    """sha256 (16 hex digits) of a file's bytes; None where it cannot be read."""
    import hashlib

    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
    except OSError:
        return None


def study_status(folder: Path, names) -> list[dict]:
    """Per study: ``fresh`` (its manifest's code fingerprint is the current code's, its files exist, and a report
    of a script under ``studies/`` or ``benchmarks/`` was made by that script as it is now),
    ``stale`` (older code, or files missing) or ``stale (no manifest)`` (never regenerated with provenance).

    ``names`` first, then every other writer with a manifest in ``folder`` (the scripts under ``studies/`` and
    ``benchmarks/`` write their reports through :class:`ReportFolder` too)."""
    from arecibo_casadi.infra.provenance import code_fingerprint

    current = code_fingerprint()
    rows = []
    names = list(names)
    others = sorted(p.name[1 : -len(".manifest.json")] for p in Path(folder).glob(".*.manifest.json"))
    for name in names + [n for n in others if n not in names]:
        manifest = Path(folder) / f".{name}.manifest.json"
        try:
            data = json.loads(manifest.read_text())
        except (OSError, ValueError):
            rows.append({"study": name, "status": "stale (no manifest)", "code": "", "finished": "", "missing": ""})
            continue
        missing = [f for f in data.get("files", []) if not (Path(folder) / f).is_file()]
        fresh = data.get("code_fingerprint") == current and not missing
        if data.get("script"):  # a script outside the package: its own text too (read from the repository root)
            fresh = fresh and data.get("script_fingerprint") == file_fingerprint(data["script"])
        rows.append(
            {
                "study": name,
                "status": "fresh" if fresh else "stale",
                "code": data.get("code_fingerprint", ""),
                "finished": data.get("finished", ""),
                "missing": ", ".join(missing),
            }
        )
    return rows


__all__ = [
    "RunFolder",
    "ReportFolder",
    "file_done",
    "ensure_writable_dir",
    "fallback_dir",
    "study_status",
    "write_report",
]
