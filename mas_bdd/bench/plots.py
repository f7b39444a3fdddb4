"""A sweep's plots (matplotlib, the ``plot`` extra), from the medians.

When γ varies: γ against controller size and γ against synthesis time, one panel per
problem (and cell width η), one line per method and a dashed one for the proposed
method's pruned Ĉ_S (the paper's Fig. 1; an unrealisable point is a cross on the time
panel).  When the number of agents varies (a family):
synthesis time against agents on a log scale, one line per method (and γ, η), points
where a run finished without a controller ringed, runs that did not finish at the top
of the panel, marked by the cap that stopped them (a cross for
the time cap, a triangle for the memory cap).  Time axes start at zero (linear) and log
axes have plain tick labels.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mas_bdd.bench.records import label as method_label
from mas_bdd.sim.figures import available, figure, save, styled


def _by(rows: list[dict[str, Any]], *keys: str) -> dict[tuple, list[dict[str, Any]]]:
    """Rows grouped by ``keys``; the key "method" is the method as tables name it
    (:func:`~mas_bdd.bench.records.label`: with the sequential method's condition)."""
    out: dict[tuple, list[dict[str, Any]]] = {}
    for r in rows:
        out.setdefault(tuple(method_label(r) if k == "method" else r[k] for k in keys),
                       []).append(r)
    return out


def _gamma_plots(prefix: Path, rows: list[dict[str, Any]]) -> list[Path]:
    panels = {k: v for k, v in _by(rows, "spec", "agents", "eta").items()
              if len({r["gamma"] for r in v}) > 1}
    if not panels:
        return []
    written = []
    for what, label in (("size", "controller size (state-input pairs)"),
                        ("time", "synthesis time (s)")):
        fig = figure(figsize=(5.5 * len(panels) + 1, 4), layout="constrained")
        axes = fig.subplots(1, len(panels), squeeze=False)
        for ax, ((spec, _, eta), mine) in zip(axes[0], panels.items(), strict=True):
            for (method,), pts in _by(mine, "method").items():
                pts = sorted(pts, key=lambda r: r["gamma"])
                if what == "size":
                    xy = [(r["gamma"], r["size"]) for r in pts if r["size"] is not None]
                else:
                    xy = [(r["gamma"], r["time_total"]) for r in pts
                          if r["time_total"] is not None]
                if not xy:
                    continue
                (line,) = ax.plot(*zip(*xy, strict=True), "o-", label=method, markersize=4)
                pruned = [(r["gamma"], r["safety_size"]) for r in pts
                          if r["safety_size"] is not None]
                if what == "size" and method == "proposed" and pruned:
                    ax.plot(*zip(*pruned, strict=True), "s--", color=line.get_color(),
                            markersize=3, label="proposed Ĉ_S (pruned by the barriers)")
                lost = [(r["gamma"], r["time_total"]) for r in pts
                        if r["size"] is None and r["time_total"] is not None]
                if what == "time" and lost:
                    ax.plot(*zip(*lost, strict=True), "x", color=line.get_color(),
                            markersize=9, label=f"{method}: unrealisable")
            ax.set_title(spec if eta is None else f"{spec}, η = {eta:g}")
            ax.set_xlabel("γ")
            ax.set_ylabel(label)
            ax.set_ylim(bottom=0)
            ax.grid(alpha=0.3)
        _legend(fig, axes[0])
        path = prefix.with_name(f"{prefix.name}-gamma-{what}.png")
        save(fig, path)
        written.append(path)
    return written


def _legend(fig: Any, axes: Any) -> None:
    """One legend for the panels, right of them (off the curves)."""
    seen: dict[str, Any] = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(label, handle)
    if seen:
        fig.legend(list(seen.values()), list(seen), loc="outside right upper")


CAPS = {"timeout": ("x", "time cap"), "out-of-memory": ("v", "memory cap")}
"""How a run that did not finish is marked, by the cap that stopped it."""


def _agents_plot(prefix: Path, rows: list[dict[str, Any]], config: dict[str, Any]
                 ) -> list[Path]:
    panels = {k: v for k, v in _by(rows, "source").items()
              if len({r["agents"] for r in v}) > 1}
    if not panels:
        return []
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    timeout, memory = config["timeout"], config.get("memory_gb")
    caps = {"timeout": f"{timeout:g} s", "out-of-memory": f"{memory:g} GiB" if memory else ""}
    fig = figure(figsize=(5.5 * len(panels) + 1.5, 4), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)
    for ax, ((source,), mine) in zip(axes[0], panels.items(), strict=True):
        gammas = len({r["gamma"] for r in mine}) > 1
        etas = len({r["eta"] for r in mine}) > 1
        top = max([timeout] + [r["time_total"] for r in mine if r["time_total"] is not None])
        for (method, gamma, eta), pts in _by(mine, "method", "gamma", "eta").items():
            pts = sorted(pts, key=lambda r: r["agents"])
            name = method + (f", γ = {gamma:g}" if gammas else "") + (
                f", η = {'spec' if eta is None else format(eta, 'g')}" if etas else "")
            xy = [(r["agents"], r["time_total"]) for r in pts if r["time_total"] is not None]
            color = None
            if xy:
                (line,) = ax.plot(*zip(*xy, strict=True), "o-", label=name, markersize=4)
                color = line.get_color()
            failed = [(r["agents"], r["time_total"]) for r in pts
                      if r["time_total"] is not None and r["status"] != "ok"]
            if failed:  # finished without a controller (in some run): its time, ringed
                ax.plot(*zip(*failed, strict=True), "o", markersize=10, color=color,
                        markerfacecolor="none", linestyle="none",
                        label=f"{name}: no controller (unrealisable)")
            for status, (marker, cap) in CAPS.items():
                lost = [r["agents"] for r in pts if r["time_total"] is None
                        and r["status"].endswith(status)]
                if lost:
                    limit = f" ({caps[status]})" if caps[status] else ""
                    ax.plot(lost, [top] * len(lost), marker, color=color, markersize=9,
                            linestyle="none", label=f"{name}: not finished, {cap}{limit}")
        ax.set_yscale("log")
        ax.yaxis.set_major_formatter(ScalarFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_title(source)
        ax.set_xlabel("agents")
        ax.set_ylabel("synthesis time (s)")
        ax.xaxis.get_major_locator().set_params(integer=True)
        ax.grid(alpha=0.3, which="both")
    _legend(fig, axes[0])
    path = prefix.with_name(f"{prefix.name}-agents-time.png")
    save(fig, path)
    return [path]


@styled
def plot_all(prefix: Path, data: dict[str, Any]) -> list[Path]:
    """The plots the sweep's medians call for; none without matplotlib."""
    if not available():
        return []
    rows = data["medians"]
    return _gamma_plots(prefix, rows) + _agents_plot(prefix, rows, data["config"])
