"""mas_bdd: correct-by-construction controller synthesis for multi-agent systems.

The public API, re-exported from the layers: LTL and automata, symbolic abstractions,
games and controllers, the multi-agent pipeline, simulation and spec files.
"""

from mas_bdd.abstraction import Affine, Grid, Region, SymbolicModel, single_integrator
from mas_bdd.automata import Acceptance, AcceptanceKind, Automaton
from mas_bdd.io import SpecError, load_spec
from mas_bdd.ltl import Formula, LTLSyntaxError, holds_on_lasso, parse
from mas_bdd.mas import (
    Agent,
    Condition,
    Layout,
    Method,
    PairBarrier,
    Problem,
    ProblemError,
    Result,
    Verification,
    all_pairs,
    synthesize,
    verify,
)
from mas_bdd.sim import Simulation, simulate
from mas_bdd.symbolic import Context, IntVar
from mas_bdd.synthesis import Controller, ControllerKind, Game, Player, ProductAgent
from mas_bdd.translate import TranslationError, translate

__all__ = [
    "Acceptance",
    "AcceptanceKind",
    "Affine",
    "Agent",
    "Automaton",
    "Condition",
    "Context",
    "Controller",
    "ControllerKind",
    "Formula",
    "Game",
    "Grid",
    "IntVar",
    "LTLSyntaxError",
    "Layout",
    "Method",
    "PairBarrier",
    "Player",
    "Problem",
    "ProblemError",
    "ProductAgent",
    "Region",
    "Result",
    "Simulation",
    "SpecError",
    "SymbolicModel",
    "TranslationError",
    "Verification",
    "all_pairs",
    "holds_on_lasso",
    "load_spec",
    "parse",
    "simulate",
    "single_integrator",
    "synthesize",
    "verify",
    "translate",
]
