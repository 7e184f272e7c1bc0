"""Compact time-domain SPH solver for the tensile-instability scenes of Monaghan (2000).

Particle state as named arrays (:mod:`simulate.state`, per particle and per rigid body),
neighbour pairs from :mod:`simulate.neighbours`, physics terms as pure pair-sum functions
in one module per physics family (:mod:`simulate.terms`), particle kinds and the term
chain checked by :class:`Model`, smoothing-length rules (:mod:`simulate.smoothing`),
constraints (:mod:`simulate.constraints`: fixed walls, rigid bodies), the appendix
integrators (:mod:`simulate.integrators`) and one module per scene, found by discovery
(:mod:`simulate.scenes`).  Kernels, EOS and the artificial-pressure rule come from
:mod:`dispersion` (defined once).  The term interface is described in
``docs/solver_core.md``.

Run ``python -m simulate SCENE --help`` or :func:`run`.
"""
from .api import params_attrs, run, write_netcdf
from .constraints import FixedParticles, RigidBodies
from .model import Model
from .scenes import SCENES, get_scene, make_params
from .solver import RunInterrupted, SimulationError, integrate
from .state import State
from .terms import TERMS, get_term

__all__ = ["run", "write_netcdf", "params_attrs", "Model", "State", "integrate",
           "RunInterrupted", "SimulationError", "SCENES", "get_scene", "make_params", "TERMS", "get_term",
           "FixedParticles", "RigidBodies"]
