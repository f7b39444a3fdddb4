"""Dynamics in spec files: built-in continuous models, user models by importable name,
and every bad input named by its field (exit status 2 from the command line)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from spec_edits import SPECS, altered

from mas_bdd.abstraction import Continuous
from mas_bdd.cli import main
from mas_bdd.io import SpecError, load_spec, spec_error
from mas_bdd.mas import ProblemError, synthesize

DYN = 'dynamics = "single_integrator"'
MODELS = Path(__file__).parent / "models" / "user_models.py"


def user_spec(tmp_path: Path, table: str) -> Path:
    shutil.copy(MODELS, tmp_path / "user_models.py")
    return altered(tmp_path, (DYN, f"dynamics = {table}"))


def test_shipped_scots_specs_load():
    vehicle = load_spec(SPECS / "vehicle-maze.toml").agents[0]
    assert vehicle.grid.shape == (51, 51, 35) and len(vehicle.inputs) == 49
    assert isinstance(vehicle.dynamics, Continuous) and vehicle.dynamics.tau == 0.3
    dcdc = load_spec(SPECS / "dcdc.toml").agents[0]
    assert dcdc.grid.shape == (801, 801) and len(dcdc.inputs) == 2


def test_user_model_by_importable_name(tmp_path):
    path = user_spec(tmp_path, '{ type = "python", f = "user_models:drift", '
                               'growth = "user_models:drift_bound", tau = 1.0, substeps = 2 }')
    problem = load_spec(path)
    model = problem.agents[0].dynamics
    assert isinstance(model, Continuous) and model.substeps == 2
    assert np.allclose(model.step(np.array([1.0, 2.0]), np.array([1.0, -1.0])), [2.0, 1.0])
    result = synthesize(problem)
    assert result.realizable


def test_builtin_model_options(tmp_path):
    path = altered(tmp_path, (DYN, 'dynamics = { type = "integrator", tau = 1.0, '
                                   'disturbance = [0.01, 0.0] }'))
    model = load_spec(path).agents[0].dynamics
    assert model.tau == 1.0 and model.disturbance == (0.01, 0.0)


@pytest.mark.parametrize(("table", "field", "words"), [
    ('{ type = "vehicle", tau = 0 }', "arena.dynamics.tau", "must be positive"),
    ('{ type = "vehicle", tau = -0.3 }', "arena.dynamics.tau", "must be positive"),
    ('{ type = "integrator", tau = 1, substeps = 0 }', "arena.dynamics.substeps",
     "an integer from 1 to"),
    ('{ type = "integrator", tau = 1, disturbance = -1 }', "arena.dynamics", "nonnegative"),
    ('{ type = "integrator", tau = 1, speed = 2 }', "arena.dynamics.speed", "unknown field"),
    ('{ type = "warp", tau = 1 }', "arena.dynamics.type", "'warp'"),
    ('{ type = "python", f = "user_models:drift", growth = "user_models:drift_bound" }',
     "arena.dynamics.tau", "missing"),
    ('{ type = "python", f = "no_such_module:f", growth = "user_models:drift_bound", '
     'tau = 1 }', "arena.dynamics.f", "cannot import 'no_such_module'"),
    ('{ type = "python", f = "user_models:nothing", growth = "user_models:drift_bound", '
     'tau = 1 }', "arena.dynamics.f", "has no 'nothing'"),
    ('{ type = "python", f = "user_models:raise_on_import", '
     'growth = "user_models:drift_bound", tau = 1 }', "arena.dynamics.f", "not callable"),
    ('{ type = "python", f = "os.system(1)", growth = "user_models:drift_bound", tau = 1 }',
     "arena.dynamics.f", "module:function"),
])
def test_bad_dynamics_are_named_when_loading(tmp_path, table, field, words):
    with pytest.raises(SpecError) as info:
        load_spec(user_spec(tmp_path, table))
    assert info.value.field == field and words in info.value.message, str(info.value)


@pytest.mark.parametrize(("f", "growth", "words"), [
    ("drift", "negative_bound", "negative off-diagonal"),
    ("drift", "wrong_shape_bound", "growth returned shape"),
    ("nan_field", "drift_bound", "NaN"),
])
def test_bad_user_models_are_named_by_the_pipeline(tmp_path, capsys, f, growth, words):
    path = user_spec(tmp_path, f'{{ type = "python", f = "user_models:{f}", '
                               f'growth = "user_models:{growth}", tau = 1.0 }}')
    problem = load_spec(path)
    with pytest.raises(ProblemError) as info:
        synthesize(problem)
    e = spec_error(path, problem, info.value)
    assert e.field == "agents[0].dynamics" and words in str(e)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and words in err


HEADING = ('position_dims = [0, 1]\ninputs = { lower = [-1, -1, -0.2]',
           'periodic = [false, false, true]\nposition_dims = [0, 1]\n'
           'inputs = { lower = [-1, -1, -0.2]')
# eight heading cells of width pi/4 centred on -7pi/8 ... 7pi/8
EIGHT = ('lower = [0, 0, -0.4]\nupper = [10, 10, 0.4]\neta = [1, 1, 0.2]',
         'lower = [0, 0, -2.748893571891069]\nupper = [10, 10, 2.748893571891069]\n'
         'eta = [1, 1, 0.7853981633974483]')


def test_periodic_heading(tmp_path):
    text = (SPECS / "heterogeneous-2-agents.toml").read_text()
    for old, new in (EIGHT, HEADING):
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / "spec.toml"
    path.write_text(text)
    omni = load_spec(path).agents[1]
    assert omni.grid.wraps.tolist() == [False, False, True]
    assert omni.grid.periodic[2] == pytest.approx(2 * np.pi, abs=0)
    # a heading past pi lands in the first cells again
    assert omni.grid.cell_of(np.array([5.0, 5.0, np.pi + 0.1]))[2] == 0


def test_eta_override_keeps_the_period_of_the_spec(tmp_path):
    """``periodic = true`` is the span of the spec's own cells: an override whose cells
    divide the bounds but not that span is refused, not wrapped at a wrong period."""
    text = (SPECS / "heterogeneous-2-agents.toml").read_text()
    eighth = repr(np.pi / 8)
    plane = ('lower = [0, 0, -2.748893571891069]\n'
             f'upper = [{np.pi!r}, {np.pi!r}, 2.748893571891069]\n'
             f'eta = [{eighth}, {eighth}, 0.7853981633974483]')
    for old, new in (EIGHT, HEADING):
        text = text.replace(old, new)
    text = text.replace(EIGHT[1], plane).replace("upper = [10, 10]\neta = [1, 1]",
                                                 f"upper = [{np.pi!r}, {np.pi!r}]\n"
                                                 f"eta = [{eighth}, {eighth}]")
    path = tmp_path / "spec.toml"
    path.write_text(text)
    assert load_spec(path).agents[1].grid.periodic[2] == pytest.approx(2 * np.pi, abs=0)
    with pytest.raises(SpecError, match=r"the eta override 0.392699 does not fit the grid "
                       r"of agents\[1\]: .*period"):
        load_spec(path, eta=np.pi / 8)


@pytest.mark.parametrize(("value", "field", "words"), [
    ("[false, true]", "agents[1].periodic", "a list of 3 entries"),
    ("[false, false, -1]", "agents[1].periodic[2]", "must be positive"),
    ("[false, false, 7]", "agents[1].periodic", "period"),
])
def test_bad_periodic_fields(tmp_path, value, field, words):
    text = (SPECS / "heterogeneous-2-agents.toml").read_text()
    text = text.replace(EIGHT[0], EIGHT[1]).replace(
        HEADING[0], HEADING[1].replace("[false, false, true]", value))
    path = tmp_path / "spec.toml"
    path.write_text(text)
    with pytest.raises(SpecError) as info:
        load_spec(path)
    assert info.value.field == field and words in info.value.message, str(info.value)


def test_declared_invariance_is_used_when_it_holds_and_refused_when_refuted(tmp_path):
    table = ('{{ type = "python", f = "user_models:pendulum_like", tau = 0.5, '
             'growth = "user_models:pendulum_like_bound", invariant = [{}] }}')
    model = load_spec(user_spec(tmp_path, table.format(1))).agents[0].dynamics
    assert model.invariant == (1,)
    with pytest.raises(SpecError, match=r"dynamics.invariant': f depends on dimension 0, "
                                        r"declared invariant: shifting x = .* by "):
        load_spec(user_spec(tmp_path, table.format(0)))
    assert main(["run", str(user_spec(tmp_path, table.format(0))), "--quiet",
                 "--out", str(tmp_path / "out")]) == 2


@pytest.mark.parametrize("edit, message", [
    ((DYN, f"{DYN}\nbetween_samples = 1"), "arena.between_samples': expected true or false"),
    ((DYN, f"{DYN}\nbetween_samples = true"), "needs continuous-time dynamics"),
])
def test_between_samples_is_a_flag_for_continuous_models(tmp_path, edit, message):
    with pytest.raises(SpecError, match=message):
        load_spec(altered(tmp_path, edit))
