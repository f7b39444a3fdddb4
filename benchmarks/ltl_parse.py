"""The LTL parser against another commit's: the same answers, and parse time side by side.

The other commit's `mas_bdd/ltl/*.py` (but its `formula` and `errors`: this checkout's, so
formulas from both parsers are hash-consed together and equal ones are one object) are
loaded from git into a private package. Both parsers read:

* the Spot corpus (`tests/data/spot_formulas.tsv`),
* `--random` random formulas as the printer writes them, and as many respelled: operators
  in Spot's other spellings (`&&`, `/\\`, `∧`, `[]`, `◇`, `V`, `1`, ...), some blanks
  dropped (`G F a` -> `GFa`, `a U b` -> `a Ub`), prefix operators made bounded
  (`X[2]`, `F[1..3]`, `G[2..]`, ...),
* malformed texts: each respelled text with one random edit (a character deleted,
  inserted or replaced, or the text cut), the error cases of the tests, and nests of
  parentheses, `U` and `->` around the nesting limit, with and without a later error (and,
  valid, as many closed ones in a row).

Each text must give the same formula object from both, or the same error (class, line,
column, message). The time is that of parsing the whole corpus once, in `--rounds`
rounds alternating the order; medians per round and per formula, and their ratio; the
lexers are timed alone too (the parse time less the lexer's is the parser's). The first
parse (lark imports and builds its grammar) is timed apart, in a fresh interpreter.

    python benchmarks/ltl_parse.py --baseline 1c394cb   # the hand-written parser

Writes `<out>/ltl_parse.json` and `<out>/ltl_parse.md`.
"""

from __future__ import annotations

import argparse
import importlib
import json
import random
import statistics
import subprocess
import sys
import tempfile
import time
import types
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

from common import ROOT, machine_info, write_results

from mas_bdd.ltl import LTLSyntaxError, parse, random_formula
from mas_bdd.ltl import errors as ltl_errors
from mas_bdd.ltl import formula as ltl_formula
from mas_bdd.ltl.lexer import tokens

CORPUS = ROOT / "tests" / "data" / "spot_formulas.tsv"
ATOMS = ("a", "b", "p1", "x.y", "Fa", "X0", "U", "true", "two words", "Ub", "G")
SPELLINGS = {
    "&": ["&", "&&", "/\\", "∧", "∩", "*"], "|": ["|", "||", "\\/", "∨", "∪", "+"],
    "->": ["->", "=>", "-->", "→", "⟶", "⇒", "⟹"], "<->": ["<->", "<=>", "<-->", "↔", "⇔"],
    "xor": ["xor", "^", "⊕"], "!": ["!", "~", "¬"], "R": ["R", "V"],
    "X": ["X", "()", "○", "◯", "X[!]", "X[0]", "X[2]"],
    "F": ["F", "<>", "◇", "⋄", "♢", "F[1..3]", "F[0,1]", "F[2..]", "F[1 to 2]", "F[0..$]"],
    "G": ["G", "[]", "□", "⬜", "◻", "G[1:2]", "G[2..]", "G[0..inf]", "G[1..2!]"],
    "true": ["true", "1", "TRUE", "True"], "false": ["false", "0", "FALSE"],
}
EDIT_CHARS = list("()&|!~^*+-<>=[]{};:#$\"01 FGXURWMa.,9") + ["[*", "|->", "xor", "X[", "F[2.."]
TEST_ERRORS = ["", "F (a", "a U", "a b", "(a))", "a $ b", '""', '"open', "10", "a xorb",
               "true Ub", "Falsey", "F t &) G o", "G(a ->\n  X b) &\n  F (c | )", "a\t& )",
               "F[3..2] a", "a & G[-1..2] a", "X[1001] a", "F[2..1001] a", "F[2] a",
               "X[1..2] a", "G[1..2 a", "{a;b}[]-> c", "a & {a;b}", "a[*2] U b",
               "G(a |-> b)", "G(a ##1 b)", "first_match(a)", "F[*2] a"]


