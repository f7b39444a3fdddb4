"""The command line: exit status 0/1/2, one-paragraph errors naming file and field, no
traceback, and the files a successful run writes."""

from __future__ import annotations

import gc
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from spec_edits import PAPER, altered

from mas_bdd.cli import main

ROOT = Path(__file__).resolve().parent.parent
SPECS = ROOT / "specs"
TASK1 = 'task = "F t1 & G !(obs1 | obs2)"'
T1 = "t1 = [[8.5, 10.5], [8.5, 10.5]]"
# t1 walled in by obstacles two cells thick (an input moves an agent up to two cells)
WALLED = ((T1, f"{T1}\nwall1 = [[6.6, 8.4], [6.6, 10.5]]\nwall2 = [[6.6, 10.5], [6.6, 8.4]]"),
          (TASK1, 'task = "F t1 & G !(obs1 | obs2 | wall1 | wall2)"'))
SMALL = ((T1, "t1 = [[8.6, 9.4], [8.6, 9.4]]"),)  # inside one cell: inner approximation empty
CLOSE = (("initial = [10, 0]", "initial = [2, 0]"),)  # ‖c1 − c2‖∞ = 2 < 3 + 2·1/2


def run(capsys, *argv: str | Path) -> tuple[int, str, str]:
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "Exception ignored" not in err, err
    return rc, out, err


def one_paragraph(err: str, caret: bool = False) -> str:
    """The single error paragraph; a caret display (indented lines) may follow it."""
    lines = err.rstrip("\n").split("\n")
    assert lines[0].startswith("mas-bdd"), err
    assert all(line.startswith("  ") for line in lines[1:]), err
    assert (len(lines) == 3) if caret else (len(lines) == 1), err
    return lines[0]


def input_error(capsys, tmp_path, *edits, caret=False, args=()) -> str:
    path = altered(tmp_path, *edits)
    rc, out, err = run(capsys, "run", path, "--out", tmp_path / "out", *args)
    assert rc == 2, err
    assert out == ""
    msg = one_paragraph(err, caret)
    assert msg.startswith(f"mas-bdd: {path}: "), msg
    return msg


@pytest.mark.parametrize(
    ("edits", "field", "words"),
    [
        ([(TASK1, 'task = "F t9 & G !(obs1 | obs2)"')], "agents[0].task", "'t9'"),
        ([("eta = [1, 1]", "eta = 0")], "arena.eta", "must be positive"),
        ([("eta = [1, 1]", "eta = -1")], "arena.eta", "must be positive"),
        ([("eta = [1, 1]", 'eta = "one"')], "arena.eta", "expected a positive number"),
        ([("initial = [10, 0]", "initial = [20, 0]")], "agents[1].initial", "outside the grid"),
        ([("initial = [0, 0]", "initial = [3, 3]")], "agents[0].initial",
         "lies in region 'obs1', which its task avoids"),
        ([("initial = [0, 0]", "initial = [0, 0]\nspeed = 3")], "agents[0].speed",
         "unknown field"),
        ([("[[agents]]", "[[agentz]]"), ("[[agents]]", "[[agentz]]")], "agentz",
         "did you mean 'agents'"),
        ([("distance = 3 ", 'distance = "3" ')], "barrier.distance", "expected a number"),
        ([("gamma = 0.5", "gamma = 1.5")], "barrier.gamma", "must lie in (0, 1)"),
        ([('dynamics = "single_integrator"', 'dynamics = "unicycle"')], "arena.dynamics",
         "unknown dynamics 'unicycle'"),
        ([('pairs = "all"', 'pairs = [["a1", "a3"]]')], "barrier.pairs[0]", "'a3'"),
        ([('name = "a2"', 'name = "a1"')], "agents[1].name", "must be distinct"),
        ([("t2 = [[-0.5, 1.5]", "t2 = [[1.5, -0.5]")], "regions.t2[0]", "exceeds"),
    ],
)
def test_input_errors_exit_2_naming_file_and_field(capsys, tmp_path, edits, field, words):
    msg = input_error(capsys, tmp_path, *edits)
    assert f"field {field!r}: " in msg
    assert words in msg


