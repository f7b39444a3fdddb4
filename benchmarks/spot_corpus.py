"""Make `tests/data/spot_formulas.tsv`: formulas as Spot prints them, and ours as Spot reads
them, each with Spot's reading in LBT's prefix notation (see `tests/test_ltl_spot_corpus.py`).

Needs Spot's command-line tools (randltl, genltl, ltlfilt), built outside the repository;
the tests only read the file it writes.

    python benchmarks/spot_corpus.py --spot-bin /path/to/spot/bin
"""

from __future__ import annotations

import argparse
import random
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mas_bdd.ltl import random_formula  # noqa: E402

# atom names that Spot's lexical rules treat specially, so our printer must quote them
TRICKY = ["a", "b", "c_1", "x.y", "X0", "F1", "Fa", "GFb", "U", "V", "xor", "TRUE", "false",
          "Ub", "aUb", "with space", 'q"t', "first_match", "W1", "G"]


def _run(binary: Path, args: list[str], stdin: str | None = None) -> list[str]:
    done = subprocess.run([str(binary), *args], input=stdin, capture_output=True, text=True,
                          check=True, timeout=600)
    return done.stdout.splitlines()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--spot-bin", type=Path, required=True, help="folder of Spot's binaries")
    ap.add_argument("--out", type=Path, default=ROOT / "tests" / "data" / "spot_formulas.tsv")
    ap.add_argument("--count", type=int, default=400, help="formulas of each origin")
    args = ap.parse_args(argv)
    spot = args.spot_bin
    printed = _run(spot / "randltl", ["-n", str(args.count), "--seed", "1", "--tree-size=5..20",
                                      "a", "b", "c", "p0", "FGx"])
    printed += _run(spot / "genltl", ["--dac-patterns", "--eh-patterns", "--sb-patterns"])
    rng = random.Random(2)
    ours = [str(random_formula(rng, rng.randint(3, 18), rng.sample(TRICKY, 4)))
            for _ in range(args.count)]
    rows = ["# origin\ttext\tSpot's reading (LBT), made by benchmarks/spot_corpus.py"]
    for origin, texts in (("spot", printed), ("ours", ours)):
        lbt = _run(spot / "ltlfilt", ["--lbt", "-F", "-"], "\n".join(texts) + "\n")
        if len(lbt) != len(texts):
            raise SystemExit(f"ltlfilt read {len(lbt)} of {len(texts)} {origin} formulas")
        rows += [f"{origin}\t{t}\t{r}" for t, r in zip(texts, lbt, strict=True)]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(rows) + "\n", encoding="utf-8")
    print(f"{len(rows) - 1} formulas written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
