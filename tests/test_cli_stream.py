"""`mas-bdd translate -F FILE`: one formula per line into one HOA stream (read back and
checked against the LTL semantics), `--stats` CSV, and errors naming FILE:LINE."""

from __future__ import annotations

import csv
import io
import subprocess
import sys

import pytest
from test_cli import ROOT, one_paragraph, run
from test_translate_spot import assert_means

from mas_bdd.automata import read_hoa_stream
from mas_bdd.ltl import parse
from mas_bdd.translate import translate

FORMULAS = ["F a & G !b", "G F a", "F G a | G F b", "a U X b"]
FILE = f"""# reach-avoid, recurrence, a parity task, until
{FORMULAS[0]}

{FORMULAS[1]}
   # an indented comment
  {FORMULAS[2]}
{FORMULAS[3]}
"""


@pytest.fixture
def formulas(tmp_path):
    path = tmp_path / "tasks.ltl"
    path.write_text(FILE)
    return path


def check_stream(out: str) -> None:
    """One automaton per formula, in order, each named by its formula and meaning it."""
    automata = read_hoa_stream(out)
    assert len(automata) == len(FORMULAS)
    names = [line for line in out.splitlines() if line.startswith("name:")]
    assert names == [f'name: "{f}"' for f in FORMULAS]
    for aut, f in zip(automata, FORMULAS, strict=True):
        assert_means(aut, f)


def test_file_becomes_one_hoa_stream(capsys, formulas):
    rc, out, err = run(capsys, "translate", "-F", formulas)
    assert rc == 0 and err == ""
    check_stream(out)


def test_stdin_and_output_file(capsys, monkeypatch, tmp_path):
    monkeypatch.setattr(sys, "stdin", io.StringIO(FILE))
    rc, out, err = run(capsys, "translate", "-F", "-", "-o", tmp_path / "all.hoa")
    assert rc == 0 and out == "" and err == ""
    check_stream((tmp_path / "all.hoa").read_text())


def test_backend_applies_to_every_line(capsys, monkeypatch, formulas):
    monkeypatch.setitem(sys.modules, "spot", None)  # `import spot` fails
    rc, out, err = run(capsys, "translate", "-F", formulas, "--backend", "spot")
    assert rc == 2 and out == ""
    assert one_paragraph(err).startswith(f"mas-bdd: {formulas}:2: backend 'spot' needs Spot")
    rc, out, _ = run(capsys, "translate", "-F", formulas, "--backend", "auto")
    assert rc == 0
    check_stream(out)


def test_dot_stream(capsys, formulas):
    rc, out, _ = run(capsys, "translate", "-F", formulas, "--format", "dot")
    assert rc == 0
    heads = [line for line in out.splitlines() if line.startswith("digraph")]
    assert heads == [f'digraph "{f}" {{' for f in FORMULAS]


@pytest.mark.parametrize("fmt", ["json", "svg"])
def test_one_automaton_formats_are_refused_with_a_file(capsys, formulas, fmt):
    rc, out, err = run(capsys, "translate", "-F", formulas, "--format", fmt)
    assert rc == 2 and out == ""
    assert one_paragraph(err) == (f"mas-bdd: --format {fmt} holds one automaton; with -F use "
                                  "--format hoa or dot, or --stats")


def stats(out: str) -> list[list[str]]:
    rows = list(csv.reader(io.StringIO(out)))
    assert rows[0] == ["formula", "states", "acc_sets", "acceptance", "seconds"]
    return rows[1:]


def test_stats(capsys, formulas):
    rc, out, err = run(capsys, "translate", "-F", formulas, "--stats")
    assert rc == 0 and err == ""
    rows = stats(out)
    for (text, states, sets, name, seconds), f in zip(rows, FORMULAS, strict=True):
        assert text == f
        aut = translate(f)
        assert int(states) == aut.num_states and int(sets) == aut.acceptance.num_sets
        assert name == aut.acceptance.kind.value
        assert float(seconds) >= 0
    assert {r[3] for r in rows} == {"Buchi", "parity min even"}


