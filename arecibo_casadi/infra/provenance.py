"""What produced a result: the resolved configuration, a fingerprint of the code, library versions; strict JSON.

Every JSON output of the CLI and every saved ``summary.json`` carries
:func:`provenance` of its configuration, so ``arecibo equilibrium
--platform-mass 1e6 --json`` can be told from the preset, and a result can be
traced to the code that computed it. :func:`dumps` is the one JSON encoder:
strict JSON (no ``NaN`` or ``Infinity``; a non-finite number becomes ``null``).
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from pathlib import Path

import numpy as np

from arecibo_casadi.config.fields import AreciboConfig, flatten

PACKAGE_DIR = Path(__file__).resolve().parent.parent  # arecibo_casadi/, every subpackage included
#: the package's version (``arecibo_casadi.__version__`` is this)
VERSION = "0.1.0"


@functools.lru_cache(maxsize=4)
def code_fingerprint(package_dir: Path = PACKAGE_DIR) -> str:
    """sha256 (16 hex digits) of every source of the package (Python, and the C of the compiled solver loop): it
    changes with any change to the code.

    The model, the solvers and the studies are all in the package, so one fingerprint covers whatever computed a
    result (a cached case, a report).
    """
    h = hashlib.sha256()
    sources = [*Path(package_dir).rglob("*.py"), *Path(package_dir).rglob("*.c")]
    for path in sorted(sources, key=lambda q: q.relative_to(package_dir).as_posix()):
        h.update(path.relative_to(package_dir).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


def installed_version(name: str) -> str:
    """The installed version of the distribution ``name``, read from its metadata without importing it.

    The ``Version:`` line of the ``METADATA`` in the ``*.dist-info`` folder beside the package, which is what
    ``importlib.metadata.version`` reads; that function scans every distribution on the path first (0.03-0.07 s
    here, a tenth of a warm ``arecibo equilibrium``), so it is used only where the folder is not beside the package.
    """
    import importlib.util

    spec = importlib.util.find_spec(name)
    if spec is not None and spec.origin is not None:
        root = Path(spec.origin).parent.parent
        for info in sorted(root.glob(f"{name}-*.dist-info")):
            meta = info / "METADATA"
            if meta.is_file():
                with meta.open(encoding="utf-8") as f:
                    for line in f:
                        if line.startswith("Version:"):
                            return line.split(":", 1)[1].strip()
                        if not line.strip():
                            break  # the headers end at the first blank line
    from importlib.metadata import version

    return version(name)


@functools.lru_cache(maxsize=1)
def library_versions() -> dict:
    """The versions of the libraries a result depends on.

    scipy's and pandas's are read from their installed metadata rather than by importing them: an import costs
    up to 0.4 s, which a command that uses neither (``arecibo equilibrium``) would pay only to record them.
    """
    import casadi

    return {
        "arecibo_casadi": VERSION,
        "casadi": casadi.__version__,
        "numpy": np.__version__,
        "scipy": installed_version("scipy"),
        "pandas": installed_version("pandas"),
    }


def overrides(config: AreciboConfig) -> dict:
    """The fields (dotted names) in which ``config`` differs from the preset it was made from."""
    from arecibo_casadi.config.presets import PRESETS

    base_name = config.base_name
    if base_name not in PRESETS:
        return flatten({k: v for k, v in config.to_dict().items() if k != "name"})
    base = flatten(PRESETS[base_name]().to_dict())
    mine = flatten(config.to_dict())
    return {k: v for k, v in mine.items() if k != "name" and base.get(k) != v}


def provenance(config: AreciboConfig, **settings) -> dict:
    """The ``provenance`` block of a result: configuration (every field), its hash, overrides, code and versions.

    ``settings`` (solver options, run settings) are recorded beside them.
    """
    return {
        "config_name": config.name,
        "config_hash": config.fingerprint(),
        "overrides": overrides(config),
        "config": config.to_dict(),
        "code_fingerprint": code_fingerprint(),
        "versions": library_versions(),
        **({"settings": settings} if settings else {}),
    }


def jsonable(obj):
    """Plain JSON values: numpy scalars and arrays as numbers and lists, non-finite floats as None."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def dumps(obj, **kwargs) -> str:
    """Strict JSON of ``obj`` (see :func:`jsonable`)."""
    return json.dumps(jsonable(obj), allow_nan=False, **kwargs)
