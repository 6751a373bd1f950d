"""The on-disk cache of built Functions: a hit is the same graph, other code is a miss, a bad entry is rebuilt."""

import numpy as np
import pytest

from arecibo_casadi import original
from arecibo_casadi.infra import fncache
from arecibo_casadi.model import assemble
from arecibo_casadi.model.assemble import SYSTEM_FUNCTIONS, _build_system, structure_of


@pytest.fixture
def store(tmp_path, monkeypatch):
    monkeypatch.setenv("ARECIBO_FUNCTION_CACHE_DIR", str(tmp_path / "functions"))
    monkeypatch.setenv("ARECIBO_FUNCTION_CACHE", "on")
    assemble.build_system.cache_clear()
    yield tmp_path / "functions"
    assemble.build_system.cache_clear()


def _evaluate(system, seed=0):
    rng = np.random.default_rng(seed)
    structure = system.structure
    from arecibo_casadi.equilibrium import model_parameters

    p = model_parameters(original())
    x = rng.normal(size=structure.state_layout.nx)
    w = rng.normal(size=3)
    return np.asarray(system.rhs(x, w, p)).ravel(), np.asarray(system.outputs(x, w, p)[2]).ravel()


def test_a_hit_is_the_same_graph_bit_for_bit(store):
    structure = structure_of(original())
    built = assemble.build_system(structure)  # a miss: built and stored
    assert len(fncache.entries()) == 1
    assemble.build_system.cache_clear()
    loaded = assemble.build_system(structure)  # a hit: read back
    assert loaded is not built
    for a, b in zip(_evaluate(built), _evaluate(loaded), strict=True):
        np.testing.assert_array_equal(a, b)
    fresh = _build_system(structure)
    for a, b in zip(_evaluate(fresh), _evaluate(loaded), strict=True):
        np.testing.assert_array_equal(a, b)
    for name in SYSTEM_FUNCTIONS:
        assert getattr(loaded, name).name() == getattr(fresh, name).name()


def test_other_code_is_a_miss_and_its_entries_are_removed(store, monkeypatch):
    structure = structure_of(original())
    assemble.build_system(structure)
    (first,) = fncache.entries()
    monkeypatch.setattr(fncache, "_fingerprint", lambda: "0123456789abcdef")  # as if a model file had changed
    assert fncache.load("system", repr(structure)) is None
    assemble.build_system.cache_clear()
    assemble.build_system(structure)
    (second,) = fncache.entries()
    assert second.name.startswith("0123456789abcdef-") and not first.exists()


def test_another_structure_is_another_entry(store):
    assemble.build_system(structure_of(original()))
    assemble.build_system(structure_of(original().replace(n_elements=6)))
    assert len(fncache.entries()) == 2


def test_a_corrupt_entry_is_removed_and_rebuilt(store):
    structure = structure_of(original())
    assemble.build_system(structure)
    (entry,) = fncache.entries()
    entry.write_text('{"functions": ["not a function"], "description": ' + repr(repr(structure)).replace("'", '"'))
    assert fncache.load("system", repr(structure)) is None
    assert not entry.exists()
    assemble.build_system.cache_clear()
    assemble.build_system(structure)
    assert fncache.load("system", repr(structure)) is not None


def test_off_switch(store, monkeypatch):
    monkeypatch.setenv("ARECIBO_FUNCTION_CACHE", "off")
    assemble.build_system(structure_of(original()))
    assert fncache.entries() == []