def load_baseline(commit: str) -> types.ModuleType:
    """`commit`'s mas_bdd/ltl as package `_baseline_ltl`, with this checkout's formula and
    errors modules."""
    listing = subprocess.run(["git", "ls-tree", "--name-only", f"{commit}:mas_bdd/ltl"],
                             cwd=ROOT, check=True, capture_output=True, text=True).stdout
    folder = Path(tempfile.mkdtemp(prefix="ltl-baseline-"))
    for name in listing.split():
        if name.endswith((".py", ".lark")) and name != "__init__.py":
            blob = subprocess.run(["git", "show", f"{commit}:mas_bdd/ltl/{name}"], cwd=ROOT,
                                  check=True, capture_output=True).stdout
            (folder / name).write_bytes(blob)
    package = types.ModuleType("_baseline_ltl")
    package.__path__ = [str(folder)]
    sys.modules["_baseline_ltl"] = package
    sys.modules["_baseline_ltl.formula"] = ltl_formula
    sys.modules["_baseline_ltl.errors"] = ltl_errors
    importlib.import_module("_baseline_ltl.parser")
    return package


def outcome(parser: Callable[[str], Any], text: str) -> tuple:
    try:
        return ("formula", parser(text))
    except LTLSyntaxError as e:
        return ("LTLSyntaxError", e.line, e.column, e.message)
    except Exception as e:  # noqa: BLE001 - a crash is an answer to compare too
        return (type(e).__name__, str(e))


def respell(rng: random.Random, text: str) -> str:
    """`text` with random operators in other spellings and some blanks dropped."""
    words = text.replace("(", " ( ").replace(")", " ) ").split(" ")
    out = []
    for w in words:
        if w in SPELLINGS and rng.random() < 0.5:
            w = rng.choice(SPELLINGS[w])
        out.append(w)
    glued = []
    for w in out:
        glued.append(w)
        glued.append("" if rng.random() < 0.3 else " ")
    return "".join(glued).strip()


def edit(rng: random.Random, text: str) -> str:
    """`text` with one random edit (most make it malformed)."""
    i = rng.randint(0, len(text))
    kind = rng.randrange(4)
    if kind == 0 and text:
        i = min(i, len(text) - 1)
        return text[:i] + text[i + 1:]
    if kind == 1:
        return text[:i] + rng.choice(EDIT_CHARS) + text[i:]
    if kind == 2 and text:
        i = min(i, len(text) - 1)
        return text[:i] + rng.choice(EDIT_CHARS) + text[i + 1:]
    return text[:i]


def nesting_cases() -> list[str]:
    out = []
    for n in (99, 100, 101, 102):
        parens = "(" * n + "a" + ")" * n
        chain = " U ".join(["a"] * (n + 1))
        out += [parens, parens + " b", parens[:-1], "(" * n, chain, chain + " U", chain + " )",
                f"G({chain}) & b", "a -> " * n + "b", "a -> " * n + "b b",
                " & ".join(["(a -> F b)"] * n), " | ".join(["a U b R c"] * n)]
    return out


def corpus_texts() -> list[str]:
    rows = [line.split("\t") for line in CORPUS.read_text(encoding="utf-8").splitlines()
            if line and not line.startswith("#")]
    return [text for _, text, _ in rows]


def compare(old: Callable, new: Callable, texts: list[str]) -> dict[str, Any]:
    kinds: Counter[str] = Counter()
    differ = []
    for text in texts:
        a, b = outcome(old, text), outcome(new, text)
        same = a[0] == b[0] and (a[1] is b[1] if a[0] == "formula" else a == b)
        kinds[a[0] if same else "differ"] += 1
        if not same:
            differ.append({"text": text, "old": repr(a), "new": repr(b)})
    return {"texts": len(texts), "outcomes": dict(kinds), "differ": differ[:20]}


