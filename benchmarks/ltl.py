"""Benchmark of the native LTL translator: states, acceptance and time on formula families.

Families: `GF p1 & … & GF pn`, `GF p1 | …`, `FG p1 | …`, `FG p1 & …` (n = 1…6, 8, 12, 16),
nested eventualities
`F(p1 & F(p2 & … F pn))`, conjunctions of responses `G(p1 -> F q1) & …`, until chains
`p1 U (p2 U (… U pn))`, the specification patterns of Dwyer, Avrunin and Corbett (five
patterns, five scopes each) and random formulas of tree size 15 over four atoms (`--random`
of them from each of the `--seeds`, fixed by default). The time of a formula is the median
over `--runs` translations, each from a fresh parse (the first, with the caches of its
rewritings still cold, is recorded too); a translation that gives up
(TranslationError) is recorded as an error. Each formula is translated with state-based
acceptance (timed: what games use) and once with transition-based acceptance (states and
colours recorded). Every automaton is validated: deterministic, complete, and agreeing
with `holds_on_lasso` on random lasso words (disagreements are counted and reported).

Spot's sizes: with `--spot-sizes FILE` (JSON: formula -> states of Spot's `ltl2tgba -D -P`,
transition-based, and of `ltl2tgba -D -P -C`, completed as ours are) the tables show them
beside ours and the summary totals; `--make-spot-sizes LTL2TGBA` writes that file by
running the given binary (built outside the repository) on every formula.

Writes `<out>/ltl.json` (machine, every formula with its runs) and `<out>/ltl.md`
(a table per family, a summary, the five slowest formulas). With `--baseline OLD.json` (the
results of another checkout, measured in the same sitting) the tables show its states and
times beside these, and the summary the median ratio of times.

    python benchmarks/ltl.py --runs 3 --spot-sizes benchmarks/results/spot_sizes.json
    python benchmarks/ltl.py --quick --out /tmp/ltl
    python benchmarks/ltl.py --runs 1 --seeds 0-5 --out /tmp/sweep   # 600 random formulas
    python /tmp/old/benchmarks/ltl.py --out /tmp/old-results && \
        python benchmarks/ltl.py --baseline /tmp/old-results/ltl.json
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import random
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # measure the checkout this script belongs to

from mas_bdd._compiled import compiled_modules  # noqa: E402
from mas_bdd.ltl import holds_on_lasso, parse, random_formula  # noqa: E402
from mas_bdd.translate import TranslationError, translate  # noqa: E402

RANDOM_SEED = 2024
RANDOM_SIZE = 15
RANDOM_ATOMS = ("a", "b", "c", "d")
SPOT_TIMEOUT = 30.0


# ---------------------------------------------------------------- formula families


def _gf_and(n: int) -> str:
    return " & ".join(f"GF p{i}" for i in range(1, n + 1))


def _fg_or(n: int) -> str:
    return " | ".join(f"FG p{i}" for i in range(1, n + 1))


def _gf_or(n: int) -> str:
    return " | ".join(f"GF p{i}" for i in range(1, n + 1))


def _fg_and(n: int) -> str:
    return " & ".join(f"FG p{i}" for i in range(1, n + 1))


def _f_nested(n: int) -> str:
    text = f"F p{n}"
    for i in range(n - 1, 0, -1):
        text = f"F(p{i} & {text})"
    return text


def _responses(n: int) -> str:
    return " & ".join(f"G(p{i} -> F q{i})" for i in range(1, n + 1))


def _until_chain(n: int) -> str:
    text = f"p{n}"
    for i in range(n - 1, 0, -1):
        text = f"p{i} U ({text})"
    return text


def _patterns() -> list[tuple[str, str]]:
    """The specification patterns in their usual LTL forms: p is the property, s the other
    event of precedence/response ("s precedes p", "s responds to p"), q opens and r closes
    the scope."""
    forms = {
        "absence": {
            "global": "G !p",
            "before r": "F r -> (!p U r)",
            "after q": "G(q -> G !p)",
            "between q and r": "G((q & !r & F r) -> (!p U r))",
            "after q until r": "G((q & !r) -> (!p W r))",
        },
        "existence": {
            "global": "F p",
            "before r": "!r W (p & !r)",
            "after q": "G !q | F(q & F p)",
            "between q and r": "G((q & !r) -> (!r W (p & !r)))",
            "after q until r": "G((q & !r) -> (!r U (p & !r)))",
        },
        "universality": {
            "global": "G p",
            "before r": "F r -> (p U r)",
            "after q": "G(q -> G p)",
            "between q and r": "G((q & !r & F r) -> (p U r))",
            "after q until r": "G((q & !r) -> (p W r))",
        },
        "precedence": {
            "global": "!p W s",
            "before r": "F r -> (!p U (s | r))",
            "after q": "G !q | F(q & (!p W s))",
            "between q and r": "G((q & !r & F r) -> (!p U (s | r)))",
            "after q until r": "G((q & !r) -> (!p W (s | r)))",
        },
        "response": {
            "global": "G(p -> F s)",
            "before r": "F r -> ((p -> (!r U (s & !r))) U r)",
            "after q": "G(q -> G(p -> F s))",
            "between q and r": "G((q & !r & F r) -> ((p -> (!r U (s & !r))) U r))",
            "after q until r": "G((q & !r) -> ((p -> (!r U (s & !r))) W r))",
        },
    }
    return [(f"{pattern}, {scope}", text)
            for pattern, scopes in forms.items() for scope, text in scopes.items()]


def _random(count: int, seeds: list[int]) -> list[tuple[str, str]]:
    """`count` random formulas from each seed, labelled #i (one seed) or seed#i."""
    out = []
    for seed in seeds:
        rng = random.Random(seed)
        prefix = "" if len(seeds) == 1 else str(seed)
        out += [(f"{prefix}#{i}", str(random_formula(rng, RANDOM_SIZE, RANDOM_ATOMS)))
                for i in range(count)]
    return out


