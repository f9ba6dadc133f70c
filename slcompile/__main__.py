"""``python -m slcompile``: the command line."""

from slcompile.cli import run

run()
