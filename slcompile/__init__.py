"""slcompile: written sign language (SignWriting) in, glTF 2.0 animation out.

The public API (``docs/api.md``; semantic versioning applies to what ``__all__`` lists):
:func:`compile`, :func:`build`, :func:`build_file`, :func:`parse` and :func:`analyse` with
:class:`Options` and :class:`CompileError` from :mod:`slcompile.api`, and the notation helpers,
each a thin re-export of the stage that does the work.
"""

__version__ = "0.2.0"

import sys as _sys  # noqa: E402
import types as _types  # noqa: E402


class _Package(_types.ModuleType):
    """Keeps ``slcompile.analyse`` the API function.  The analysis stage is the subpackage of
    the same name, and importing a submodule sets it as an attribute of its package; this
    refuses that one assignment (the stage stays importable: ``from slcompile.analyse import
    ...`` reads ``sys.modules``)."""

    def __setattr__(self, name, value):
        if name == "analyse" and isinstance(value, _types.ModuleType):
            return
        super().__setattr__(name, value)


_sys.modules[__name__].__class__ = _Package

from slcompile.errors import Diagnostic, SlcompileError, Span  # noqa: E402
from slcompile.syntax import detect_format  # noqa: E402
from slcompile.syntax.fsw import compose_sign, compose_text, read_sign  # noqa: E402
from slcompile.syntax.swu import fsw_from_swu, swu_from_fsw  # noqa: E402
from slcompile.api import (  # noqa: E402
    Build, CompileError, Options, analyse, build, build_file, compile, parse,
)

__all__ = [
    "Build",
    "CompileError",
    "Diagnostic",
    "Options",
    "SlcompileError",
    "Span",
    "__version__",
    "analyse",
    "build",
    "build_file",
    "compile",
    "compose_sign",
    "compose_text",
    "detect_format",
    "fsw_from_swu",
    "parse",
    "read_sign",
    "swu_from_fsw",
]