def _seeds(text: str) -> list[int]:
    """`2024`, `0-5` or `1,4,9` as a list of seeds."""
    if "-" in text:
        low, high = text.split("-")
        return list(range(int(low), int(high) + 1))
    return [int(x) for x in text.split(",")]


def families(quick: bool, random_count: int, seeds: list[int]
             ) -> dict[str, list[tuple[str, str]]]:
    """Family name -> (label, formula text) pairs."""
    ns = range(1, 4) if quick else range(1, 7)
    wide = ns if quick else [*ns, 8, 12, 16]
    out = {
        "GF p1 & … & GF pn": [(f"n={n}", _gf_and(n)) for n in wide],
        "GF p1 | … | GF pn": [(f"n={n}", _gf_or(n)) for n in wide],
        "FG p1 | … | FG pn": [(f"n={n}", _fg_or(n)) for n in wide],
        "FG p1 & … & FG pn": [(f"n={n}", _fg_and(n)) for n in wide],
        "F(p1 & F(p2 & … F pn))": [(f"n={n}", _f_nested(n)) for n in ns],
        "G(p1 -> F q1) & …": [(f"n={n}", _responses(n)) for n in ns[:4]],
        "p1 U (p2 U (… U pn))": [(f"n={n}", _until_chain(n)) for n in ns],
        "Dwyer et al. patterns": _patterns(),
        f"random, size {RANDOM_SIZE}, 4 atoms": _random(random_count, seeds),
    }
    return out


# ---------------------------------------------------------------- measuring one formula


class _Timeout(Exception):
    pass


def _alarm(signum: int, frame: Any) -> None:
    raise _Timeout


def _random_lasso(rng: random.Random, atoms: list[str]) -> tuple[list, list]:
    def word(n: int) -> list[frozenset[str]]:
        return [frozenset(a for a in atoms if rng.random() < 0.5) for _ in range(n)]

    return word(rng.randint(0, 4)), word(rng.randint(1, 4))


def validate(aut: Any, text: str, lassos: int, seed: int) -> list[str]:
    """Problems found: not deterministic, not complete, lassos where aut and the formula
    disagree (up to `lassos` random ones)."""
    problems = []
    if not aut.is_deterministic():
        problems.append("not deterministic")
    if not aut.is_complete():
        problems.append("not complete")
    f = parse(text)
    rng = random.Random(seed)
    atoms = sorted(f.atoms())
    for _ in range(lassos):
        prefix, loop = _random_lasso(rng, atoms)
        if aut.accepts_lasso(prefix, loop) != holds_on_lasso(f, prefix, loop):
            problems.append(f"lasso {[sorted(x) for x in prefix]}"
                            f"·({[sorted(x) for x in loop]})^ω disagrees")
    return problems


