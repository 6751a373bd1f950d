"""Configuration files: TOML or JSON, a preset plus any fields by their dotted names (issue 17).

Three forms are read, by what the file holds:

* a partial file (what a user writes): ``preset = "original"`` and top-level fields (``n_elements = 8``), and
  tables whose name is the dotted prefix (``[platform]`` with ``mass_kg = 623000.0`` sets ``platform.mass_kg``);
  dotted keys (``"platform.mass_kg" = 623000.0``) work too. SI units, the field names carry them. ``towers.rigid =
  true`` is a rigid tower; ``network.removed = ["T3:aux:1"]`` a list.
* a full configuration (``arecibo config show --format json`` or ``toml``): every field, read back exactly;
* the ``summary.json`` of any run (its ``provenance.config``), read back exactly.

Unknown keys are refused with the closest valid names, as the flags are; every value is validated by the
configuration dataclasses before any graph is built.
"""

from __future__ import annotations

import difflib
import json
import math
from pathlib import Path

import tomllib

from arecibo_casadi.config.fields import (
    AreciboConfig,
    TowerGeometry,
    config_columns,
    flatten,
    integer_fields,
    sections,
)
from arecibo_casadi.errors import ConfigError


def field_keys() -> list[str]:
    """Every dotted name :func:`from_dotted` sets (the configuration's fields, and ``towers.rigid``)."""
    return sorted(set(config_columns()) | {"towers.rigid"})


def valid_keys() -> list[str]:
    """Every dotted name a file may set (the fields, and ``preset``)."""
    return sorted(set(field_keys()) | {"preset"})


