"""Symbolic abstractions of agents: grids, dynamics, reach sets, labelling."""

from mas_bdd.abstraction.continuous import Continuous
from mas_bdd.abstraction.dynamics import Affine, Dynamics, ReachBoxes, single_integrator
from mas_bdd.abstraction.grid import Grid
from mas_bdd.abstraction.labelling import (
    Approximation,
    AtomLabel,
    LabellingError,
    Region,
    atom_labels,
    cell_mask,
)
from mas_bdd.abstraction.model import (
    SuccessorTable,
    SymbolicModel,
    declare_agent,
    successor_table,
    tube_blocked,
)
from mas_bdd.abstraction.models import dcdc, integrator, omnidirectional, unicycle, vehicle

__all__ = [
    "Affine",
    "Approximation",
    "AtomLabel",
    "Continuous",
    "Dynamics",
    "Grid",
    "LabellingError",
    "ReachBoxes",
    "Region",
    "SuccessorTable",
    "SymbolicModel",
    "atom_labels",
    "cell_mask",
    "dcdc",
    "declare_agent",
    "integrator",
    "omnidirectional",
    "single_integrator",
    "successor_table",
    "tube_blocked",
    "unicycle",
    "vehicle",
]
