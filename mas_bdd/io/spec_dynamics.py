"""The ``dynamics`` field of a spec's arena or agent: a built-in model, affine dynamics, or
a user's ``f`` and growth bound named ``module:function``.

A declared invariance is checked by random shifts before it is used.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from mas_bdd.abstraction import (
    Affine,
    Continuous,
    Dynamics,
    Grid,
    dcdc,
    integrator,
    omnidirectional,
    single_integrator,
    unicycle,
    vehicle,
)
from mas_bdd.io.spec_reader import Reader, SpecError, show

DYNAMICS = {"type", "A", "B", "c"}
MAX_SUBSTEPS = 10_000  # RK4 steps per sampling period, each over every (cell, input)
CONTINUOUS = {  # type name -> model function, and whether it takes the state dimension
    "vehicle": (vehicle, False), "unicycle": (unicycle, False),
    "omnidirectional": (omnidirectional, False), "dcdc": (dcdc, False),
    "integrator": (integrator, True),
}


def read_dynamics(r: Reader, value: Any, field: str, grid: Grid, inputs: np.ndarray,
                  base: Path) -> Dynamics:
    """``"single_integrator"``, or a table: ``type = "affine"`` with A, B (and c); a
    built-in continuous model (CONTINUOUS) with ``tau`` and optionally ``disturbance``
    and ``substeps``; or ``type = "python"`` with ``f`` and ``growth`` named
    ``module:function`` (imported, never evaluated; modules next to the spec file are
    found too) and optionally ``invariant``, the dimensions ``f`` ignores, which is
    refused when random shifts refute it."""
    dim = grid.dim
    if value == "single_integrator":
        return single_integrator(dim)
    if not isinstance(value, dict):
        what = f"unknown dynamics {value!r}" if isinstance(value, str) else (
            f"expected a dynamics name or table, got {show(value)}")
        raise r.fail(field, f"{what}; use \"single_integrator\" or a table with type = "
                     f"{' | '.join(repr(k) for k in ('affine', *CONTINUOUS, 'python'))}")
    kind = value.get("type")
    if kind == "affine":
        t = r.table(value, field, DYNAMICS)
        for key in ("A", "B"):
            if key not in t:
                raise r.fail(f"{field}.{key}", "missing (a list of rows)")
        try:
            return Affine(np.array(t["A"], dtype=float), np.array(t["B"], dtype=float),
                          None if "c" not in t else np.array(t["c"], dtype=float))
        except (ValueError, TypeError) as e:
            raise r.fail(field, f"not usable as affine dynamics: {e}") from None
    if kind not in (*CONTINUOUS, "python"):
        raise r.fail(f"{field}.type", f"expected one of "
                     f"{', '.join(repr(k) for k in ('affine', *CONTINUOUS, 'python'))}, "
                     f"got {show(kind)}")
    extra = {"f", "growth", "invariant"} if kind == "python" else set()
    t = r.table(value, field, {"type", "tau", "disturbance", "substeps"} | extra)
    if "tau" not in t and (kind == "python" or _needs_tau(CONTINUOUS[kind][0])):
        raise r.fail(f"{field}.tau", "missing (the sampling time)")
    options: dict[str, Any] = {}
    if "tau" in t:
        options["tau"] = r.number(t["tau"], f"{field}.tau", positive=True)
    if "disturbance" in t:
        w = t["disturbance"]
        options["disturbance"] = (r.number(w, f"{field}.disturbance") if not isinstance(w, list)
                                  else r.vector(w, f"{field}.disturbance", dim,
                                                what=" (one per state dimension)"))
    try:
        if kind == "python":
            f = _import(r, t.get("f"), f"{field}.f", base)
            growth = _import(r, t.get("growth"), f"{field}.growth", base)
            invariant = t.get("invariant", [])
            if (not isinstance(invariant, list) or len(set(map(repr, invariant))) != len(invariant)
                    or not all(isinstance(d, int) and not isinstance(d, bool) and 0 <= d < dim
                               for d in invariant)):
                raise r.fail(f"{field}.invariant", f"expected a list of distinct dimensions in "
                             f"0..{dim - 1}, got {show(invariant)}")
            model = Continuous(f, growth, options.pop("tau"), dim, inputs.shape[1], **options,
                               invariant=tuple(invariant))
            _check_invariance(r, f"{field}.invariant", model, grid, inputs)
        else:
            make, takes_dim = CONTINUOUS[kind]
            model = make(**options, **({"dim": dim} if takes_dim else {}))
        if "substeps" in t:
            steps = t["substeps"]
            if (isinstance(steps, bool) or not isinstance(steps, int) or steps < 1
                    or steps > MAX_SUBSTEPS):
                raise r.fail(f"{field}.substeps", f"expected an integer from 1 to "
                             f"{MAX_SUBSTEPS:,}, got {show(steps)}")
            model = dataclasses.replace(model, substeps=steps)
    except SpecError:
        raise
    except ValueError as e:
        raise r.fail(field, str(e)) from None
    return model


def _check_invariance(r: Reader, field: str, model: Continuous, grid: Grid,
                      inputs: np.ndarray) -> None:
    """Refuse a declared invariance that random shifts over the grid's box refute."""
    try:
        found = model.refute_invariance(grid.edge, grid.edge + np.asarray(grid.eta) * grid.shape,
                                        inputs)
    except (ValueError, TypeError, ArithmeticError, LookupError, AttributeError) as e:
        raise r.fail(field, f"f failed on the states drawn to check the invariance: "
                     f"{type(e).__name__}: {e}") from None
    if found is not None:
        d, x, u, shift = found
        raise r.fail(field, f"f depends on dimension {d}, declared invariant: shifting "
                     f"x = {np.round(x, 6).tolist()} by {shift:.6g} along it changes f under "
                     f"u = {np.round(u, 6).tolist()}")


def _needs_tau(make: Callable[..., Any]) -> bool:
    """Whether a built-in model has no default sampling time."""
    tau = inspect.signature(make).parameters["tau"]
    return tau.default is inspect.Parameter.empty


def _import(r: Reader, name: Any, field: str, base: Path) -> Callable[..., Any]:
    """The callable ``module:function``, imported (with the spec's folder searched too)."""
    text = r.text(name, field) if name is not None else None
    if text is None:
        raise r.fail(field, "missing (a callable named module:function)")
    module, _, attr = text.partition(":")
    if not module or not attr or not all(p.isidentifier() for p in (*module.split("."),
                                                                     *attr.split("."))):
        raise r.fail(field, f"expected module:function (e.g. mymodels:car), got {text!r}")
    sys.path.insert(0, str(base))
    try:
        obj: Any = importlib.import_module(module)
    except Exception as e:  # an import runs user code: any failure is bad input here
        raise r.fail(field, f"cannot import {module!r}: {type(e).__name__}: {e}") from None
    finally:
        sys.path.remove(str(base))
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise r.fail(field, f"module {module!r} has no {attr!r}")
        obj = getattr(obj, part)
    if not callable(obj):
        raise r.fail(field, f"{text!r} is not callable")
    return obj
