"""The Spot backend: Spot's Python bindings translate, and their HOA output is read back.

`str(Formula)` already is Spot's syntax (the operators, precedence and associativity of
Spot's parser; atoms that Spot would misread, such as `Fa`, `U` or `xor`, are
double-quoted with `\\` escapes, which Spot's lexer undoes), so the formula goes to Spot
as text. Spot is asked for a deterministic, complete parity automaton with state-based
acceptance (transition-based when asked). For Spot "deterministic" is only a preference,
so the result is checked, and an automaton that is not deterministic and complete is
refused, not passed on.
"""

from __future__ import annotations

from ..automata import Automaton, HOAError, from_hoa
from ..ltl import Formula
from .errors import TranslationError

__all__ = ["SPOT_OPTIONS", "automaton_from_spot_hoa", "spot_available", "translate_spot"]

SPOT_OPTIONS = ("parity", "deterministic", "complete", "sbacc")
"""The options given to `spot.translate` (without "sbacc" for transition-based output)."""

# What Spot's bindings raise for a formula or automaton they cannot handle.
_SPOT_ERRORS = (RuntimeError, SyntaxError, ValueError)


def spot_available() -> bool:
    """Whether `import spot` works (backend "auto" then picks Spot)."""
    try:
        import spot  # noqa: F401  (optional dependency)
    except ImportError:
        return False
    return True


def translate_spot(f: Formula, transition_based: bool = False) -> Automaton:
    """Spot's deterministic complete parity automaton for f, with acceptance on states
    or (``transition_based``) on edges; TranslationError if Spot is missing, fails, or
    returns anything else."""
    try:
        import spot
    except ImportError as e:
        raise TranslationError(
            f"backend 'spot' needs Spot's Python bindings, but `import spot` failed ({e}); "
            "use backend='native'"
        ) from e
    try:
        options = tuple(o for o in SPOT_OPTIONS if not (transition_based and o == "sbacc"))
        aut = spot.translate(str(f), *options)
        if not spot.is_deterministic(aut):
            raise TranslationError(_not_deterministic(f))
        text = aut.to_str("hoa")
    except _SPOT_ERRORS as e:
        raise TranslationError(f"Spot could not translate `{f}`: {e}") from e
    return automaton_from_spot_hoa(text, f)


def automaton_from_spot_hoa(text: str, formula: Formula | str) -> Automaton:
    """Our automaton for the HOA text Spot wrote for `formula`, checked deterministic and
    complete (what every translator here returns); TranslationError otherwise."""
    try:
        aut = from_hoa(text)
    except HOAError as e:
        raise TranslationError(f"Spot's automaton for `{formula}` cannot be read: {e}") from e
    if not aut.is_deterministic():
        raise TranslationError(_not_deterministic(formula))
    if not aut.is_complete():
        raise TranslationError(
            f"Spot's automaton for `{formula}` is not complete (some state has no edge for "
            "some letter); use backend='native'"
        )
    return aut


def _not_deterministic(formula: Formula | str) -> str:
    return (f"Spot returned a nondeterministic automaton for `{formula}` (for Spot "
            "'deterministic' is a preference, not a promise); use backend='native'")
