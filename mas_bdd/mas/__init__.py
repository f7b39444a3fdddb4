"""Multi-agent synthesis: problems, barrier pruning, the three-step pipeline, the
sequential method, and the exact check of a closed loop."""

from mas_bdd.mas.barrier import BarrierError, PairTerms, pair_terms
from mas_bdd.mas.pipeline import synthesize
from mas_bdd.mas.problem import Agent, PairBarrier, Problem, all_pairs
from mas_bdd.mas.result import AgentPlan, Condition, Method, Ordering, Result
from mas_bdd.mas.setup import STEPS, Layout, ProblemError
from mas_bdd.mas.verify import Verification, VerificationError, verify

__all__ = [
    "STEPS",
    "Agent",
    "AgentPlan",
    "Condition",
    "BarrierError",
    "Layout",
    "Method",
    "Ordering",
    "PairBarrier",
    "PairTerms",
    "Problem",
    "ProblemError",
    "Result",
    "Verification",
    "VerificationError",
    "all_pairs",
    "pair_terms",
    "synthesize",
    "verify",
]