def measure(text: str, runs: int, timeout: float, lassos: int, seed: int) -> dict[str, Any]:
    """Translate `text` `runs` times (fresh parse each time); sizes, times, validation."""
    record: dict[str, Any] = {"formula": text, "times": []}
    aut = None
    signal.signal(signal.SIGALRM, _alarm)
    for _ in range(runs):
        try:
            signal.setitimer(signal.ITIMER_REAL, timeout)
            t0 = time.perf_counter()
            aut = translate(parse(text))
            record["times"].append(time.perf_counter() - t0)
        except _Timeout:
            record["timeout"] = timeout
            break
        except TranslationError as e:  # the construction gave up (too many states)
            record["error"] = str(e)
            break
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
    if "timeout" in record or "error" in record or aut is None:
        record["time"] = None
        return record
    record["time"] = statistics.median(record["times"])
    record["first"] = record["times"][0]  # the formula new to the process: caches cold
    record["states"] = aut.num_states
    record["sets"] = aut.acceptance.num_sets
    record["acceptance"] = str(aut.acceptance)
    record["problems"] = validate(aut, text, lassos, seed)
    try:
        signal.setitimer(signal.ITIMER_REAL, timeout)
        edges = translate(parse(text), transition_based=True)
    except (_Timeout, TranslationError):
        return record
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
    record["tb_states"] = edges.num_states
    record["tb_sets"] = edges.acceptance.num_sets
    record["problems"] += [f"transition-based: {p}"
                           for p in validate(edges, text, lassos, seed + 1)]
    return record


# ---------------------------------------------------------------- reports


def _ms(t: float | None) -> str:
    return "timeout" if t is None else f"{1000 * t:.1f}"


def _time_cell(r: dict[str, Any]) -> str:
    return "error" if "error" in r else _ms(r["time"])


def _seeds_option(result: dict[str, Any]) -> str:
    seeds = result["random_seeds"]
    return "" if seeds == [RANDOM_SEED] else f" --seeds {','.join(map(str, seeds))}"


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def _summary(records: list[dict[str, Any]]) -> dict[str, Any]:
    times = [r["time"] for r in records if r["time"] is not None]
    firsts = [r["first"] for r in records if r["time"] is not None]
    return {
        "formulas": len(records),
        "timeouts": sum("timeout" in r for r in records),
        "errors": sum("error" in r for r in records),
        "median_s": statistics.median(times) if times else None,
        "median_first_s": statistics.median(firsts) if firsts else None,
        "max_s": max(times) if times else None,
        "over_100ms": sum(t >= 0.1 for t in times),
        "states": sum(r.get("states", 0) for r in records),
        "tb_states": sum(r.get("tb_states", 0) for r in records),
        "over_1s": sum(t >= 1.0 for t in times),
        "disagreements": sum(len(r.get("problems", [])) for r in records),
    }


def _baseline(path: Path, records: list[dict[str, Any]]) -> dict[str, Any]:
    """The other checkout's results by formula, its summary, and the median time ratio."""
    old = json.loads(path.read_text(encoding="utf-8"))
    by_formula = {r["formula"]: {k: r.get(k) for k in ("states", "acceptance", "time")}
                  for family in old["families"].values() for r in family}
    ratios = [r["time"] / by_formula[r["formula"]]["time"] for r in records
              if r["time"] is not None and by_formula.get(r["formula"], {}).get("time")]
    return {"source": str(path), "date": old["date"], "summary": old["summary"],
            "records": by_formula,
            "median_ratio": statistics.median(ratios) if ratios else None,
            "timeouts": old["summary"]["all"]["timeouts"]}


def _summary_row(name: str, s: dict[str, Any]) -> str:
    first = _ms(s["median_first_s"]) if "median_first_s" in s else ""
    return (f"| {name} | {s['formulas']} | {s['timeouts']} | {s.get('errors', 0)} | "
            f"{_ms(s['median_s'])} | {first} | {_ms(s['max_s'])} | "
            f"{s.get('over_100ms', '')} | "
            f"{s['over_1s']} | {s.get('states', '')} / {s.get('tb_states', '')} | "
            f"{s['disagreements']} |")


def _compiled_text(machine: dict[str, Any]) -> str:
    count = machine["compiled_modules"]
    return f"{count} modules compiled (setup.py)" if count else "pure Python"


