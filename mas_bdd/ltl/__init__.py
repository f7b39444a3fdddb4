"""LTL formulas: Spot-syntax parser, immutable AST, rewrites, and the lasso-semantics oracle."""

from .errors import LTLSyntaxError
from .formula import (
    FALSE,
    TRUE,
    Formula,
    Op,
    always,
    ap,
    conj,
    disj,
    equiv,
    eventually,
    implies,
    neg,
    next_,
    release,
    strong_release,
    until,
    weak_until,
    xor,
)
from .generate import OPERATORS, random_formula
from .hierarchy import (
    is_safety_cosafety_combination,
    is_syntactically_cosafe,
    is_syntactically_safe,
)
from .parser import parse
from .rewrite import Polarity, ap_polarities, balance, height, nnf, simplify
from .semantics import holds_on_lasso

__all__ = [
    "FALSE",
    "OPERATORS",
    "TRUE",
    "Formula",
    "LTLSyntaxError",
    "Op",
    "Polarity",
    "always",
    "ap",
    "ap_polarities",
    "balance",
    "conj",
    "disj",
    "equiv",
    "eventually",
    "height",
    "holds_on_lasso",
    "implies",
    "is_safety_cosafety_combination",
    "is_syntactically_cosafe",
    "is_syntactically_safe",
    "neg",
    "next_",
    "nnf",
    "parse",
    "random_formula",
    "release",
    "simplify",
    "strong_release",
    "until",
    "weak_until",
    "xor",
]