def test_missing_agents(capsys, tmp_path):
    text = PAPER[: PAPER.index("[[agents]]")] + PAPER[PAPER.index("[barrier]"):]
    path = tmp_path / "spec.toml"
    path.write_text(text.replace('pairs = "all"', ""))
    rc, out, err = run(capsys, "run", path)
    assert rc == 2
    assert one_paragraph(err) == (f"mas-bdd: {path}: field 'agents': expected at least one "
                                  "[[agents]] table, got none")


def test_ltl_syntax_error_shows_the_position(capsys, tmp_path):
    msg = input_error(capsys, tmp_path, (TASK1, 'task = "F t1 & G !(obs1 | "'), caret=True)
    assert "field 'agents[0].task': LTL syntax error at line 1, column 18" in msg
    _, err = main(["run", str(tmp_path / "spec.toml")]), capsys.readouterr().err
    assert err.splitlines()[2] == "  " + " " * 17 + "^"


def test_spot_style_gf_is_read_as_operators(capsys, tmp_path):
    # `GF t1` and `GFt1` read as `G F t1` (as in Spot); a bad bound is a syntax error
    assert run(capsys, "translate", "GFt1 | FG t3") == run(capsys, "translate",
                                                           "G F t1 | F G t3")
    msg = input_error(capsys, tmp_path, (TASK1, 'task = "F t1 & G[3..2] t1"'), caret=True)
    assert "field 'agents[0].task': LTL syntax error at line 1, column 8" in msg
    assert "lower bound 3 is above the upper bound 2" in msg


def test_toml_syntax_error_names_the_line(capsys, tmp_path):
    msg = input_error(capsys, tmp_path, ("distance = 3 ", "distance = = 3 "), caret=True)
    assert msg.endswith(": line 30, column 12: not valid TOML: Invalid value")


def test_missing_file(capsys, tmp_path):
    rc, _, err = run(capsys, "run", tmp_path / "none.toml")
    assert rc == 2 and one_paragraph(err).endswith("none.toml: no such file")


@pytest.mark.parametrize(("value", "words"), [("1.5", "must lie in (0, 1), got 1.5"),
                                               ("0", "must lie in (0, 1), got 0"),
                                               ("one", "expected a number in (0, 1)"),
                                               ("nan", "must lie in (0, 1)")])
def test_gamma_option_out_of_range(capsys, value, words):
    rc, out, err = run(capsys, "run", SPECS / "paper-2-agents.toml", "--gamma", value)
    assert rc == 2 and out == ""
    msg = one_paragraph(err)
    assert "argument --gamma" in msg and words in msg


def test_eta_layout_and_reorder_options(capsys, tmp_path):
    """--layout and --reorder change the BDD variable order, not the controller; --eta
    refines every grid (more cells: a larger domain)."""
    def summary(*args) -> dict:
        out = tmp_path / "_".join(a.strip("-") for a in args) if args else tmp_path / "ref"
        rc, _, err = run(capsys, "run", SPECS / "paper-2-agents.toml", "--quiet", "--out", out,
                         *args)
        assert rc == 0, err
        return json.loads((out / "summary.json").read_text())

    ref = summary()
    assert (ref["layout"], ref["reordering"]) == ("agents", False)
    assert ref["eta"] == {"a1": [1.0, 1.0], "a2": [1.0, 1.0]}
    for args, key, value in ((("--layout", "interleaved"), "layout", "interleaved"),
                             (("--reorder",), "reordering", True)):
        got = summary(*args)
        assert got[key] == value
        assert got["controller"]["bdd_nodes"] != ref["controller"]["bdd_nodes"]  # other order
        assert [got["controller"][k] for k in ("size", "domain")] == [
            ref["controller"][k] for k in ("size", "domain")]  # the same controller
    fine = summary("--eta", "0.5")
    assert fine["eta"] == {"a1": [0.5, 0.5], "a2": [0.5, 0.5]}
    assert fine["controller"]["domain"] > 10 * ref["controller"]["domain"]
    rc, out, err = run(capsys, "run", SPECS / "paper-2-agents.toml", "--eta", "0.3")
    assert rc == 2 and out == ""
    assert "the eta override 0.3 does not fit the grid of agents[0]" in one_paragraph(err)
    rc, _, err = run(capsys, "run", SPECS / "paper-2-agents.toml", "--eta", "-1")
    assert rc == 2 and "argument --eta" in one_paragraph(err)


