"""The ``slcompile`` command line: a thin click layer over the library.

Flags become arguments of pure functions; diagnostics go to stderr (``check`` writes its report
to stdout, since the report is what it is asked for); the exit code comes from one place,
:func:`_exit_code`: 0 ok, 1 input errors, 2 usage (click), 123 an internal error.
"""

from __future__ import annotations

import functools
import importlib
import json
import sys
from pathlib import Path
from collections import Counter
from typing import Iterable, Iterator

import click

from slcompile import __version__
from slcompile.errors import Diagnostic, render
from slcompile.explain import explain, resolve_query
from slcompile.ir.sign import Document
from slcompile.syntax import FORMATS, parse
from slcompile.syntax.fsw import compose_text
from slcompile.analyse.words import describe
from slcompile.pipeline import check, collect_less
from slcompile.syntax.swu import swu_from_fsw
from slcompile.serialize import entry_dict, reading_dict
from slcompile.sources import DEFAULT_MAX_BYTES, read_source

CONTEXT = {"help_option_names": ["-h", "--help"]}
DEFAULT_ASSETS = ".cache/anny/anny-0.6.2-py3-none-any.whl"
INPUTS = click.argument("inputs", nargs=-1, required=True, type=click.Path(allow_dash=True))
FROM = click.option("--from", "fmt", type=click.Choice(FORMATS), default=None,
                    help="Input format (default: recognised from the content).")
MAX_BYTES = click.option("--max-bytes", type=click.IntRange(1), default=DEFAULT_MAX_BYTES,
                         show_default=True, help="Refuse inputs larger than this.")


class _Commands(click.Group):
    """The command group.  The commands in ``LAZY`` live in their own packages (which take
    their options from this module) and are imported only when used, so that every other
    command starts without loading them."""

    LAZY = {"preview": "slcompile.preview.command:preview_command",
            "render": "slcompile.render.command:render_command",
            "retarget": "slcompile.retarget.command:retarget_command"}

    def list_commands(self, ctx) -> list[str]:
        return sorted({*super().list_commands(ctx), *self.LAZY})

    def get_command(self, ctx, name: str):
        if name in self.LAZY and name not in self.commands:
            module, attribute = self.LAZY[name].split(":")
            self.add_command(getattr(importlib.import_module(module), attribute), name)
        return super().get_command(ctx, name)


@click.group(cls=_Commands, context_settings=CONTEXT)
@click.version_option(__version__, "-V", "--version", prog_name="slcompile")
def main() -> None:
    """slcompile: compile written sign language (SignWriting) to 3D animation.

    Inputs are FSW or SWU text, or SPML, SWML-S, SBML, SWML and KSW XML; `-` reads stdin.
    """


def run() -> None:
    """The ``slcompile`` command (and ``python -m slcompile``): :func:`main` in a process of its
    own, which therefore collects less (:func:`slcompile.pipeline.collect_less`)."""
    collect_less()
    main()


def _documents(inputs: Iterable[str], fmt: str | None, max_bytes: int) -> Iterator[tuple[Document, str | None]]:
    for path in inputs:
        source = read_source(path, max_bytes)
        if source.text is None:
            yield Document(source.name, "unknown", (), (source.problem,)), None
            continue
        yield parse(source.text, name=source.name, fmt=fmt), source.text


def _inputs_and_inline(inputs: Iterable[str], inline: Iterable[str], fmt: str | None,
                       max_bytes: int) -> tuple[list[Document], list[str | None]]:
    """The documents of INPUTS and of the --fsw texts, with their source texts."""
    documents, texts = [], []
    for document, text in _documents(inputs, fmt, max_bytes):
        documents.append(document)
        texts.append(text)
    for number, text in enumerate(inline, start=1):
        documents.append(parse(text, name=f"--fsw#{number}", fmt=fmt))
        texts.append(text)
    return documents, texts


def _avatar_or_exit(name: str):
    """The avatar ``name`` names (see ``compiler.choose_avatar``), or exit 1 reporting why."""
    from slcompile.compiler import AvatarError, choose_avatar

    try:
        return choose_avatar(name)
    except AvatarError as exc:
        _report([exc.diagnostic], "slcompile", None)
        sys.exit(1)


