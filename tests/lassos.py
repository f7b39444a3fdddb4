"""Random lasso words and the NNF test, shared by the tests of formulas and automata."""

from __future__ import annotations


def random_lasso(rng, atoms, p=0.5, longest=4):
    """A lasso ``(prefix, loop)``: up to ``longest`` letters before the loop and 1 to
    ``longest`` in it, each atom true with probability ``p``."""
    def word(n):
        return [frozenset(x for x in atoms if rng.random() < p) for _ in range(n)]

    return word(rng.randint(0, longest)), word(rng.randint(1, longest))


def is_nnf(f):
    """Whether ``f`` is in negation normal form: ``!`` on atoms only, no ``->``, ``<->``,
    ``xor``."""
    from mas_bdd.ltl import Op

    if f.op in (Op.IMPLIES, Op.EQUIV, Op.XOR):
        return False
    if f.op is Op.NOT:
        return f.args[0].op is Op.AP
    return all(is_nnf(g) for g in f.args)
