"""mas_bdd: correct-by-construction controller synthesis for multi-agent systems.

The public API, re-exported from the layers: LTL and automata, symbolic abstractions,
games and controllers, the multi-agent pipeline, simulation and spec files.  Each name is
imported from its layer on first use (``mas_bdd.synthesize`` loads the pipeline then), so
``import mas_bdd`` and the command line start fast.
"""

from mas_bdd import _compiled
from mas_bdd._lazy import lazy_exports

_compiled.install(__name__)  # before any compiled module is imported

__version__ = "0.1.0"

__all__, __getattr__, __dir__ = lazy_exports(__name__, globals(), {
    "mas_bdd.abstraction": ("Affine", "Grid", "Region", "SymbolicModel", "single_integrator"),
    "mas_bdd.automata": ("Acceptance", "AcceptanceKind", "Automaton"),
    "mas_bdd.io": ("SpecError", "load_spec"),
    "mas_bdd.ltl": ("Formula", "LTLSyntaxError", "holds_on_lasso", "parse"),
    "mas_bdd.mas": ("Agent", "Condition", "Layout", "Method", "PairBarrier", "Problem",
                    "ProblemError", "Result", "Verification", "all_pairs", "synthesize",
                    "verify"),
    "mas_bdd.sim": ("Simulation", "simulate"),
    "mas_bdd.symbolic": ("Context", "IntVar"),
    "mas_bdd.synthesis": ("Controller", "ControllerKind", "Game", "Player", "ProductAgent"),
    "mas_bdd.translate": ("TranslationError", "translate"),
})