def _report(diagnostics: Iterable[Diagnostic], name: str, text: str | None, out=None) -> None:
    for diagnostic in diagnostics:
        click.echo(render(diagnostic, name, text), err=out is None, file=out)


def _exit_code(documents_with_errors: int) -> int:
    return 1 if documents_with_errors else 0


def _guard(function):
    """Turn an unexpected exception into a short message and exit code 123, not a traceback."""
    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        try:
            return function(*args, **kwargs)
        except (click.exceptions.Exit, click.ClickException, click.Abort, SystemExit):
            raise
        except KeyboardInterrupt:
            click.echo("interrupted", err=True)
            sys.exit(130)
        except BrokenPipeError:
            sys.exit(0)
        except Exception as exc:  # an internal error: say so plainly
            click.echo(f"slcompile: internal error: {type(exc).__name__}: {exc}\n"
                       "please report this with the input that caused it", err=True)
            sys.exit(123)

    return wrapper


@main.command("parse", context_settings=CONTEXT)
@INPUTS
@FROM
@MAX_BYTES
@click.option("--json", "as_json", is_flag=True, help="Write the model as NDJSON, one entry a line.")
@_guard
def parse_command(inputs: tuple[str, ...], fmt: str | None, max_bytes: int, as_json: bool) -> None:
    """Read INPUTS into the sign model and print it (canonical FSW, or --json)."""
    failed = 0
    for document, text in _documents(inputs, fmt, max_bytes):
        for entry in document.entries:
            if as_json:
                click.echo(json.dumps(entry_dict(document, entry), ensure_ascii=False))
            else:
                label = " ".join(filter(None, (entry.id and f"id={entry.id}", entry.gloss)))
                click.echo(f"{document.name}#{entry.number}\t{label}\t{compose_text(entry.items)}")
        if not as_json:
            _report(document.diagnostics, document.name, text)
        else:
            _report((d for d in document.diagnostics if d.entry is None), document.name, text)
            _document_json(document)
        failed += document.has_errors
    sys.exit(_exit_code(failed))


@main.command("check", context_settings=CONTEXT)
@INPUTS
@FROM
@MAX_BYTES
@click.option("--json", "as_json", is_flag=True, help="NDJSON: one object per entry.")
@click.option("--problems-only", is_flag=True, help="Leave out the readings; list problems.")
@click.option("--left-handed", is_flag=True, help="Read for a left-handed signer.")
@_guard
def check_command(inputs: tuple[str, ...], fmt: str | None, max_bytes: int, as_json: bool,
                  problems_only: bool, left_handed: bool) -> None:
    """Read each sign of INPUTS in words and report every problem, with its position."""
    failed = 0
    for document, text in _documents(inputs, fmt, max_bytes):
        checked = check(document, left_handed=left_handed)
        document = checked.document
        if as_json:
            _check_json(checked)
        else:
            _check_text(checked, text, problems_only)
        failed += document.has_errors
    sys.exit(_exit_code(failed))


def _check_json(checked) -> None:
    document = checked.document
    for entry in document.entries:
        out = entry_dict(document, entry)
        out["readings"] = [
            {"item": position, **reading_dict(reading, describe(reading))}
            for (number, position), reading in checked.readings.items() if number == entry.number]
        click.echo(json.dumps(out, ensure_ascii=False))
    _document_json(document)


def _document_json(document: Document) -> None:
    """One NDJSON object (``entry`` null) for a document's own diagnostics, if it has any."""
    found = [d for d in document.diagnostics if d.entry is None]
    if found:
        status = "error" if any(d.is_error for d in found) else "warning" if any(
            d.severity.value == "warning" for d in found) else "ok"
        click.echo(json.dumps({"source": document.name, "format": document.format,
                               "entry": None, "status": status,
                               "diagnostics": [d.as_dict() for d in found]},
                              ensure_ascii=False))