def _read(path: Path) -> dict:
    from arecibo_casadi.infra.paths import readable_file

    readable_file("--config", path, "TOML or JSON file")
    text = path.read_bytes()
    try:
        if path.suffix.lower() == ".json":
            return json.loads(text)
        return tomllib.loads(text.decode())
    except (tomllib.TOMLDecodeError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        kind = "JSON" if path.suffix.lower() == ".json" else "TOML"
        raise ConfigError("--config", str(path), f"a valid {kind} file ({exc})") from None


def _is_full(data: dict) -> bool:
    """A whole configuration (``config show``, ``calibrate --out``) names itself; a user's partial file cannot
    (``name`` follows from the preset and the changes), so ``name`` tells the two apart."""
    return "name" in data


def _check_full(data: dict, path: Path) -> None:
    """A whole configuration has every section: one lacking a section was written by a writer that lost it (before
    issue 34 the writers omitted ``[instruments]``), and reading it with that section's defaults would silently
    change the telescope (a fitted dome weighing 0 kg)."""
    missing = [s for s in sections() if not isinstance(data.get(s), dict)]
    if missing:
        raise ConfigError(
            "--config",
            str(path),
            f"a whole configuration with every section; [{'], ['.join(missing)}] missing (write it again with "
            "`arecibo config show --format toml`, or make the file a partial one: `preset = ...` and no `name`)",
        )


def load_config_file(path: str | Path) -> tuple[AreciboConfig | None, str | None, dict]:
    """(full configuration or None, preset name or None, dotted overrides) of the file at ``path``.

    The overrides are checked by :func:`check_keys` and normalised as :func:`from_dotted` takes them.
    """
    path = Path(path)
    data = _read(path)
    if not isinstance(data, dict):
        raise ConfigError("--config", str(path), "a table of configuration fields")
    if isinstance(data.get("provenance"), dict) and isinstance(data["provenance"].get("config"), dict):
        return AreciboConfig.from_dict(data["provenance"]["config"]), None, {}
    if _is_full(data):
        _check_full(data, path)
        return AreciboConfig.from_dict(data), None, {}
    preset = data.pop("preset", None)
    if preset is not None and not isinstance(preset, str):
        raise ConfigError("preset", preset, "a preset name")
    dotted = flatten(data)
    check_keys(dotted, where=f"--config {path.name}: ")
    return None, preset, normalise(dotted)


def check_keys(mapping, *, where: str = "", valid: list[str] | None = None) -> None:
    """Refuse a dotted name not in ``valid`` (default: :func:`valid_keys`), with the closest valid names."""
    valid = valid_keys() if valid is None else valid
    for key in mapping:
        if key not in valid:
            close = difflib.get_close_matches(str(key), valid, n=3, cutoff=0.6)
            hint = f"did you mean {', '.join(close)}? " if close else ""
            raise ConfigError(f"{where}{key}", key, f"a configuration field ({hint}see `arecibo config show`)")


#: a tower stiffness at or above this means rigid where the text cannot say infinity (JSON, a table cell)
RIGID_FROM_N_PER_M = 1e19


def normalise(mapping) -> dict:
    """Values by dotted name as they come from text (TOML, JSON, a table cell, a flag), as
    :meth:`AreciboConfig.replace` takes them.

    ``towers.rigid = true`` and a stiffness of 1e19 N/m or more are a rigid tower; whole-number floats of integer
    fields are ints; lists are tuples; ``network.removed`` may be one string of removals separated by spaces or
    ``;`` (a table cell: ``"T3:aux:1; T3:main:1"``); ``towers.geometry`` entries may be tables of their fields.
    """
    out = dict(mapping)
    if out.pop("towers.rigid", None) is True:
        out["towers.k_eff_n_per_m"] = math.inf
    k = out.get("towers.k_eff_n_per_m")
    if isinstance(k, (int, float)) and not isinstance(k, bool) and k >= RIGID_FROM_N_PER_M:
        out["towers.k_eff_n_per_m"] = math.inf
    for key in integer_fields() & set(out):
        value = out[key]
        if isinstance(value, float) and value.is_integer():
            out[key] = int(value)
    removed = out.get("network.removed")
    if isinstance(removed, str):
        out["network.removed"] = tuple(part for part in removed.replace(";", " ").split() if part)
    for key in ("network.removed", "platform.inertia_kg_m2"):
        if isinstance(out.get(key), list):
            out[key] = tuple(out[key])
    removed = out.get("network.removed")
    if isinstance(removed, tuple):
        twice = sorted({r for r in removed if removed.count(r) > 1})
        if twice:  # issue 38 item 4: a name given twice removed a second cable without a word (the model's own
            # cascade adds a removal per break, through replace(), and is not text)
            raise ConfigError(
                "network.removed", twice[0], "each removal once (two cables of a kind: a count, T3:main:2)"
            )
    if isinstance(out.get("network.length_overrides"), (list, tuple)):
        out["network.length_overrides"] = tuple(tuple(x) for x in out["network.length_overrides"])
    if isinstance(out.get("towers.geometry"), (list, tuple)):
        out["towers.geometry"] = tuple(
            g if isinstance(g, TowerGeometry) else TowerGeometry(**g) for g in out["towers.geometry"]
        )
    return out


def from_dotted(base: AreciboConfig, mapping, *, where: str = "") -> AreciboConfig:
    """``base`` with the fields of ``mapping`` set by their dotted names (``{"platform.mass_kg": 623000.0}``).

    The one way text becomes a configuration: the CLI's flags, the ``--config`` files, the sweep's case tables and
    JSON all come through here, so a value means the same in each (see :func:`normalise`). An unknown name is a
    ConfigError with the closest valid ones (``where`` prefixes the field it names); every value is validated by the
    configuration dataclasses before any graph is built.
    """
    if not mapping:
        return base
    check_keys(mapping, where=where, valid=field_keys())
    return base.replace(**normalise(mapping))


def to_toml(config: AreciboConfig) -> str:
    """The fully resolved configuration as TOML (every field; units in the names); :func:`load_config_file` reads it."""
    d = config.to_dict()
    lines = [
        f"# arecibo_casadi configuration {config.name!r} (config {config.fingerprint()}); SI units, in the names",
        f"name = {_toml_value(d['name'])}",
    ]
    for key, value in d.items():
        if key == "name" or isinstance(value, dict):
            continue
        lines.append(f"{key} = {_toml_value(value)}")
    for section in sections():
        lines += ["", f"[{section}]"]
        for key, value in d[section].items():
            if key == "geometry" or value is None:  # TOML has no null: an absent optional field is None
                continue
            lines.append(f"{key} = {_toml_value(value)}")
        if section == "towers":
            for g in d["towers"]["geometry"]:
                lines += ["", "[[towers.geometry]]"] + [f"{k} = {_toml_value(v)}" for k, v in g.items()]
    return "\n".join(lines) + "\n"


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(float(value)) if isinstance(value, float) else str(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(type(value))