def time_rounds(parsers: dict[str, Callable], texts: list[str], rounds: int) -> dict[str, Any]:
    times: dict[str, list[float]] = {name: [] for name in parsers}
    names = list(parsers)
    for r in range(rounds):
        for name in names if r % 2 == 0 else names[::-1]:
            p = parsers[name]
            t0 = time.perf_counter()
            for text in texts:
                p(text)
            times[name].append(time.perf_counter() - t0)
    med = {name: statistics.median(ts) for name, ts in times.items()}
    return {"rounds": rounds, "formulas": len(texts), "seconds": times,
            "median_round_s": med,
            "median_per_formula_us": {n: 1e6 * m / len(texts) for n, m in med.items()}}


def first_parse_seconds(repeats: int) -> list[float]:
    """A fresh interpreter's first `parse` (imports lark, builds the grammar), seconds."""
    code = ("import time, mas_bdd.ltl as l; t = time.perf_counter(); l.parse('G(a -> F b)'); "
            "print(time.perf_counter() - t)")
    return [float(subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True,
                                 capture_output=True, text=True).stdout)
            for _ in range(repeats)]


def markdown(result: dict[str, Any]) -> str:
    t = result["timing"]
    lines = [f"# LTL parser: this checkout against {result['baseline']}", "",
             "## Same answers", "",
             "| texts | count | outcomes (both parsers) | differ |", "|---|---|---|---|"]
    for name, c in result["equivalence"].items():
        outs = ", ".join(f"{k} {v}" for k, v in sorted(c["outcomes"].items()) if k != "differ")
        lines.append(f"| {name} | {c['texts']} | {outs} | {c['outcomes'].get('differ', 0)} |")
    lines += ["", f"## Parse time of the corpus ({t['formulas']} formulas, {t['rounds']} "
              "rounds alternating the order)", "",
              "| parser | median round (s) | per formula (µs) |", "|---|---|---|"]
    for name in t["median_round_s"]:
        lines.append(f"| {name} | {t['median_round_s'][name]:.4f} | "
                     f"{t['median_per_formula_us'][name]:.1f} |")
    lines += ["", f"Ratio of the parsers (this checkout / baseline, medians): "
              f"{result['ratio']:.2f}", "",
              "First parse in a fresh interpreter (imports lark, builds the grammar): "
              + ", ".join(f"{s * 1000:.0f} ms" for s in result["first_parse_s"]), ""]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", required=True, help="commit whose parser to compare with")
    ap.add_argument("--random", type=int, default=20000, help="random formulas")
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--seed", type=int, default=2025)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results")
    args = ap.parse_args()
    baseline = load_baseline(args.baseline)
    old = baseline.parser.parse
    rng = random.Random(args.seed)
    printed = [str(random_formula(rng, rng.randint(1, 25), ATOMS)) for _ in range(args.random)]
    respelled = [respell(rng, text) for text in printed]
    malformed = [edit(rng, text) for text in respelled] + TEST_ERRORS + nesting_cases()
    corpus = corpus_texts()
    equivalence = {name: compare(old, parse, texts) for name, texts in [
        ("corpus", corpus), ("random, printed", printed), ("random, respelled", respelled),
        ("random, one edit; test errors; nesting", malformed)]}
    timed = {"baseline": old, "this checkout": parse,
             "baseline's lexer only": baseline.lexer.tokens, "this lexer only": tokens}
    timing = time_rounds(timed, corpus, args.rounds)
    med = timing["median_round_s"]
    result = {"machine": machine_info(), "baseline": args.baseline, "seed": args.seed,
              "equivalence": equivalence, "timing": timing,
              "ratio": med["this checkout"] / med["baseline"],
              "first_parse_s": first_parse_seconds(5)}
    for path in write_results(args.out, "ltl_parse", result, markdown(result)):
        print(path)
    print(markdown(result))
    if any(c["outcomes"].get("differ") for c in equivalence.values()):
        print(json.dumps({k: c["differ"] for k, c in equivalence.items()}, indent=1,
                         ensure_ascii=False))
        sys.exit(1)


if __name__ == "__main__":
    main()
