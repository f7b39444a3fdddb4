"""Benchmark sweeps (``mas-bdd bench``): tasks (:mod:`~mas_bdd.bench.grid`), one run in
a fresh process under limits (:mod:`~mas_bdd.bench.isolate`, the child side in
:mod:`~mas_bdd.bench.worker`), executors (:mod:`~mas_bdd.bench.executors`), records and
medians (:mod:`~mas_bdd.bench.records`), files (:mod:`~mas_bdd.bench.report`,
:mod:`~mas_bdd.bench.plots`), the machine (:mod:`~mas_bdd.bench.machine`) and the command
(:mod:`~mas_bdd.bench.cli`).

Nothing is imported here: the child, ``python -m mas_bdd.bench.worker``, must not find
its own module already imported by the package.
"""