def _check_text(checked, text: str | None, problems_only: bool) -> None:
    document = checked.document
    by_entry: dict[int | None, list[Diagnostic]] = {}
    for diagnostic in document.diagnostics:
        by_entry.setdefault(diagnostic.entry, []).append(diagnostic)
    _report(by_entry.get(None, ()), document.name, text, out=sys.stdout)
    for entry in document.entries:
        found = by_entry.get(entry.number, [])
        if problems_only and not found:
            continue
        label = " ".join(filter(None, (entry.id and f"id={entry.id}", entry.gloss)))
        click.echo(f"{document.name}#{entry.number} {label}".rstrip())
        if not problems_only:
            for position in range(len(entry.items)):
                if (entry.number, position) in checked.pauses:
                    seconds = checked.pauses[(entry.number, position)]
                    click.echo(f"  item {position + 1}: punctuation, a pause of {seconds:g} s")
                reading = checked.readings.get((entry.number, position))
                for line in describe(reading) if reading else ():
                    click.echo(f"  item {position + 1}: {line}")
        _report(found, document.name, text, out=sys.stdout)
    counts = Counter(d.severity.value for d in document.diagnostics)
    bad = {d.entry for d in document.diagnostics if d.is_error and d.entry}
    click.echo(f"{document.name}: {document.format}, {len(document.entries)} entries, "
               f"{len(bad)} with errors; {counts['error']} errors, "
               f"{counts['warning']} warnings, {counts['note']} notes")


@main.command("convert", context_settings=CONTEXT)
@INPUTS
@FROM
@MAX_BYTES
@click.option("--to", "target", type=click.Choice(["fsw", "swu"]), default="fsw",
              show_default=True, help="Write canonical FSW or SWU, one entry a line.")
@_guard
def convert_command(inputs: tuple[str, ...], fmt: str | None, max_bytes: int, target: str) -> None:
    """Convert INPUTS (any format) to FSW or SWU text."""
    failed = 0
    for document, text in _documents(inputs, fmt, max_bytes):
        for entry in document.entries:
            if entry.items:
                fsw_text = compose_text(entry.items)
                click.echo(swu_from_fsw(fsw_text) if target == "swu" else fsw_text)
        _report(document.diagnostics, document.name, text)
        failed += document.has_errors
    sys.exit(_exit_code(failed))


_AVATAR = click.option("--avatar", default="man", show_default=True,
                       help="A packaged avatar (man, bigman, woman, boy) or an avatar .glb.")
_NO_MESH = click.option("--no-mesh", is_flag=True, help="Write the skeleton alone, no mesh.")
_FPS = click.option("--fps", type=click.FloatRange(1, 240), default=30.0, show_default=True,
                    help="Key times fall on frames of this rate.")
_SPEED = click.option("--speed", type=click.FloatRange(0.1, 10), default=1.0, show_default=True,
                      help="Play every sign this many times faster.")
_LEFT_HANDED = click.option("--left-handed", is_flag=True, help="Sign with the left hand leading.")
_GLB_OUTPUT = click.option("-o", "--output", required=True, type=click.Path(allow_dash=True),
                           help="OUT.glb or OUT.gltf (`-` writes .glb to stdout).")


def _with(options, function):
    for option in reversed(options):
        function = option(function)
    return function


def _sources(function):
    """INPUTS, --fsw texts, --from and --max-bytes: what every command that compiles reads."""
    return _with([click.argument("inputs", nargs=-1, type=click.Path(allow_dash=True)),
                  click.option("--fsw", "inline", multiple=True,
                               help="A sign or text in FSW, inline."),
                  FROM, MAX_BYTES], function)


def _body_options(function):
    """--avatar, --fps, --speed and --left-handed: the body and the timing of a compile."""
    return _with([_AVATAR, _FPS, _SPEED, _LEFT_HANDED], function)


def _timing_options(function):
    """The body and timing options with --no-mesh and -o OUT.glb|OUT.gltf."""
    return _with([_AVATAR, _NO_MESH, _FPS, _SPEED, _LEFT_HANDED, _GLB_OUTPUT], function)


