"""``slcompile retarget CLIPS.glb --to AVATAR -o OUT.glb``: the command line of retargeting
(registered in :mod:`slcompile.cli`).

Notes on what could not be mapped go to stderr; a rig that cannot be used (not readable, not
recognised, no hands) or a clips file without our skeleton is an error with exit code 1.
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from slcompile import errors
from slcompile.cli import CONTEXT, _guard, _report


@click.command("retarget", context_settings=CONTEXT)
@click.argument("clips", type=click.Path(dir_okay=False))
@click.option("--to", "avatar", required=True, type=click.Path(dir_okay=False),
              help="The avatar to animate: a .glb, .vrm or .gltf (embedded buffer) with an "
                   "H-Anim, HAnim 2.0, VRM 1.0, Mixamo or MakeHuman rig.")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="OUT.glb or OUT.gltf: the avatar with the clips as its animations.")
@_guard
def retarget_command(clips: str, avatar: str, output: str) -> None:
    """Put the animations of CLIPS (written by `slcompile compile`) on another avatar."""
    from slcompile.api import write_output
    from slcompile.retarget import RetargetError, read_target_file, retarget

    suffix = Path(output).suffix.lower()
    if suffix not in (".glb", ".gltf"):
        raise click.BadParameter("the output must end in .glb or .gltf", param_hint="-o")
    try:
        data = Path(clips).read_bytes()
    except OSError as exc:
        _report([errors.error("SW446", f"cannot read {clips}: {exc.strerror}")], "slcompile",
                None)
        sys.exit(1)
    try:
        done = retarget(data, read_target_file(avatar))
    except RetargetError as exc:
        _report([exc.diagnostic], avatar if exc.diagnostic.code != "SW446" else clips, None)
        sys.exit(1)
    _report(done.notes, avatar, None)
    write_output(done.output, output)  # through a temporary file: never half a file
    count = len(done.output.document.get("animations", []))
    click.echo(f"{output}: {count} animations (rig: {done.rig.short})", err=True)
