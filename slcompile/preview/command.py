"""``slcompile preview``: the command line of the preview page (registered in
:mod:`slcompile.cli`, whose input and timing options it shares; reach it through
``slcompile.cli.main``, as the two modules import each other)."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from slcompile import errors
from slcompile.api import atomic_write
from slcompile.cli import (_NO_MESH, CONTEXT, _avatar_or_exit, _body_options, _guard,
                           _inputs_and_inline, _report, _sources)

PAGE_SUFFIXES = (".html", ".htm")


@click.command("preview", context_settings=CONTEXT)
@_sources
@_body_options
@_NO_MESH
@click.option("-o", "--output", required=True, type=click.Path(allow_dash=True),
              help="PAGE.html (`-` writes the page to stdout).")
@click.option("--alphabet", default="ase", show_default=True,
              help="The manual alphabet the keyboard fingerspells (lexicon/alphabets).")
@click.option("--title", default="slcompile preview", show_default=True,
              help="The page's title.")
@_guard
def preview_command(inputs, inline, fmt, max_bytes, avatar, no_mesh, fps, speed, left_handed,
                    output, alphabet, title) -> None:
    """Write an HTML page (-o PAGE.html) that plays the signs of INPUTS on the avatar.

    The page is self-contained (three.js, the fonts and the .glb inside) and works offline,
    from file:// or any static server.
    """
    from slcompile.lexicon.alphabets import alphabet_codes
    from slcompile.pipeline import CompileOptions
    from slcompile.preview.page import build_preview
    from slcompile.preview.signwriting import FontsMissing

    if not inputs and not inline:
        raise click.UsageError("give INPUTS or --fsw TEXT")
    if output != "-" and Path(output).suffix.lower() not in PAGE_SUFFIXES:
        raise click.BadParameter("the page must end in .html", param_hint="-o")
    if alphabet not in alphabet_codes():
        raise click.BadParameter(f"no alphabet {alphabet!r}; known: "
                                 f"{', '.join(alphabet_codes())}", param_hint="--alphabet")
    documents, texts = _inputs_and_inline(inputs, inline, fmt, max_bytes)
    body = _avatar_or_exit(avatar)
    options = CompileOptions(fps=fps, speed=speed, left_handed=left_handed)
    try:
        preview = build_preview(documents, texts, avatar=body, mesh=not no_mesh,
                                options=options, alphabet=alphabet, title=title)
    except FontsMissing as exc:
        _report([errors.error("SW420", str(exc),
                              hint="install the signwriting package (pip install "
                                   "signwriting==0.1.19): the page draws with its fonts")],
                "slcompile", None)
        sys.exit(1)
    for document, text, found in zip(documents, texts, preview.per_document):
        _report(found, document.name, text)
    if preview.clips == 0:
        click.echo("slcompile: nothing to show: no sign could be compiled", err=True)
        sys.exit(1)
    _write_page(preview.html, output)
    if output != "-":
        click.echo(f"{output}: {preview.clips} animations"
                   + (f", {len(preview.failed)} signs not compiled" if preview.failed else ""),
                   err=True)
    failed = len(preview.failed) + sum(d.is_error for d in preview.diagnostics)
    sys.exit(1 if failed else 0)


def _write_page(page: str, path: str) -> None:
    if path == "-":
        sys.stdout.write(page)
        sys.stdout.flush()
        return
    atomic_write(Path(path), page.encode("utf-8"))  # no half-written page on a crash
