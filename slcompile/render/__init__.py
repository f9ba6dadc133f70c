"""Contact sheets of compiled signs, drawn on the CPU (``slcompile render``).

:func:`render_sheets` compiles documents and draws one row per sign: its SignWriting (the
``signwriting`` package's visualizer) beside its key poses on the avatar, front and side, with
the gloss and the symbols of each pose.  Poses: :mod:`slcompile.render.poses`; drawing (with
matplotlib's Agg): :mod:`slcompile.render.draw`; layout and pages:
:mod:`slcompile.render.sheet`; the command: :mod:`slcompile.render.command`.
"""

from slcompile.render.sheet import Rendered, SheetOptions, layout, png_bytes, render_sheets

__all__ = ["Rendered", "SheetOptions", "layout", "png_bytes", "render_sheets"]
