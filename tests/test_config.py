"""Configuration: presets, validation (field named, valid range stated), dotted replace."""

import math

import pytest

from arecibo_casadi import ConfigError, SteadyWind, get_preset, original, plasma_rope, upgraded
from arecibo_casadi.cli import main


def test_presets_construct_and_differ_as_the_thesis_says():
    o, u, pr = original(), upgraded(), plasma_rope()
    assert u.platform.mass_kg == 815_000 and u.aero.gregorian and not o.aero.gregorian
    # eq. 6.12: 4 x 3 in + 2 x 3.25 in mainstays per tower
    assert u.cables.area_m2 == pytest.approx(0.0289, rel=2e-3)
    # table 7.1 test 73: six 2 in plasma ropes per tower (A_eff = 0.01216 m^2)
    assert pr.cables.area_m2 == pytest.approx(0.01216, rel=1e-3)
    assert get_preset("original") == o


@pytest.mark.parametrize(
    "changes, field",
    [
        ({"platform.mass_kg": -1.0}, "platform.mass_kg"),
        ({"platform.mass_kg": math.nan}, "platform.mass_kg"),
        ({"platform.attach_radius_m": 250.0}, "platform.attach_radius_m"),
        ({"platform.attach_radius_m": 0.0}, "platform.attach_radius_m"),
        ({"n_elements": 0}, "n_elements"),
        ({"n_elements": 2.5}, "n_elements"),
        ({"cables.n_per_tower": 0}, "cables.n_per_tower"),
        ({"towers.n_backstay": -1}, "towers.n_backstay"),
        ({"towers.k_eff_n_per_m": -5.0}, "towers.k_eff_n_per_m"),
        ({"tower_radius_m": -3.0}, "tower_radius_m"),
        ({"tower_radius_m": 30.0}, "platform.attach_radius_m"),
        ({"cables.youngs_modulus_pa": 0.0}, "cables.youngs_modulus_pa"),
        ({"cables.damping_ratio": 2.0}, "cables.damping_ratio"),
        ({"aero.cable_drag_law": "magic"}, "aero.cable_drag_law"),
        ({"tower_top_model": "guess"}, "tower_top_model"),
        ({"towers.tangential": "floppy"}, "towers.tangential"),
        ({"platform.cm_below_attachment_m": 500.0}, "platform.cm_below_attachment_m"),
        ({"platform.cm_below_attachment_m": math.nan}, "platform.cm_below_attachment_m"),
        ({"platform.no_such_field": 1}, "platform.no_such_field"),
        ({"instruments.dome_zenith_deg": 25.0}, "instruments.dome_zenith_deg"),
        ({"instruments.carriage_zenith_deg": -1.0}, "instruments.carriage_zenith_deg"),
        ({"instruments.azimuth_deg": math.inf}, "instruments.azimuth_deg"),
        ({"instruments.dome_mass_kg": -5.0}, "instruments.dome_mass_kg"),
        ({"instruments.dome_mass_kg": 600e3}, "instruments.dome_mass_kg"),  # the instruments are parts of 550 t
        ({"instruments.rail_radius_m": 0.0}, "instruments.rail_radius_m"),
        ({"instruments.gregorian_drag_at": "arm"}, "instruments.gregorian_drag_at"),
    ],
)
def test_bad_input_names_the_field_and_range(changes, field):
    with pytest.raises(ConfigError) as info:
        original().replace(**changes)
    assert info.value.field == field
    assert "must be" in str(info.value) and field in str(info.value)


def test_bad_wind_is_rejected():
    with pytest.raises(ConfigError, match="wind.speed_m_s"):
        SteadyWind(speed_m_s=-1.0)
    with pytest.raises(ConfigError, match="preset"):
        get_preset("nonesuch")


def test_cli_bad_input_exits_2_and_names_field(capsys):
    assert main(["equilibrium", "--attach-radius", "300"]) == 2
    err = capsys.readouterr().err
    assert "platform.attach_radius_m" in err and "tower_radius_m" in err


def test_inertia_scales_with_mass_and_override_is_kept():
    from arecibo_casadi.model.geometry import derive

    base = derive(original()).platform_inertia_kg_m2
    heavy = derive(original().replace(**{"platform.mass_kg": 1_100_000.0})).platform_inertia_kg_m2
    assert heavy == pytest.approx(tuple(2 * v for v in base), rel=1e-12)
    fixed = derive(original().replace(**{"platform.inertia_kg_m2": (1.0, 2.0, 3.0)})).platform_inertia_kg_m2
    assert fixed == (1.0, 2.0, 3.0)


def test_a_changed_configuration_does_not_claim_the_preset_name():
    from arecibo_casadi import original, upgraded

    base = original()
    assert base.replace().name == "original"
    assert base.replace(**{"platform.mass_kg": base.platform.mass_kg}).name == "original"  # no change, no new name
    heavy = base.replace(**{"platform.mass_kg": 6e5})
    assert heavy.name == "original (modified)" and heavy.base_name == "original"
    assert heavy.replace(**{"platform.mass_kg": 7e5}).name == "original (modified)"
    assert upgraded().name == "upgraded"  # a preset names itself


def test_to_dict_is_strict_json_and_reloads_exactly():
    import json
    import math

    from arecibo_casadi import AreciboConfig, original, plasma_rope, upgraded

    rigid = original().replace(**{"towers.k_eff_n_per_m": math.inf, "platform.inertia_kg_m2": (1e8, 1e8, 2e8)})
    for cfg in (original(), upgraded(), plasma_rope(), rigid):
        text = cfg.to_json()
        assert "Infinity" not in text and "NaN" not in text
        again = AreciboConfig.from_dict(json.loads(text))
        assert again == cfg and again.fingerprint() == cfg.fingerprint()
    assert json.loads(rigid.to_json())["towers"]["rigid"] is True
    with pytest.raises(ConfigError, match="platform.mas_kg"):
        AreciboConfig.from_dict({"platform": {"mas_kg": 1.0}})