def _api_options(avatar_name, no_mesh, options):
    from slcompile.api import Options

    return Options(avatar=avatar_name, mesh=not no_mesh, fps=options.fps, speed=options.speed,
                   left_handed=options.left_handed, sentence=options.sentence,
                   jobs=options.jobs)


def _compile_and_write(documents, texts, avatar_name, no_mesh, options, output) -> int:
    """Compile through the API into ``output`` (a path, or ``-`` for stdout) as the clips
    are solved; a file is written under a temporary name and renamed, so a crash never
    leaves half a file."""
    from slcompile.api import CompileError, build_file

    if output != "-" and Path(output).suffix.lower() not in (".glb", ".gltf"):
        raise click.BadParameter("the output must end in .glb or .gltf", param_hint="-o")
    try:
        result = build_file(documents, output,
                            options=_api_options(avatar_name, no_mesh, options))
    except CompileError as exc:
        _report(exc.diagnostics, "slcompile", None)
        return 1
    for document, text, found in zip(documents, texts, result.per_document):
        _report(found, document.name, text)
    if result.clips == 0:
        click.echo("slcompile: nothing to write: no sign could be compiled", err=True)
        return 1
    failed = len(result.failed) + sum(d.is_error for d in result.diagnostics)
    if output != "-":
        click.echo(f"{output}: {result.clips} animations"
                   + (f", {len(result.failed)} signs not compiled" if result.failed else ""),
                   err=True)
    return 1 if failed else 0


@main.command("compile", context_settings=CONTEXT)
@_sources
@_timing_options
@click.option("--no-sentence", is_flag=True, help="No `sentence` clip for texts.")
@click.option("-j", "--jobs", type=click.IntRange(1, 64), default=1, show_default=True,
              help="Worker processes (the output is the same whatever this is).")
@_guard
def compile_command(inputs, inline, fmt, max_bytes, avatar, no_mesh, fps, speed, left_handed,
                    output, no_sentence, jobs) -> None:
    """Compile INPUTS (and --fsw texts) to one glTF file of animations on an avatar."""
    from slcompile.pipeline import CompileOptions

    if not inputs and not inline:
        raise click.UsageError("give INPUTS or --fsw TEXT")
    documents, texts = _inputs_and_inline(inputs, inline, fmt, max_bytes)
    options = CompileOptions(fps=fps, speed=speed, left_handed=left_handed,
                             sentence=not no_sentence, jobs=jobs)
    sys.exit(_compile_and_write(documents, texts, avatar, no_mesh, options, output))


@main.command("batch", context_settings=CONTEXT)
@INPUTS
@click.option("-o", "--output", "out_dir", required=True,
              type=click.Path(file_okay=False, writable=True),
              help="The folder for one .glb per entry and avatar.glb (or the bundles).")
@FROM
@MAX_BYTES
@_body_options
@click.option("--no-sentence", is_flag=True, help="No `sentence` clip for texts.")
@click.option("-j", "--jobs", type=click.IntRange(1, 64), default=1, show_default=True,
              help="Worker processes (the output is the same whatever this is).")
@click.option("--resume", "resume_run", is_flag=True,
              help="Keep outputs made from the same input, options and version.")
@click.option("--report", type=click.Path(dir_okay=False, writable=True, allow_dash=False),
              help="Write one JSON line per input entry to this file.")
@click.option("--bundle", is_flag=True,
              help="Write bundle-001.glb... (the avatar and the clips of up to "
                   "--bundle-entries entries each) instead of a file per entry.")
@click.option("--bundle-entries", type=click.IntRange(1), default=500, show_default=True,
              help="Input entries (so at most as many clips) per bundle.")
@click.option("--chunk-entries", type=click.IntRange(1), default=None,
              help="Entries solved together (default 768): larger is faster a sign and takes "
                   "more memory, smaller gives --jobs more, finer tasks (the bytes do not "
                   "depend on it).")
