"""Paths that users give: one check for every argument that names a file or a folder (issue 38 item 3).

Each names the argument, the path and what is wrong with it (there is none, it is a folder where a file is meant or
a file where a folder is meant, it cannot be read) in one line, as a ConfigError: exit 2, before anything is built
or created.
"""

from __future__ import annotations

import os
from pathlib import Path

from arecibo_casadi.errors import ConfigError


def readable_file(argument: str, path, what: str) -> Path:
    """``path`` as a Path if it is a file this process can read; ConfigError naming ``argument`` otherwise.

    ``what`` says which file is meant (``"TOML or JSON file"``): the message reads "must be an existing {what}".
    """
    p = Path(path)
    if p.is_dir():
        raise ConfigError(argument, str(p), f"an existing {what} (this is a folder)")
    if not p.exists():
        raise ConfigError(argument, str(p), f"an existing {what} (there is none)")
    if not p.is_file():
        raise ConfigError(argument, str(p), f"an existing {what} (this is not a regular file)")
    if not os.access(p, os.R_OK):
        raise ConfigError(argument, str(p), f"a readable {what} (permission denied)")
    return p


def existing_folder(argument: str, path, what: str = "folder") -> Path:
    """``path`` as a Path if it is an existing folder; ConfigError naming ``argument`` otherwise (a plain file, or
    nothing there)."""
    p = Path(path)
    if p.is_file():
        raise ConfigError(argument, str(p), f"an existing {what} (this is a file)")
    if not p.is_dir():
        raise ConfigError(argument, str(p), f"an existing {what} (there is none)")
    return p


def folder_or_nothing(argument: str, path, what: str = "folder") -> Path:
    """``path`` as a Path if it is a folder or nothing yet (a store made on first use); ConfigError if it is a file."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ConfigError(argument, str(p), f"a {what} (this is a file)")
    return p