def test_one_front_door_gives_one_configuration_from_flags_files_tables_and_json(tmp_path):
    """The same changes through a flag, a TOML file, a case table's cells and JSON make one configuration
    (config.files.from_dotted behind all four)."""
    import json

    import pandas as pd

    from arecibo_casadi.cli import build_parser, config_from_args
    from arecibo_casadi.config.files import from_dotted
    from arecibo_casadi.sweep import _config, case_spec

    base = original()
    want = base.replace(
        **{"towers.k_eff_n_per_m": math.inf, "n_elements": 4, "network.removed": ("T3:main:1", "T2:main:1")}
    )
    # a flag
    args = build_parser().parse_args(
        [
            "equilibrium",
            "--keff",
            "rigid",
            "--elements",
            "4",
            "--remove-cables",
            "T3:main:1",
            "--remove-cables",
            "T2:main:1",
        ]
    )
    assert config_from_args(args) == want
    # a file: a rigid tower and a list
    path = tmp_path / "c.toml"
    path.write_text(
        'preset = "original"\nn_elements = 4\n[towers]\nrigid = true\n[network]\nremoved = ["T3:main:1", "T2:main:1"]\n'
    )
    args = build_parser().parse_args(["equilibrium", "--config", str(path)])
    assert config_from_args(args) == want
    # a case table: a float count, a stiffness of 1e20 (rigid) and removals in one cell
    row = pd.DataFrame(
        [
            {
                "preset": "original",
                "n_elements": 4.0,
                "towers.k_eff_n_per_m": 1e20,
                "network.removed": "T3:main:1; T2:main:1",
            }
        ]
    ).to_dict(orient="records")[0]
    assert _config(case_spec(row)) == want
    # JSON
    text = json.dumps({"n_elements": 4, "towers.rigid": True, "network.removed": ["T3:main:1", "T2:main:1"]})
    assert from_dotted(base, json.loads(text)) == want


def test_every_integer_field_takes_a_whole_float_from_a_table():
    """A case table's numbers are floats: every field annotated int takes 3.0 as 3 (network.tiedowns_per_corner
    was missing from the sweep's hand-written list)."""
    from arecibo_casadi.config.fields import integer_fields
    from arecibo_casadi.config.files import from_dotted

    assert "network.tiedowns_per_corner" in integer_fields()
    cfg = from_dotted(get_preset("upgraded"), {"network.tiedowns_per_corner": 2.0})
    assert cfg.network.tiedowns_per_corner == 2 and isinstance(cfg.network.tiedowns_per_corner, int)
    with pytest.raises(ConfigError, match="platform.mas_kg"):
        from_dotted(original(), {"platform.mas_kg": 1.0})


def _changed_in_every_section():
    """A preset with one field changed in every section (read off the dataclasses, so a new section is covered)."""
    import dataclasses

    from arecibo_casadi.config.fields import sections

    config = get_preset("as_observed_2020")
    changed = {}
    for head, cls in sections().items():
        sub = getattr(config, head)
        for f in dataclasses.fields(cls):
            value = getattr(sub, f.name)
            if isinstance(value, float) and not isinstance(value, bool) and math.isfinite(value) and value > 0:
                try:
                    candidate = config.replace(**{f"{head}.{f.name}": value * 0.97})
                except ConfigError:
                    continue
                config = candidate
                changed[head] = f.name
                break
    assert set(changed) == set(sections()), changed
    return config, changed


def test_every_section_survives_toml_json_and_config_show(tmp_path, capsys):
    """Issue 34 item 5: a configuration written by any writer (TOML, JSON, ``config show``; ``calibrate --out`` writes
    ``to_toml``) reads back exactly,
    with a field changed in every section (``[instruments]`` was lost before: a fitted dome read back as 0 kg)."""
    import json

    from arecibo_casadi.config.fields import AreciboConfig
    from arecibo_casadi.config.files import load_config_file, to_toml

    config, changed = _changed_in_every_section()
    assert "instruments" in changed
    (tmp_path / "c.toml").write_text(to_toml(config))
    assert load_config_file(tmp_path / "c.toml")[0] == config
    (tmp_path / "c.json").write_text(config.to_json())
    assert load_config_file(tmp_path / "c.json")[0] == config
    assert AreciboConfig.from_dict(json.loads(config.to_json())) == config
    for fmt in ("toml", "json"):
        assert main(["config", "show", "--config", str(tmp_path / "c.toml"), "--format", fmt]) == 0
        (tmp_path / f"shown.{fmt}").write_text(capsys.readouterr().out)
        assert load_config_file(tmp_path / f"shown.{fmt}")[0] == config, fmt


def test_a_whole_configuration_missing_a_section_is_refused(tmp_path):
    """A whole file (it has ``name``) without a section was written by a writer that lost it: refused, not read
    with that section's defaults."""
    from arecibo_casadi.config.files import load_config_file, to_toml

    config, _ = _changed_in_every_section()
    text = to_toml(config)
    head, _, rest = text.partition("\n[instruments]\n")
    tail = rest.split("\n[", 1)
    (tmp_path / "old.toml").write_text(head + ("\n[" + tail[1] if len(tail) > 1 else "\n"))
    with pytest.raises(ConfigError, match=r"\[instruments\] missing"):
        load_config_file(tmp_path / "old.toml")
