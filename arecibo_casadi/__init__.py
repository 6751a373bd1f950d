"""arecibo_casadi: the Arecibo cable-suspended platform (thesis "Dynamics of the Arecibo Radio Telescope", chapters
2-7) built once as a CasADi graph.

Pipeline: configuration (:mod:`.config`, :mod:`.presets`) -> derived numbers (:mod:`.geometry`) -> one symbolic
system (:mod:`.model.assemble`) -> solvers (:mod:`.equilibrium`, :mod:`.modal`, :mod:`.simulate`,
:mod:`.failure`, :mod:`.optimise`, :mod:`.sweep`) -> results and CLI.

The names a user needs are here::

    import arecibo_casadi as ac
    eq = ac.solve_equilibrium(ac.upgraded(), ac.SteadyWind(speed_m_s=10.0))
    run = ac.simulate(ac.original(), ac.SteadyWind(speed_m_s=10.0), 70.0)
    run.save("run"); again = ac.load_simulation("run")

The other solvers are imported when first used, so ``import arecibo_casadi`` stays light.
"""

import sys
import types

from arecibo_casadi.config.fields import (
    AeroConfig,
    AreciboConfig,
    CableConfig,
    InstrumentsConfig,
    NetworkConfig,
    PlatformConfig,
    TowerConfig,
)
from arecibo_casadi.config.presets import PRESETS, get_preset, original, plasma_rope, upgraded, upgraded_as_built
from arecibo_casadi.equilibrium import Equilibrium, solve_equilibrium
from arecibo_casadi.errors import AreciboError, ConfigError, ConvergenceError, IntegrationError
from arecibo_casadi.infra.provenance import VERSION
from arecibo_casadi.model.wind import CALM, Ramp, SteadyWind, Turbulence, WindField

__version__ = VERSION

#: name -> (module, attribute) of the names imported on first use
_LAZY = {
    "simulate": ("simulate", "simulate"),
    "Simulation": ("simulate", "Simulation"),
    "load_simulation": ("simulate", "load_simulation"),
    "settle": ("simulate.settle", "settle"),
    "modal_analysis": ("modal", "modal_analysis"),
    "ModalAnalysis": ("modal", "ModalAnalysis"),
    "optimise_attachment": ("optimise", "optimise_attachment"),
    "AttachmentProblem": ("optimise", "AttachmentProblem"),
    "run_sweep": ("sweep", "run_sweep"),
    "simulate_failure": ("simulate.failure", "simulate_failure"),
    "CableBreak": ("simulate.failure", "CableBreak"),
    "load_config_file": ("config.files", "load_config_file"),
    "spectral_response": ("spectral", "spectral_response"),
    "SpectralResponse": ("spectral", "SpectralResponse"),
}


class _Package(types.ModuleType):
    """This package, with ``simulate`` the function a user calls although it is a subpackage's name too.

    The import system sets a package's attribute to its subpackage when that is first imported (by the CLI, say);
    that would hide the function. The subpackage stays reachable as ``sys.modules["arecibo_casadi.simulate"]``.
    """

    def __setattr__(self, name, value):
        if name in _FUNCTIONS_NAMED_AS_MODULES and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


#: the functions whose name is also a subpackage's (see :class:`_Package`)
_FUNCTIONS_NAMED_AS_MODULES = {"simulate"}
sys.modules[__name__].__class__ = _Package


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(f"{__name__}.{module}"), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "CALM",
    "PRESETS",
    "AeroConfig",
    "AreciboConfig",
    "AreciboError",
    "CableConfig",
    "ConfigError",
    "ConvergenceError",
    "Equilibrium",
    "IntegrationError",
    "InstrumentsConfig",
    "NetworkConfig",
    "PlatformConfig",
    "Ramp",
    "SteadyWind",
    "TowerConfig",
    "Turbulence",
    "WindField",
    "Simulation",
    "get_preset",
    "load_simulation",
    "settle",
    "simulate",
    "original",
    "plasma_rope",
    "solve_equilibrium",
    "upgraded",
    "upgraded_as_built",
    *_LAZY,
]
