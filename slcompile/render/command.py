"""``slcompile render``: the command line of contact sheets (registered in :mod:`slcompile.cli`,
whose input options, avatar and timing options it shares)."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from slcompile.api import atomic_write
from slcompile.cli import (CONTEXT, _avatar_or_exit, _body_options, _guard,
                           _inputs_and_inline, _report, _sources)
from slcompile.render.sheet import MAX_FRAMES, MAX_ROWS_PER_PAGE

VIEW_CHOICES = {"front": ("front",), "side": ("side",), "both": ("front", "side")}


@click.command("render", context_settings=CONTEXT)
@_sources
@_body_options
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="SHEET.png (more rows than a page holds: SHEET-1.png, SHEET-2.png, ...).")
@click.option("--frames", type=click.IntRange(1, MAX_FRAMES), default=None,
              help="Poses per sign [default: the ends of its holds and movements, at most 6].")
@click.option("--view", type=click.Choice(sorted(VIEW_CHOICES)), default="both",
              show_default=True, help="Front, side, or both stacked.")
@click.option("--cell", type=click.IntRange(96, 1024), default=256, show_default=True,
              help="The side of a cell in pixels.")
@click.option("--rows-per-page", type=click.IntRange(1, MAX_ROWS_PER_PAGE),
              default=MAX_ROWS_PER_PAGE, show_default=True,
              help="Signs on one PNG (fewer if a page would pass 30,000 pixels).")
@_guard
def render_command(inputs, inline, fmt, max_bytes, avatar, fps, speed, left_handed, output,
                   frames, view, cell, rows_per_page) -> None:
    """Draw a contact sheet (-o SHEET.png): each sign of INPUTS in one row, its SignWriting
    and its key poses on the avatar, from the front and the side."""
    from slcompile.pipeline import CompileOptions
    from slcompile.render.sheet import SheetOptions, png_bytes, render_sheets

    if not inputs and not inline:
        raise click.UsageError("give INPUTS or --fsw TEXT")
    if Path(output).suffix.lower() != ".png":
        raise click.BadParameter("the sheet must end in .png", param_hint="-o")
    documents, texts = _inputs_and_inline(inputs, inline, fmt, max_bytes)
    body = _avatar_or_exit(avatar)
    rendered = render_sheets(
        documents, body, SheetOptions(frames=frames, views=VIEW_CHOICES[view], cell=cell,
                                      rows_per_page=rows_per_page),
        CompileOptions(fps=fps, speed=speed, left_handed=left_handed))
    for document, text, found in zip(documents, texts, rendered.per_document):
        _report(found, document.name, text)
    if not rendered.pages:
        click.echo("slcompile: nothing to draw: no sign could be compiled", err=True)
        sys.exit(1)
    paths = page_paths(Path(output), len(rendered.pages))
    for page, path in zip(rendered.pages, paths):
        atomic_write(path, png_bytes(page.image))  # no half-written sheet on a crash
    signs = sum(len(page.rows) for page in rendered.pages)
    click.echo(f"{', '.join(map(str, paths))}: {signs} sign{'s' * (signs != 1)}"
               + (f", {len(rendered.failed)} not compiled" if rendered.failed else ""),
               err=True)
    failed = len(rendered.failed) + sum(d.is_error for found in rendered.per_document
                                        for d in found)
    sys.exit(1 if failed else 0)


def page_paths(output: Path, pages: int) -> list[Path]:
    """``output`` itself for one page; ``NAME-1.png``, ``NAME-2.png``, ... for more."""
    if pages == 1:
        return [output]
    return [output.with_name(f"{output.stem}-{n}{output.suffix}") for n in range(1, pages + 1)]
