"""Build of mas_bdd: the pure-Python package (pyproject.toml), and the modules of
`COMPILED` (the LTL translator's) also compiled by Cython into C extensions from the
same source.

Python imports a module's extension before its source, and the translator then takes
about a fifth less time; no line differs, so neither do the results (a test compares the
automata of both). Without a C compiler, or with MAS_BDD_PURE_PYTHON=1 in the environment,
the package is pure Python. The build records the hash of each compiled module's source
(`SOURCES`), so that `mas_bdd/_compiled.py` can use an extension only with the source it
was built from: an edited module runs as edited until the next build.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from setuptools import setup
from setuptools.command.build_ext import build_ext

COMPILED = [
    f"mas_bdd/{module}.py" for module in (
        "automata/automaton", "automata/digraph",
        "ltl/formula", "ltl/hierarchy", "ltl/lalr", "ltl/lexer", "ltl/reduce",
        "ltl/rewrite", "ltl/semantics",
        "translate/dpa", "translate/dpa_af", "translate/dpa_bound", "translate/dpa_edges",
        "translate/dpa_ldba", "translate/dpa_master", "translate/dpa_product",
        "translate/dpa_reduce", "translate/minimize", "translate/native",
        "translate/progression", "translate/recurrence", "translate/weak",
    )
]
SOURCES = "mas_bdd/_compiled_sources.json"


class BuildRecorded(build_ext):
    """build_ext on every core, writing `SOURCES` (module -> sha256 of its .py) for the
    extensions it built or found up to date; one that failed to compile is left out."""

    def finalize_options(self) -> None:
        super().finalize_options()
        if not self.parallel:
            self.parallel = os.cpu_count() or 1

    def run(self) -> None:
        self._built: dict[str, str] = {}
        super().run()
        text = json.dumps(self._built, indent=1, sort_keys=True) + "\n"
        for root in {self.build_lib, "."} if self.inplace else {self.build_lib}:
            (Path(root) / SOURCES).write_text(text)

    def build_extension(self, ext) -> None:  # noqa: ANN001 (setuptools' Extension)
        super().build_extension(ext)  # raises if it fails
        source = Path(ext.name.replace(".", "/") + ".py")
        self._built[ext.name] = hashlib.sha256(source.read_bytes()).hexdigest()


def extensions() -> list:
    """The extensions of `COMPILED`, optional (a module that fails to compile stays pure
    Python); none if pure Python is asked for or Cython is missing."""
    Path(SOURCES).unlink(missing_ok=True)  # no record: no extension is used
    if os.environ.get("MAS_BDD_PURE_PYTHON") == "1":
        return []
    try:
        from Cython.Build import cythonize
    except ImportError:
        return []
    # annotation_typing off: annotations stay hints, as in Python (no C types from them)
    # force: the C of every module from its source as it is now, whatever the files' times
    # (an edited source older than its C, as `cp -p` or `tar -x` leave it, would otherwise
    # keep its old extension, under the new source's hash)
    built = cythonize(COMPILED, build_dir="build/cython", quiet=True, force=True,
                      compiler_directives={"language_level": 3, "annotation_typing": False})
    for extension in built:
        extension.optional = True
    return built


setup(ext_modules=extensions(), cmdclass={"build_ext": BuildRecorded})
