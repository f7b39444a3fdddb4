"""matplotlib for the figures of runs and sweeps: loaded only when a figure is drawn,
without pyplot (a figure and the Agg canvas are all a file needs), with font fallback
for names outside Latin script, and saved atomically.

matplotlib is optional (the ``plot`` extra); :func:`available` tells whether it loads.
"""

from __future__ import annotations

import functools
import importlib.util
import re
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from mas_bdd.files import atomic_open

FALLBACK_FONTS = ("DejaVu Sans", "Noto Sans", "Noto Sans CJK SC", "Noto Sans CJK JP",
                  "Noto Sans Arabic", "Noto Sans Devanagari", "WenQuanYi Zen Hei",
                  "Droid Sans Fallback", "Arial Unicode MS", "Segoe UI Symbol")
"""Families tried in turn for each glyph (those installed)."""
DPI = 120
T = TypeVar("T")
_GLYPH = re.compile(r"Glyph (\d+) .*missing from")


def available() -> bool:
    """Whether matplotlib can be imported (the ``plot`` extra)."""
    return importlib.util.find_spec("matplotlib") is not None


def animation_available() -> bool:
    """Whether animated GIFs can be written (matplotlib with Pillow)."""
    return available() and importlib.util.find_spec("PIL") is not None


@functools.cache
def _fonts() -> dict[str, Any]:
    """rc settings for font fallback over the installed :data:`FALLBACK_FONTS`."""
    from matplotlib import font_manager

    installed = {f.name for f in font_manager.fontManager.ttflist}
    families = [f for f in FALLBACK_FONTS if f in installed]
    return {"font.family": families} if families else {}


def styled(draw: Callable[..., T]) -> Callable[..., T]:
    """``draw`` (which makes and saves figures) with font fallback, in an rc context:
    the caller's matplotlib settings are left as they were."""
    @functools.wraps(draw)
    def styled_draw(*args: Any, **kwargs: Any) -> T:
        if not available():  # draw says what it does without matplotlib
            return draw(*args, **kwargs)
        import matplotlib

        with matplotlib.rc_context(_fonts()):
            return draw(*args, **kwargs)
    return styled_draw


def figure(**kwargs: Any) -> Any:
    """A new matplotlib ``Figure`` on the Agg canvas (``kwargs`` as for ``Figure``)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def save(fig: Any, path: Path, **kwargs: Any) -> None:
    """Write ``fig`` as PNG to ``path`` atomically, cropped to what it draws (unless a
    layout engine places it); glyphs no installed font has are one warning (naming
    them), not one per glyph."""
    missing: set[str] = set()
    if fig.get_layout_engine() is None:
        kwargs.setdefault("bbox_inches", "tight")
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        with atomic_open(path, "wb") as f:
            fig.savefig(f, format="png", dpi=DPI, **kwargs)
    for w in seen:
        m = _GLYPH.search(str(w.message))
        if m:
            missing.add(chr(int(m.group(1))))
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if missing:
        warnings.warn(f"{path}: no installed font has the characters "
                      f"{''.join(sorted(missing))}; they show as boxes", stacklevel=2)
