"""Spec files in, result files and controller files out (and controller files back in).

Names are imported from their modules on first use (``mas_bdd.io.families`` alone, for
``mas-bdd gen``, does not load the synthesis layers).
"""

from mas_bdd._lazy import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(__name__, globals(), {
    "mas_bdd.io.controller_file": ("ControllerFileError", "LoadedController",
                                   "load_controller", "save_controller"),
    "mas_bdd.io.families": ("FAMILIES", "FamilyError", "family_text", "ring_swap",
                            "write_family"),
    "mas_bdd.io.results": ("simulation_summary", "summary", "write_json"),
    "mas_bdd.io.spec": ("SpecError", "load_spec", "spec_error"),
})
