"""The HTML player of compiled signs (``slcompile preview``): one self-contained page with the
avatar, the signs' SignWriting and readings, playback controls and keyboard fingerspelling.
:mod:`.page` builds it, :mod:`.signwriting` lays out the symbols and cuts the fonts,
:mod:`.command` is the command line; the browser side is ``template/``, three.js is ``vendor/``.
"""

from slcompile.preview.page import Preview, build_preview

__all__ = ["Preview", "build_preview"]