def test_stats_of_one_formula_quotes_csv(capsys):
    # The formula as printed (Spot syntax); CSV quotes it when it holds quotes or commas.
    rc, out, _ = run(capsys, "translate", 'F "a,b" & G !c', "--stats")
    assert rc == 0
    assert out.splitlines()[1].startswith('"F ""a,b"" & G !c",3,1,Buchi,')
    assert stats(out)[0][0] == str(parse('F "a,b" & G !c'))


def test_stats_and_format_exclude_each_other(capsys, formulas):
    rc, _, err = run(capsys, "translate", "-F", formulas, "--stats", "--format", "dot")
    assert rc == 2 and "argument --format: not allowed with argument --stats" in one_paragraph(err)


def test_no_formulas(capsys, tmp_path):
    path = tmp_path / "empty.ltl"
    path.write_text("# nothing yet\n\n")
    rc, out, err = run(capsys, "translate", "-F", path)
    assert rc == 0 and out == "" and err == ""
    rc, out, _ = run(capsys, "translate", "-F", path, "--stats")
    assert rc == 0 and stats(out) == []


def test_syntax_error_names_file_and_line(capsys, tmp_path):
    path = tmp_path / "bad.ltl"
    path.write_text("F a\n# fine so far\n   G (a U\nthis line is never read (\n")
    rc, out, err = run(capsys, "translate", "-F", path)
    assert rc == 2 and out == ""
    assert one_paragraph(err, caret=True) == (
        f"mas-bdd: {path}:3: LTL syntax error at column 10: unexpected end of formula, "
        "expected a formula")
    # the line as in the file, the caret under the column
    assert err.splitlines()[1:] == ["     G (a U", "  " + " " * 9 + "^"]


def test_unreadable_files(capsys, tmp_path):
    rc, out, err = run(capsys, "translate", "-F", tmp_path / "none.ltl")
    assert rc == 2 and out == ""
    assert one_paragraph(err) == f"mas-bdd: {tmp_path / 'none.ltl'}: No such file or directory"
    (tmp_path / "latin1.ltl").write_bytes("F caf\xe9\n".encode("latin-1"))
    rc, _, err = run(capsys, "translate", "-F", tmp_path / "latin1.ltl")
    assert rc == 2
    assert one_paragraph(err).startswith(f"mas-bdd: {tmp_path / 'latin1.ltl'}: cannot decode")


def mas_bdd(*argv: str, stdin: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mas_bdd.cli", *argv], input=stdin,
                          capture_output=True, text=True, timeout=120, cwd=ROOT)


def test_subprocess_pipe():
    p = mas_bdd("translate", "-F", "-", stdin=FILE)
    assert p.returncode == 0 and p.stderr == ""
    check_stream(p.stdout)
    p = mas_bdd("translate", "-F", "-", stdin="F a\nG !\n")
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr == ("mas-bdd: <stdin>:2: LTL syntax error at column 4: unexpected end of "
                        "formula, expected a formula\n  G !\n     ^\n")


def test_transition_based_output_has_marks_on_edges_and_the_same_language(capsys, formulas):
    rc, out, _ = run(capsys, "translate", "GF a & GF b", "--transition-based")
    assert rc == 0
    (aut,) = read_hoa_stream(out)
    assert aut.edge_marks is not None and aut.num_states == 2  # state-based needs 3
    assert_means(aut, "GF a & GF b")
    rc, out, _ = run(capsys, "translate", "-F", formulas, "--transition-based", "--stats")
    rc_sb, out_sb, _ = run(capsys, "translate", "-F", formulas, "--stats")
    assert rc == rc_sb == 0
    edges = [int(r["states"]) for r in csv.DictReader(io.StringIO(out))]
    states = [int(r["states"]) for r in csv.DictReader(io.StringIO(out_sb))]
    assert len(edges) == len(states) and all(e <= s for e, s in zip(edges, states, strict=True))