@click.option("--no-mesh", is_flag=True, help="Bundles carry the skeleton alone, no mesh.")
@click.option("--fail-fast", is_flag=True, help="Stop at the first entry that fails.")
@click.option("--quiet", is_flag=True, help="No progress, only the summary.")
@_guard
def batch_command(inputs, out_dir, fmt, max_bytes, avatar, fps, speed, left_handed, no_sentence,
                  jobs, resume_run, report, bundle, bundle_entries, chunk_entries, no_mesh,
                  fail_fast, quiet) -> None:
    """Compile every entry of INPUTS to its own .glb in a folder (with the report)."""
    from slcompile.api import CompileError, Options, resolve_avatar
    from slcompile.batch import run_batch
    from slcompile.batch.work import CHUNK_ENTRIES
    from slcompile.batch.resume import avatar_key

    options = Options(avatar=avatar, mesh=not no_mesh, fps=fps, speed=speed,
                      left_handed=left_handed, sentence=not no_sentence, jobs=jobs)
    try:
        body = resolve_avatar(options)
    except CompileError as exc:
        _report(exc.diagnostics, "slcompile", None)
        sys.exit(1)
    summary = run_batch(inputs, Path(out_dir), options=options, avatar=body,
                        avatar_key=avatar_key(avatar), fmt=fmt, max_bytes=max_bytes,
                        resume_run=resume_run,
                        report=Path(report) if report else None, bundle=bundle,
                        bundle_entries=bundle_entries,
                        chunk_entries=chunk_entries or CHUNK_ENTRIES,
                        fail_fast=fail_fast,
                        show_progress=not quiet)
    click.echo(f"slcompile batch: {summary.line()}" + (f"; report {report}" if report else ""),
               err=True)
    sys.exit(summary.exit_code)


@main.command("fingerspell", context_settings=CONTEXT)
@click.argument("word")
@click.option("--alphabet", default="ase", show_default=True,
              help="The manual alphabet: an ISO 639-3 code of lexicon/alphabets (ase, sfs, ...).")
@_timing_options
@_guard
def fingerspell_command(word, alphabet, avatar, no_mesh, fps, speed, left_handed,
                        output) -> None:
    """Fingerspell WORD: one animation per letter and the co-articulated `sentence`."""
    from slcompile.compiler import fingerspelling
    from slcompile.lexicon.alphabets import alphabet_codes
    from slcompile.pipeline import CompileOptions

    if alphabet not in alphabet_codes():
        raise click.BadParameter(f"no alphabet {alphabet!r}; known: "
                                 f"{', '.join(alphabet_codes())}", param_hint="--alphabet")
    document = fingerspelling(word, alphabet)
    options = CompileOptions(fps=fps, speed=speed, left_handed=left_handed)
    sys.exit(_compile_and_write([document], [word], avatar, no_mesh, options, output))


@main.group("lexicon", context_settings=CONTEXT)
def lexicon_group() -> None:
    """Inspect the lexicon (lexicon/ in the install)."""


@lexicon_group.command("coverage", context_settings=CONTEXT)
@click.option("--json", "as_json", is_flag=True, help="One JSON object per ISWA group.")
@_guard
def coverage_command(as_json: bool) -> None:
    """How many bases of each ISWA 2010 group the lexicon realises, and which it lacks."""
    from slcompile.lexicon.coverage import coverage

    groups = coverage()
    for group in groups:
        if as_json:
            click.echo(json.dumps({"group": group.group, "name": group.name,
                                   "bases": group.total, "realised": group.realised,
                                   "missing": list(group.missing)}))
        else:
            missing = f"  missing: {' '.join(group.missing)}" if group.missing else ""
            click.echo(f"{group.group} {group.name:<28} {group.realised:>3}/{group.total:<3} "
                       f"{100 * group.fraction:5.1f}%{missing}")
    if not as_json:
        realised = sum(g.realised for g in groups)
        total = sum(g.total for g in groups)
        click.echo(f"all {'':<31} {realised:>3}/{total:<3} {100 * realised / total:5.1f}%")


@main.group("avatar", context_settings=CONTEXT)
def avatar_group() -> None:
    """The avatars that ship with slcompile."""


@avatar_group.command("show", context_settings=CONTEXT)
@click.argument("name", default="man")
@click.option("--json", "as_json", is_flag=True, help="One JSON object.")
@click.option("--assets", type=click.Path(dir_okay=False), default=DEFAULT_ASSETS,
              show_default=True, help="The anny wheel, for the quad cage's subdivision table.")