def test_usage_errors_exit_2(capsys):
    rc, _, err = run(capsys, "run", SPECS / "paper-2-agents.toml", "--method", "best")
    assert rc == 2 and "argument --method" in one_paragraph(err)
    rc, _, err = run(capsys, "run", SPECS / "paper-2-agents.toml", "--seed", "-1")
    assert rc == 2 and "argument --seed" in one_paragraph(err)
    rc, _, err = run(capsys)
    assert rc == 2 and one_paragraph(err).startswith("mas-bdd: ")


def test_out_must_be_a_folder(capsys, tmp_path):
    (tmp_path / "file").write_text("")
    rc, _, err = run(capsys, "run", SPECS / "paper-2-agents.toml", "--out", tmp_path / "file")
    assert rc == 2 and "is not a folder" in one_paragraph(err)


def unrealisable(capsys, tmp_path, *edits) -> str:
    path = altered(tmp_path, *edits)
    rc, out, err = run(capsys, "run", path, "--out", tmp_path / "out")
    assert rc == 1, err
    msg = one_paragraph(err)
    assert msg.startswith(f"mas-bdd: {path}: proposed method: unrealisable — the domain became "
                          "empty at step ")
    row = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert row["realizable"] is False and row["controller"] is None
    assert f"'{row['failed_step']}'" in msg
    assert "wrote" in out
    return msg


def test_unrealisable_walled_in_target_fails_locally(capsys, tmp_path):
    msg = unrealisable(capsys, tmp_path, *WALLED)
    assert "step 'local': agent 'a1'" in msg


def test_unrealisable_target_smaller_than_a_cell_fails_locally(capsys, tmp_path):
    msg = unrealisable(capsys, tmp_path, *SMALL)
    assert "step 'local': agent 'a1'" in msg
    assert "region 't1', which agent 'a1' must reach, contains no whole cell" in msg


def test_unrealisable_agents_starting_too_close_fail_at_composition(capsys, tmp_path):
    # ‖c1 − c2‖∞ = 2 < d + L·η_max/2 = 3 + 2·1/2 = 4
    msg = unrealisable(capsys, tmp_path, *CLOSE)
    assert "step 'compose'" in msg and "safe set" in msg


def test_unrealisable_jointly_fails_globally(capsys, tmp_path):
    # a2 must stay in t1 for ever, a1 must visit t1, and they must keep 3 apart
    msg = unrealisable(capsys, tmp_path,
                       ('initial = [10, 0]\ntask = "F t2 & G !(obs1 | obs2)"',
                        'initial = [10, 10]\ntask = "G t1"'))
    assert "step 'global'" in msg


def test_translate_command(capsys):
    rc, out, err = run(capsys, "translate", "F a & G !b")
    assert rc == 0 and err == "" and out
    rc, out, err = run(capsys, "translate", "F (a")
    assert rc == 2 and "column 5" in one_paragraph(err, caret=True)
    rc, out, err = run(capsys, "translate", "G F a")
    assert rc == 0 and "Buchi" in out


def test_translate_takes_a_formula_or_a_file(capsys, tmp_path):
    rc, out, err = run(capsys, "translate", "--stats")
    assert rc == 2 and out == ""
    assert "one of the arguments formula -F/--file is required" in one_paragraph(err)
    (tmp_path / "f.ltl").write_text("F a\n")
    rc, out, err = run(capsys, "translate", "G b", "-F", tmp_path / "f.ltl")
    assert rc == 2 and out == ""
    assert "argument -F/--file: not allowed with argument formula" in one_paragraph(err)


def test_success_both_methods(capsys, tmp_path):
    out_dir = tmp_path / "out"
    rc, out, err = run(capsys, "run", SPECS / "paper-2-agents.toml", "--method", "both",
                       "--out", out_dir)
    assert rc == 0, err
    assert err == ""
    rows = json.loads((out_dir / "summary.json").read_text())
    assert isinstance(rows, list) and [r["method"] for r in rows] == ["proposed", "monolithic"]
    for r in rows:
        assert r["spec"] == str(SPECS / "paper-2-agents.toml")
        assert r["agents"] == ["a1", "a2"]
        assert r["realizable"] is True and r["gamma"] == 0.5
        assert set(r["times"]) == {"abstraction", "translation", "local", "compose", "global",
                                   "total"}
        assert all(isinstance(t, float) and t >= 0 for t in r["times"].values())
        assert set(r["controller"]) == {"size", "domain", "product_states", "bdd_nodes"}
        assert all(isinstance(v, int) and v > 0 for v in r["controller"].values())
        sim = r["simulation"]
        assert set(sim) == {"steps", "min_distance", "reached", "obstacle_hits", "visits"}
        assert sim["reached"] == {"a1": True, "a2": True}
        assert sim["min_distance"] >= 3 and sim["obstacle_hits"] == 0 and sim["steps"] > 0
        assert r["backend"] in ("dd.cudd", "dd.autoref")
    # the summary is checked above; the figures need matplotlib: a visible skip without it
    pytest.importorskip("matplotlib", reason="the PNG figures need matplotlib")
    for m in ("proposed", "monolithic"):
        for kind in ("trajectories", "distances"):
            png = out_dir / f"{kind}-{m}.png"
            assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# --- in a separate process: nothing but the message may reach stderr -----------------

