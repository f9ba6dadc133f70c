"""The HTML player of compiled signs (``slcompile preview``): one self-contained page with the
avatar, the signs' SignWriting and readings, playback controls and keyboard fingerspelling.
:mod:`.page` builds it, :mod:`.signwriting` lays out the symbols and cuts the fonts,
:mod:`.command` is the command line; the browser side is ``template/``, three.js is ``vendor/``.
"""

__all__ = ["Preview", "build_preview"]


def __getattr__(name: str):
    # on first use: the command line imports this package's command at start-up, and the
    # page's imports (the whole compiler) are not needed until a page is built
    if name in __all__:
        from slcompile.preview import page

        return getattr(page, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