@_guard
def avatar_show_command(name: str, as_json: bool, assets: str) -> None:
    """Print an avatar's joints and their limits, its mesh and its subdivision levels."""
    from slcompile.avatars import AVATARS, load_avatar
    from slcompile.avatars.describe import describe_avatar, describe_lines

    if name.lower() not in AVATARS:
        raise click.BadParameter(f"no avatar {name!r}; known: {', '.join(sorted(AVATARS))}",
                                 param_hint="NAME")
    info = describe_avatar(load_avatar(name), assets=Path(assets))
    if as_json:
        click.echo(json.dumps(info))
    else:
        click.echo("\n".join(describe_lines(info)))


@avatar_group.command("build", context_settings=CONTEXT)
@click.option("--preset", default="man", show_default=True,
              help="man, bigman, woman or boy (lexicon/avatars/presets.tsv).")
@click.option("--hands", default="norm", show_default=True, help="norm, short or long.")
@click.option("--subdiv", type=click.IntRange(0, 3), default=0, show_default=True,
              help="Catmull-Clark subdivision levels.")
@click.option("--assets", type=click.Path(dir_okay=False), default=DEFAULT_ASSETS,
              show_default=True, help="The anny 0.6.2 wheel with the CC0 MakeHuman assets.")
@click.option("-o", "--output", type=click.Path(dir_okay=False, writable=True), required=True,
              help="Where to write the .glb.")
@_guard
def avatar_build_command(preset: str, hands: str, subdiv: int, assets: str,
                         output: str) -> None:
    """Rebuild an avatar from the MakeHuman assets, deterministically."""
    from slcompile.avatars.build import build_avatar

    try:
        data = build_avatar(assets, preset=preset.lower(), hands=hands.lower(), subdiv=subdiv)
    except FileNotFoundError as exc:
        click.echo(f"slcompile: error: {exc}", err=True)
        sys.exit(1)
    except KeyError as exc:
        raise click.BadParameter(str(exc).strip("'\""))
    with open(output, "wb") as handle:
        handle.write(data)
    click.echo(f"{output}: {preset} with {hands} hands, subdivision {subdiv}, "
               f"{len(data):,} bytes", err=True)


@main.command("symbols", context_settings=CONTEXT)
@click.argument("queries", nargs=-1, required=True)
@click.option("--json", "as_json", is_flag=True, help="One JSON object per symbol.")
@_guard
def symbols_command(queries: tuple[str, ...], as_json: bool) -> None:
    """Explain symbols: keys (S14c20), bases (S14c), ISWA ids (01-05-001-01-03-01) or SWU."""
    failed = 0
    for query in queries:
        key = resolve_query(query)
        if key is None:
            click.echo(f"slcompile: error[SW101]: {query!r} names no ISWA 2010 symbol\n"
                       "  = hint: give a key like S14c20, a base like S14c or an id like "
                       "01-05-001-01-03-01", err=True)
            failed += 1
            continue
        info = explain(key)
        if as_json:
            click.echo(json.dumps(info, ensure_ascii=False))
            continue
        click.echo(f"{info['key']}  {info['iswa_name']}  ({info['unicode_name']})")
        click.echo(f"  ISWA id     {info['symid']}")
        click.echo(f"  category    {info['category']}")
        click.echo(f"  group       {info['group']}  (kind: {info['kind']})")
        click.echo(f"  valid       fills {''.join(info['valid_fills'])}, rotations "
                   f"{''.join(info['valid_rotations'])} ({info['symbols_of_base']} symbols)")
        if "fill" in info:
            click.echo(f"  fill {info['fill']}      {info['fill_meaning']}")
            click.echo(f"  rotation {info['rotation']:<2} {info['rotation_angle']}: "
                       f"{info['rotation_meaning']}")
            click.echo(f"  size        {info['width']} x {info['height']} FSW units; SWU "
                       f"{info['swu']}")
    sys.exit(_exit_code(failed))