def subprocess_run(*argv: str | Path, console_script: bool = False
                   ) -> subprocess.CompletedProcess:
    if console_script:
        script = Path(sys.executable).with_name("mas-bdd")
        if not script.exists():
            pytest.skip("the mas-bdd console script is not installed next to this python")
        cmd = [str(script)]
    else:
        cmd = [sys.executable, "-m", "mas_bdd.cli"]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run([*cmd, *map(str, argv)], capture_output=True, text=True,
                          timeout=120, env=env, cwd=ROOT)


def test_subprocess_input_error_has_no_traceback(tmp_path):
    path = altered(tmp_path, ("initial = [0, 0]", "initial = [3, 3]"))
    p = subprocess_run("run", path, "--out", tmp_path / "out")
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr == (f"mas-bdd: {path}: field 'agents[0].initial': agent 'a1': initial "
                        "state (3.0, 3.0) lies in region 'obs1', which its task avoids\n")


def test_subprocess_unrealisable_has_no_traceback(tmp_path):
    path = altered(tmp_path, *SMALL)
    p = subprocess_run("run", path, "--out", tmp_path / "out")
    assert p.returncode == 1
    assert p.stderr.count("\n") == 1 and "Traceback" not in p.stderr, p.stderr
    assert p.stderr.startswith(f"mas-bdd: {path}: proposed method: unrealisable")


def test_console_script_bad_toml(tmp_path):
    path = altered(tmp_path, ("[arena]", "[arena"))
    p = subprocess_run("run", path, console_script=True)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert p.stderr.startswith(f"mas-bdd: {path}: line 5, column 7: not valid TOML")


def test_no_bdd_manager_is_left_to_the_cycle_collector(capsys, tmp_path, monkeypatch):
    # CUDD complains on stderr ("Still N nodes referenced upon shutdown") when the cycle
    # collector frees a manager before its nodes; main() must leave nothing to collect.
    seen = []
    monkeypatch.setattr(sys, "unraisablehook", seen.append)
    specs = [altered(tmp_path, *edits, name=f"{k}.toml")
             for k, edits in enumerate((CLOSE, SMALL, WALLED))]
    for spec in specs:
        main(["run", str(spec), "--out", str(tmp_path / "out")])
        gc.collect()
    capsys.readouterr()
    assert not seen, [str(u.exc_value) for u in seen]


def test_translate_formats_and_automaton_command(capsys, tmp_path):
    rc, out, err = run(capsys, "translate", "G F a & G F b", "-o", tmp_path / "a.hoa")
    assert rc == 0 and err == ""
    hoa = (tmp_path / "a.hoa").read_text()
    assert hoa.startswith("HOA: v1") and "Inf(0)" in hoa and hoa.rstrip().endswith("--END--")
    rc, out, _ = run(capsys, "translate", "F a & G !b", "--format", "json")
    assert rc == 0 and json.loads(out)["aps"] == ["a", "b"]
    rc, out, _ = run(capsys, "automaton", tmp_path / "a.hoa", "--format", "dot")
    assert rc == 0 and out.startswith("digraph")
    (tmp_path / "bad.hoa").write_text("HOA: v1\n--BODY--\n")
    rc, _, err = run(capsys, "automaton", tmp_path / "bad.hoa")
    assert rc == 2 and "line" in err and "Traceback" not in err
    rc, _, err = run(capsys, "automaton", tmp_path / "none.hoa")
    assert rc == 2 and "none.hoa" in err
