"""The command line, through click's CliRunner: exit codes, streams, stdin, every subcommand."""

import json

import pytest
from click.testing import CliRunner

from slcompile import __version__
from slcompile.cli import main

HELLO = "AS14c20S27106M518x529S14c20481x471S27106503x489"


@pytest.fixture
def run():
    def invoke(*args, input=None):
        return CliRunner().invoke(main, list(args), input=input, catch_exceptions=False)

    return invoke


def test_help_and_version(run):
    result = run("--help")
    assert result.exit_code == 0 and "parse" in result.output and "symbols" in result.output
    assert run("--version").output.strip() == f"slcompile, version {__version__}"
    assert run("parse", "-h").exit_code == 0


def test_usage_errors_exit_2(run):
    assert run("parse").exit_code == 2
    assert run("nonsense").exit_code == 2
    assert run("parse", "--from", "pdf", "x").exit_code == 2


def test_parse_stdin(run):
    result = run("parse", "-", input=HELLO + "\n")
    assert result.exit_code == 0
    assert result.stdout == f"<stdin>#1\t\t{HELLO}\n"


def test_parse_json_is_ndjson(run, tmp_path):
    path = tmp_path / "two.fsw"
    path.write_text(HELLO + "\n" + HELLO + " S38800464x496\n")
    result = run("parse", str(path), "--json")
    lines = [json.loads(line) for line in result.stdout.splitlines()]
    assert [line["entry"] for line in lines] == [1, 2]
    assert [item["type"] for item in lines[1]["items"]] == ["sign", "punctuation"]
    assert lines[0]["items"][0]["symbols"][0]["name"] == "Five Fingers Spread"


def test_bad_input_exits_1_with_diagnostic_on_stderr(run, tmp_path):
    path = tmp_path / "bad.fsw"
    path.write_text(HELLO + "\nM518x529S14c20481x471S27106503x889\n")
    result = run("parse", str(path))
    assert result.exit_code == 1
    assert f"{path}:2:32: error[SW102]" in result.stderr
    assert result.stdout.count("\n") == 2  # both entries listed, the bad one empty


def test_check_reports_and_summarises(run, tmp_path):
    path = tmp_path / "bad.fsw"
    path.write_text("M518x529S14c60481x471\n" + HELLO + "-C\n")
    result = run("check", str(path))
    assert result.exit_code == 1
    assert "error[SW101]" in result.stdout and "note[SW104]" in result.stdout
    assert "2 entries, 1 with errors; 1 errors, 0 warnings, 1 notes" in result.stdout


def test_check_json(run):
    result = run("check", "--json", "-", input="M518x529S14c60481x471\n")
    (line,) = [json.loads(x) for x in result.stdout.splitlines()]
    assert line["status"] == "error" and line["diagnostics"][0]["code"] == "SW101"
    assert line["diagnostics"][0]["column"] == 9


def test_missing_file_exits_1(run, tmp_path):
    result = run("check", str(tmp_path / "nope.fsw"))
    assert result.exit_code == 1 and "error[SW002]" in result.output


def test_binary_garbage_is_a_diagnostic(run, tmp_path):
    path = tmp_path / "garbage.bin"
    path.write_bytes(bytes(range(256)) * 4)
    result = run("check", str(path))
    assert result.exit_code == 1 and "SW002" in result.output and "Traceback" not in result.output


def test_size_limit(run, tmp_path):
    path = tmp_path / "big.fsw"
    path.write_text((HELLO + "\n") * 100)
    result = run("check", str(path), "--max-bytes", "1000")
    assert result.exit_code == 1 and "SW004" in result.output


def test_empty_input(run):
    result = run("check", "-", input="\n\n")
    assert result.exit_code == 1 and "SW003" in result.stdout


def test_unknown_format(run):
    result = run("parse", "-", input="hello world\n")
    assert result.exit_code == 1 and "SW001" in result.stderr


def test_convert_both_ways(run):
    swu = run("convert", "--to", "swu", "-", input=HELLO + "\n").stdout
    assert swu.startswith("\U0001D800")
    assert run("convert", "-", input=swu).stdout == HELLO + "\n"


def test_symbols(run):
    result = run("symbols", "S14c20", "S2ff")
    assert result.exit_code == 0
    assert "Five Fingers Spread" in result.stdout and "01-05 Five Fingers" in result.stdout
    assert "Head" in result.stdout
    info = json.loads(run("symbols", "--json", "01-05-001-01-03-01").stdout)
    assert info["key"] == "S14c20" and info["valid_rotations"][-1] == "f"


def test_symbols_unknown_exits_1(run):
    result = run("symbols", "S14c60")
    assert result.exit_code == 1 and "SW101" in result.stderr


def test_check_reads_each_sign_in_words(run):
    result = run("check", "-", input=HELLO + " S38800464x496\n")
    assert result.exit_code == 0
    assert "item 1: right hand: five fingers spread, palm away from the signer" in result.stdout
    assert "item 2: punctuation, a pause of" in result.stdout


def test_check_json_carries_readings(run):
    result = run("check", "--json", "-", input=HELLO + "\n")
    (line,) = [json.loads(x) for x in result.stdout.splitlines()]
    (reading,) = line["readings"]
    assert reading["words"][0].startswith("right hand:")
    hold, move = reading["timelines"]["right_hand"][:2]
    assert hold["hand"]["palm"] == "away from the signer" and move["symbols"] == [1]


def test_check_analysis_warnings(run):
    result = run("check", "--problems-only", "-", input="M560x560S22a00495x440\n")
    assert result.exit_code == 0  # warnings only
    assert "warning[SW301]" in result.stdout and "item 1:" not in result.stdout


def test_check_left_handed(run):
    result = run("check", "--left-handed", "-", input=HELLO + "\n")
    assert "left hand: five fingers spread" in result.stdout


def test_lexicon_coverage(run):
    """Issue #4: the lexicon covers the whole ISWA 2010 set."""
    result = run("lexicon", "coverage")
    assert result.exit_code == 0
    assert result.stdout.splitlines()[-1].split()[1] == "652/652"
    groups = [json.loads(x) for x in run("lexicon", "coverage", "--json").stdout.splitlines()]
    assert len(groups) == 30 and all(g["missing"] == [] for g in groups)


def test_avatar_show(run):
    """Issue #3: the joints, their limits and the mesh statistics."""
    result = run("avatar", "show", "man")
    assert result.exit_code == 0
    assert result.stdout.startswith("avatar man: 159 joints")
    assert "r_elbow" in result.stdout and "subdivision" in result.stdout
    info = json.loads(run("avatar", "show", "--json").stdout)
    assert len(info["joints"]) == 159 and len(info["mesh"]["morph_targets"]) == 52
    assert [row["level"] for row in info["subdivision"]] == [0, 1, 2]
    assert run("avatar", "show", "nobody").exit_code == 2


def test_the_command_runs_in_a_process_that_collects_less(monkeypatch):
    import gc

    import slcompile.cli as cli
    from slcompile.pipeline import YOUNG_OBJECTS

    seen = []
    monkeypatch.setattr(cli, "main", lambda: seen.append(gc.get_threshold()[0]))
    before = gc.get_threshold()
    try:
        cli.run()
    finally:
        gc.set_threshold(*before)
    assert seen == [YOUNG_OBJECTS] != [before[0]]