def write_markdown(path: Path, result: dict[str, Any]) -> None:
    lines = [
        "# LTL translation benchmark",
        "",
        f"`python benchmarks/ltl.py --runs {result['runs']}{' --quick' if result['quick'] else ''}"
        f"{_seeds_option(result)}`, {result['random_count']} random formulas per seed, on "
        f"{result['machine']['platform']}, "
        f"Python {result['machine']['python']}, {result['machine']['cpus']} CPUs, "
        f"{_compiled_text(result['machine'])}, {result['date']}. Times are medians of "
        f"{result['runs']} translations (ms), each "
        "from a fresh parse; every automaton was checked deterministic and complete and "
        f"compared with `holds_on_lasso` on {result['lassos']} random lassos. The later "
        "translations of a formula find its rewritings (`nnf`, `simplify`, `reduce` and "
        "the Master Theorem's substitutions) remembered from the first; the summary's "
        "\"median first\" is of the first "
        "translation of each formula, the cost of a formula new to the process.",
        "",
    ]
    before = result.get("baseline")
    extra = " states before | ms before |" if before else ""
    lines += ["Columns: states and acceptance with state-based marks (what games use), the "
              "time of that translation; states and colours with transition-based marks "
              "(tb); Spot's `ltl2tgba -D -P` states (transition-based, incomplete) and with "
              "`-C` (complete, as ours) where `--spot-sizes` gives them.", ""]
    for family, records in result["families"].items():
        lines += [f"## {family}", "",
                  f"| | formula | states | acceptance | ms | tb states | tb colours | Spot | "
                  f"Spot -C |{extra} problems |",
                  "|---|---|---:|---|---:|---:|---:|---:|---:|"
                  + ("---:|---:|" if before else "") + "---|"]
        for r in records:
            problems = "; ".join(r.get("problems", [])) or ""
            old = ""
            if before:
                b = before["records"].get(r["formula"])
                old = f" {b.get('states', '')} | {_ms(b.get('time'))} |" if b else " | |"
            lines.append(
                f"| {r['label']} | `{_cell(r['formula'])}` | "
                f"{r.get('states', '')} | {r.get('acceptance', '')} | {_time_cell(r)} | "
                f"{r.get('tb_states', '')} | {r.get('tb_sets', '')} | "
                f"{r.get('spot_states', '')} | {r.get('spot_complete_states', '')} |{old} "
                f"{problems} |"
            )
        lines.append("")
    header = ["| {} | count | timeouts | errors | median ms | median first ms | max ms | "
              "≥ 100 ms | ≥ 1 s | states / tb states | disagreements |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    lines += ["## Summary", "", header[0].format("formulas"), header[1]]
    lines += [_summary_row(name, s) for name, s in result["summary"].items()]
    if before:
        lines += ["", f"Before: {before['source']} (same sitting). Median ratio of times "
                  f"(this / before) over the formulas both finished: "
                  f"{before['median_ratio']:.2f}; timeouts before: {before['timeouts']}."]
        lines += ["", header[0].format("before"), header[1]]
        lines += [_summary_row(name, s) for name, s in before["summary"].items()]
    sizes = result.get("spot_totals")
    if sizes:
        lines += ["", "## States against Spot", "",
                  f"Over the {sizes['formulas']} formulas Spot translated: transition-based "
                  f"{sizes['tb']} states in all against Spot's {sizes['spot']} (`-D -P`) and "
                  f"{sizes['spot_complete']} (`-D -P -C`); state-based {sizes['sb']}. Formulas "
                  f"above Spot's `-C` size: {sizes['above']}; above twice it: "
                  f"{sizes['above_2x']} ({', '.join(f'`{_cell(t)}`' for t in sizes['worst'])})."]
    lines += ["", "## Slowest five", "", "| family | formula | states | ms |",
              "|---|---|---:|---:|"]
    for r in result["slowest"]:
        lines.append(f"| {_cell(r['family'])} | `{_cell(r['formula'])}` | "
                     f"{r.get('states', '')} | {_ms(r['time'])} |")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _random_args(args: argparse.Namespace) -> tuple[int, list[int]]:
    count = args.random if args.random is not None else 10 if args.quick else 100
    return count, args.seeds


def spot_sizes(binary: str, texts: list[str]) -> dict[str, dict[str, int]]:
    """Spot's state counts for each formula (`-D -P`, and `-D -P -C`), by running it;
    a formula Spot does not finish in `SPOT_TIMEOUT` seconds is left out."""
    out = {}
    for text in dict.fromkeys(texts):
        sizes = []
        try:
            for extra in ([], ["-C"]):
                done = subprocess.run([binary, "-D", "-P", *extra, "--stats=%s", "-f", text],
                                      capture_output=True, text=True, check=True,
                                      timeout=SPOT_TIMEOUT)
                sizes.append(int(done.stdout.split()[0]))
        except subprocess.TimeoutExpired:
            print(f"Spot did not finish in {SPOT_TIMEOUT} s: {text}", file=sys.stderr)
            continue
        out[text] = {"states": sizes[0], "complete_states": sizes[1]}
    return out


def _spot_totals(records: list[dict[str, Any]]) -> dict[str, Any] | None:
    """Totals of our states (transition-based and state-based) against Spot's."""
    both = [r for r in records if "spot_states" in r and "tb_states" in r]
    if not both:
        return None
    above_2x = [r for r in both if r["tb_states"] > 2 * r["spot_complete_states"]]
    worst = sorted(above_2x, key=lambda r: -r["tb_states"] / r["spot_complete_states"])[:5]
    return {"formulas": len(both), "tb": sum(r["tb_states"] for r in both),
            "sb": sum(r["states"] for r in both),
            "spot": sum(r["spot_states"] for r in both),
            "spot_complete": sum(r["spot_complete_states"] for r in both),
            "above": sum(r["tb_states"] > r["spot_complete_states"] for r in both),
            "above_2x": len(above_2x), "worst": [r["formula"] for r in worst]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=3, help="translations per formula (median)")
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds per translation")
    ap.add_argument("--lassos", type=int, default=20, help="random lassos checked per formula")
    ap.add_argument("--quick", action="store_true", help="small subset (n <= 3, 10 random)")
    ap.add_argument("--random", type=int, help="random formulas per seed (default 100)")
    ap.add_argument("--seeds", type=_seeds, default=[RANDOM_SEED],
                    help=f"random formula seeds: 2024, 0-5 or 1,4,9 (default {RANDOM_SEED})")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results")
    ap.add_argument("--baseline", type=Path, help="ltl.json of another checkout to compare")
    ap.add_argument("--spot-sizes", type=Path, help="JSON of Spot's sizes to show beside ours")
    ap.add_argument("--make-spot-sizes", metavar="LTL2TGBA",
                    help="write --spot-sizes (default results/spot_sizes.json) with this binary")
    args = ap.parse_args(argv)
    if args.make_spot_sizes:
        path = args.spot_sizes or args.out / "spot_sizes.json"
        texts = [t for items in families(args.quick, *_random_args(args)).values()
                 for _, t in items]
        path.write_text(json.dumps(spot_sizes(args.make_spot_sizes, texts), indent=1) + "\n",
                        encoding="utf-8")
        return 0
    random_count = _random_args(args)[0]
    spot = json.loads(args.spot_sizes.read_text(encoding="utf-8")) if args.spot_sizes else {}

    result: dict[str, Any] = {
        "date": _dt.datetime.now().isoformat(timespec="seconds"),
        "machine": {"platform": platform.platform(), "python": platform.python_version(),
                    "cpus": os.cpu_count()},
        "runs": args.runs, "quick": args.quick, "lassos": args.lassos,
        "random_count": random_count, "random_seeds": args.seeds, "families": {},
    }
    translate(parse("G(a -> F b) & GF c"))  # warm-up: the parser and the BDD library load
    everything = []
    for family, items in families(args.quick, random_count, args.seeds).items():
        records = []
        for k, (label, text) in enumerate(items):
            r = {"label": label, **measure(text, args.runs, args.timeout, args.lassos, k)}
            if text in spot:
                r["spot_states"] = spot[text]["states"]
                r["spot_complete_states"] = spot[text]["complete_states"]
            records.append(r)
            everything.append({"family": family, **r})
            print(f"{family:28} {label:28} {_time_cell(r):>9} ms  {r.get('states', '-'):>4} "
                  f"states  {r.get('acceptance', '')}  {'; '.join(r.get('problems', []))}",
                  flush=True)
        result["families"][family] = records
    random_family = f"random, size {RANDOM_SIZE}, 4 atoms"
    result["summary"] = {
        "random": _summary(result["families"][random_family]),
        "all": _summary(everything),
    }
    result["spot_totals"] = _spot_totals(everything)
    result["machine"]["compiled_modules"] = len(compiled_modules())
    timed = [r for r in everything if r["time"] is not None]
    result["slowest"] = sorted(timed, key=lambda r: -r["time"])[:5]
    if args.baseline:
        result["baseline"] = _baseline(args.baseline, everything)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "ltl.json").write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    write_markdown(args.out / "ltl.md", result)
    print(json.dumps(result["summary"], indent=1))
    return 0 if result["summary"]["all"]["disagreements"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
