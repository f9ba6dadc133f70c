"""``slcompile batch``: the report (every entry exactly once), corrupt entries, atomic writes,
SIGTERM and ``--resume``, bytes independent of ``--jobs``, bundles, names, progress; and the
streaming commands (``compile - -o -``, ``parse --json``, ``check --json``)."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from conftest import DEV_DICTIONARY, REPO, shared_file
from gltf_tools import read_glb, three_check, validate
from slcompile.batch import naming
from slcompile.batch.progress import Progress
from slcompile.batch.resume import read_stamp
from slcompile.cli import main
from slcompile.ir.sign import Entry
from slcompile.errors import Span

HELLO = "AS14c20S27106M518x529S14c20481x471S27106503x489"
SLICE = 240
CHUNK = ("--chunk-entries", "64")
"""The slice in 4 tasks (the default chunk would make it one), so that --jobs 2 shares them
and --resume keeps whole tasks."""
STOP_CHUNK = ("--chunk-entries", "80")
"""The slice in 3 tasks for the run stopped part-way: the two workers finish the first two at
about the same time (160 outputs, past the 140 the test waits for) and the third, a whole
task, is still being solved when SIGTERM comes (with 4 tasks of 64 the outputs passed 140
only as the last task was finishing: at 700 entries a second a run could end first)."""
CORRUPT = f"""<?xml version="1.0" encoding="UTF-8"?>
<spml root="x" type="sgn" puddle="4">
<entry id="1"><term>{HELLO}</term><term>hello</term></entry>
<entry id="2"><term>M518x529S14c20481x471S27106503x889</term><term>bad coordinate</term></entry>
<entry id="3"><term>just a gloss</term></entry>
<entry id="4"><term>M518x529S1ff999481x471</term><term>bad symbol</term></entry>
<entry id="5"><term>{HELLO}</term><term>hello</term></entry>
<entry id="6"><term>{HELLO}</term><term>Ça va?</term></entry>
</spml>
"""


def spml_subset(text: str, count: int) -> str:
    head, _, body = text.partition("<entry")
    entries = ("<entry" + body).split("<entry")[1:]
    chosen = "".join("<entry" + e for e in entries[:count])
    return head + chosen + ("" if chosen.rstrip().endswith("</spml>") else "</spml>\n")


def batch(*args: str, input: str | None = None) -> subprocess.CompletedProcess:
    """``slcompile batch ARGS`` in a fresh process (real signals, real workers)."""
    return subprocess.run([sys.executable, "-m", "slcompile", "batch", *args], input=input,
                          capture_output=True, text=True, timeout=600,
                          env={**os.environ, "PYTHONPATH": str(REPO)}, cwd=REPO)


def read_report(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]


def outputs(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.fixture(scope="module")
def dev_slice(tmp_path_factory) -> Path:
    text = shared_file(DEV_DICTIONARY).read_text(encoding="utf-8")
    path = tmp_path_factory.mktemp("slice") / f"dev-{SLICE}.spml"
    path.write_text(spml_subset(text, SLICE), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def clean_run(dev_slice, tmp_path_factory) -> tuple[Path, list[dict]]:
    """The slice compiled with --jobs 1, uninterrupted."""
    folder = tmp_path_factory.mktemp("clean")
    done = batch(str(dev_slice), "-o", str(folder / "out"), "--jobs", "1", *CHUNK,
                 "--report", str(folder / "report.jsonl"))
    assert done.returncode == 1, done.stderr  # the slice holds entries without a sign
    return folder / "out", read_report(folder / "report.jsonl")


def test_report_has_every_entry_once_in_order(clean_run):
    out, report = clean_run
    assert [r["entry"] for r in report] == list(range(1, SLICE + 1))
    assert {r["status"] for r in report} == {"ok", "warning", "error"}
    for record in report:
        assert set(record) == {"input", "entry", "id", "gloss", "status", "diagnostics",
                               "output", "bytes", "seconds", "unrealised", "resumed"}
        if record["status"] == "error":
            assert any(d["severity"] == "error" for d in record["diagnostics"])
        if record["output"]:
            assert Path(record["output"]).stat().st_size == record["bytes"]
    written = {Path(r["output"]).name for r in report if r["output"]}
    assert written | {naming.AVATAR_FILE} == set(outputs(out))
    unrealised = {r["entry"]: r["unrealised"] for r in report if r["unrealised"]}
    assert unrealised[232] == ["S20500"]  # a contact written far from every hand (SW303)
    assert "SW303" in {d["code"] for d in report[231]["diagnostics"]}


def test_jobs_and_chunks_do_not_change_the_bytes(clean_run, dev_slice, tmp_path):
    """Two workers, and the entries solved in other batches (17 at a time, not 64)."""
    out, report = clean_run
    done = batch(str(dev_slice), "-o", str(tmp_path / "out"), "--jobs", "2",
                 "--chunk-entries", "17", "--report", str(tmp_path / "report.jsonl"))
    assert done.returncode == 1, done.stderr
    assert outputs(tmp_path / "out") == outputs(out)
    strip = [{k: v for k, v in r.items() if k not in ("seconds", "output")} for r in report]
    assert [{k: v for k, v in r.items() if k not in ("seconds", "output")}
            for r in read_report(tmp_path / "report.jsonl")] == strip


def test_sigterm_part_way_then_resume_gives_the_clean_bytes(clean_run, dev_slice, tmp_path):
    out = tmp_path / "out"
    report = tmp_path / "report.jsonl"
    command = [sys.executable, "-m", "slcompile", "batch", str(dev_slice), "-o", str(out),
               "--jobs", "2", *STOP_CHUNK, "--report", str(report)]
    process = subprocess.Popen(command, env={**os.environ, "PYTHONPATH": str(REPO)},
                               stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None and \
            len(list(out.glob("0*.glb"))) < 140:
        time.sleep(0.01)
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 128 + signal.SIGTERM, stderr
    assert "stopped early (SIGTERM)" in stderr
    assert not [p for p in out.iterdir() if p.name.endswith(".part")]
    partial = read_report(report)
    assert [r["entry"] for r in partial] == list(range(1, SLICE + 1))
    stopped = [r for r in partial if any(d["code"] == "SW412" for d in r["diagnostics"])]
    assert 0 < len(stopped) < SLICE
    for name in list(outputs(out)):  # whatever was written is whole and final
        assert outputs(out)[name] == (clean_run[0] / name).read_bytes()

    (out / ".00001-test-zero.glb.part").write_bytes(b"half a file")  # as SIGKILL leaves it
    done = batch(str(dev_slice), "-o", str(out), "--jobs", "2", "--resume", *STOP_CHUNK,
                 "--report", str(report))
    assert done.returncode == 1, done.stderr
    assert outputs(out) == outputs(clean_run[0])
    resumed = read_report(report)
    assert sum(r["resumed"] for r in resumed) >= 128  # two tasks' worth at least
    assert [{k: v for k, v in r.items() if k not in ("seconds", "output", "resumed")}
            for r in resumed] == [{k: v for k, v in r.items()
                                   if k not in ("seconds", "output", "resumed")}
                                  for r in clean_run[1]]


def test_resume_rebuilds_what_other_options_made(tmp_path):
    source = tmp_path / "two.fsw"
    source.write_text(HELLO + "\n" + HELLO + "\n")
    out = tmp_path / "out"
    assert batch(str(source), "-o", str(out), "--quiet").returncode == 0
    first = outputs(out)
    done = batch(str(source), "-o", str(out), "--resume", "--fps", "60", "--quiet",
                 "--report", str(tmp_path / "r.jsonl"))
    assert done.returncode == 0
    assert not any(r["resumed"] for r in read_report(tmp_path / "r.jsonl"))
    assert outputs(out)["00001-entry.glb"] != first["00001-entry.glb"]
    assert batch(str(source), "-o", str(out), "--resume", "--fps", "60", "--quiet",
                 "--report", str(tmp_path / "r.jsonl")).returncode == 0
    assert all(r["resumed"] for r in read_report(tmp_path / "r.jsonl"))
    # a sign solved in another batch is the same to the last bit: another chunk keeps them
    kept = outputs(out)
    assert batch(str(source), "-o", str(out), "--resume", "--fps", "60", "--quiet",
                 "--chunk-entries", "1", "--report", str(tmp_path / "r.jsonl")).returncode == 0
    assert all(r["resumed"] for r in read_report(tmp_path / "r.jsonl"))
    assert outputs(out) == kept


def test_corrupt_entries_among_good_ones(tmp_path):
    source = tmp_path / "corrupt.spml"
    source.write_text(CORRUPT, encoding="utf-8")
    done = batch(str(source), "-o", str(tmp_path / "out"), "--report",
                 str(tmp_path / "r.jsonl"))
    assert done.returncode == 1
    assert "6 entries" in done.stderr and "3 compiled" in done.stderr and "3 failed" in done.stderr
    report = read_report(tmp_path / "r.jsonl")
    assert [r["status"] for r in report] == ["ok", "error", "error", "error", "ok", "ok"]
    codes = [{d["code"] for d in r["diagnostics"]} for r in report]
    assert codes[1] == {"SW102"} and codes[2] == {"SW205", "SW410"} and "SW101" in codes[3]
    assert [r["output"] and Path(r["output"]).name for r in report] == [
        "00001-hello.glb", None, None, None, "00005-hello.glb", "00006-ca-va.glb"]
    document, _ = read_glb((tmp_path / "out" / "00006-ca-va.glb").read_bytes())
    assert [a["name"] for a in document["animations"]] == ["Ça va?"]
    assert "meshes" not in document  # skeleton only: the avatar is written once, beside it
    stamp = document["asset"]["extras"]["slcompile"]
    assert len(stamp["fingerprint"]) == 64 and stamp["records"][0]["status"] == "ok"
    reports = validate(tmp_path / "out" / "00001-hello.glb", tmp_path / "out" / "avatar.glb")
    assert [r["numErrors"] + r["numWarnings"] for r in reports] == [0, 0]
    played = three_check(tmp_path / "out" / "00006-ca-va.glb", clip="Ça va?", times=[0.5])
    assert [a["name"] for a in played["animations"]] == ["Ça va?"]


def test_an_entry_file_is_the_entry_compiled_alone(tmp_path):
    source = tmp_path / "two.fsw"
    source.write_text(HELLO + "\n" + HELLO + "\n")
    assert batch(str(source), "-o", str(tmp_path / "out"), "--quiet").returncode == 0
    alone = CliRunner().invoke(main, ["compile", "--fsw", HELLO, "--no-mesh", "-o", "-"])
    expected, _ = read_glb(alone.stdout_bytes)
    for name in ("00001-entry.glb", "00002-entry.glb"):
        document, _ = read_glb((tmp_path / "out" / name).read_bytes())
        del document["asset"]["extras"]
        assert document == expected



def test_an_entry_is_reported_as_compiled_alone_whatever_shares_its_task(tmp_path):
    """Entries that would get the same sign name are reported by their own name, as
    compiling each alone names them, whether they share a task or not (the signs of one
    compile are named uniquely: a task's other entries once showed in the report as
    ``Mr.-2``, ``Mr.-3``...)."""
    source = tmp_path / "same.fsw"
    nothing = "AS37806M518x529S37806481x471"  # a limb length alone: nothing for the body
    source.write_text(nothing + "\n" + HELLO + "\n" + nothing + "\n")
    reports = []
    for chunk in ("3", "1"):
        report = tmp_path / f"r{chunk}.jsonl"
        batch(str(source), "-o", str(tmp_path / chunk), "--quiet", "--chunk-entries", chunk,
              "--report", str(report))
        reports.append([{k: v for k, v in r.items() if k not in ("seconds", "output")}
                        for r in read_report(report)])
    assert reports[0] == reports[1]
    messages = [d["message"] for r in reports[0] for d in r["diagnostics"] if d["code"] == "SW401"]
    assert messages == ["sign sign-1 has nothing the body can do"] * 2

def test_an_entry_file_is_the_stamped_gltf_of_its_clips_byte_for_byte():
    """The entry file written straight from the clip-by-clip writer (the skeleton's part
    serialised once per avatar and spliced in) is the emitted glTF with the stamp in its
    asset, to the byte."""
    from types import SimpleNamespace

    from slcompile.batch.resume import stamped
    from slcompile.batch.work import _skeleton_glb, _stager
    from slcompile.compiler import body_model, choose_avatar
    from slcompile.emit.gltf import GltfOutput, emit_gltf
    from slcompile.pipeline import compile_documents
    from slcompile.syntax import parse

    avatar = choose_avatar("man")
    text = parse(HELLO + " " + "AS15a18S15a18S22a04M519x518S15a18481x483S15a18489x493"
                 "S22a04502x502", fmt="fsw")
    clips = compile_documents([text], body_model(avatar)).clips
    job = SimpleNamespace(avatar=avatar)
    stamp = {"fingerprint": "f" * 64, "records": [{"status": "ok", "note": "100%d"}]}
    for chosen in ([clips[0]], list(clips)):
        emitted = emit_gltf(avatar.skeleton, chosen)
        expected = GltfOutput(stamped(emitted.document, stamp), emitted.blob).glb()
        staged = [_stager(job)(clip) for clip in chosen]
        assert _skeleton_glb(job, staged, stamp) == expected
        assert _skeleton_glb(job, staged, stamp) == expected  # the memo's second time


def test_fail_fast_stops_and_reports_the_rest(tmp_path):
    source = tmp_path / "bad-first.fsw"
    source.write_text("M518x529S14c20481x471S27106503x889\n" + (HELLO + "\n") * 130)
    done = batch(str(source), "-o", str(tmp_path / "out"), "--fail-fast", "--quiet", *CHUNK,
                 "--report", str(tmp_path / "r.jsonl"))
    assert done.returncode == 1 and "fail-fast" in done.stderr
    report = read_report(tmp_path / "r.jsonl")
    assert len(report) == 131
    assert any(d["code"] == "SW412" for d in report[-1]["diagnostics"])


def test_bundles_hold_the_avatar_and_the_clips_of_a_part(dev_slice, tmp_path):
    out = tmp_path / "out"
    done = batch(str(dev_slice), "-o", str(out), "--bundle", "--bundle-entries", "100",
                 "--jobs", "2", "--quiet", "--report", str(tmp_path / "r.jsonl"))
    assert done.returncode == 1
    assert sorted(p.name for p in out.iterdir()) == ["bundle-001.glb", "bundle-002.glb",
                                                     "bundle-003.glb"]
    report = read_report(tmp_path / "r.jsonl")
    assert len(report) == SLICE
    compiled = [r for r in report if r["status"] != "error"]
    assert {Path(r["output"]).name for r in compiled[:5]} == {"bundle-001.glb"}
    document, _ = read_glb((out / "bundle-001.glb").read_bytes())
    names = [a["name"] for a in document["animations"]]
    assert len(names) == len(set(names)) == sum(1 for r in report[:100] if r["output"])
    assert document["meshes"]
    reports = validate(out / "bundle-001.glb")
    assert reports[0]["numErrors"] + reports[0]["numWarnings"] == 0, reports[0]["messages"]
    played = three_check(out / "bundle-001.glb", clip=names[0], times=[0.5])
    assert len(played["animations"]) == len(names) and played["skinnedMeshes"]
    first = outputs(out)
    again = batch(str(dev_slice), "-o", str(out), "--bundle", "--bundle-entries", "100",
                  "--resume", "--quiet", "--report", str(tmp_path / "r.jsonl"))
    assert again.returncode == 1 and outputs(out) == first
    assert all(r["resumed"] for r in read_report(tmp_path / "r.jsonl"))


def test_unreadable_input_gets_its_own_line(tmp_path):
    good = tmp_path / "one.fsw"
    good.write_text(HELLO + "\n")
    done = batch(str(tmp_path / "missing.fsw"), str(good), "-o", str(tmp_path / "out"),
                 "--quiet", "--report", str(tmp_path / "r.jsonl"))
    assert done.returncode == 1
    report = read_report(tmp_path / "r.jsonl")
    assert [(r["entry"], r["status"]) for r in report] == [(None, "error"), (1, "ok")]
    assert report[0]["diagnostics"][0]["code"] == "SW002"


def test_file_names_are_safe_sorted_and_unique():
    def entry(number, *glosses, id=None):
        return Entry(number, (), Span(0, 0, 1, 1), id, tuple(glosses))

    digits = naming.digits_for(10708)
    assert naming.entry_file_name(7, entry(7, "Ça va? / OK"), digits) == "00007-ca-va-ok.glb"
    assert naming.entry_file_name(8, entry(8, id="251"), digits) == "00008-id-251.glb"
    assert naming.entry_file_name(9, entry(9, "手話"), digits) == "00009-entry.glb"
    assert naming.entry_file_name(12, entry(12, "x" * 80), 6) == "000012-" + "x" * 40 + ".glb"
    assert naming.digits_for(123456) == 6


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_is_a_bar_on_a_terminal_and_lines_in_a_log():
    now = [0.0]
    log = io.StringIO()
    meter = Progress(1000, log, clock=lambda: now[0])
    for done in range(0, 1001, 100):
        now[0] += 1.0
        meter.update(done)
    lines = log.getvalue().splitlines()
    assert lines == ["400/1000 entries, 80/s, 8 s left", "900/1000 entries, 90/s, 1 s left",
                     "1000/1000 entries, 91/s, 11.0 s"]
    terminal = _Terminal()
    bar = Progress(4, terminal, clock=lambda: now[0])
    now[0] += 1
    bar.update(1)
    bar.finish()
    assert terminal.getvalue().startswith("\r[#######.......................] 1/4 entries")


def test_stdin_stdout_round_trip(tmp_path):
    runner = CliRunner()
    streamed = runner.invoke(main, ["compile", "-", "-o", "-", "--no-mesh"], input=HELLO + "\n")
    assert streamed.exit_code == 0
    assert runner.invoke(main, ["compile", "--fsw", HELLO, "--no-mesh", "-o",
                                str(tmp_path / "h.glb")]).exit_code == 0
    assert streamed.stdout_bytes == (tmp_path / "h.glb").read_bytes()
    done = batch("-", "-o", str(tmp_path / "out"), "--quiet", input=HELLO + "\n" + HELLO + "\n")
    assert done.returncode == 0
    assert (tmp_path / "out" / "00002-entry.glb").read_bytes()[:4] == b"glTF"


def test_parse_and_check_json_are_one_object_per_entry():
    runner = CliRunner()
    text = HELLO + "\nzzz\n" + HELLO + "\n"
    for command in (["parse", "--json", "-"], ["check", "--json", "-"]):
        result = runner.invoke(main, command, input=text)
        lines = [json.loads(line) for line in result.stdout.splitlines()]
        assert [(line["entry"], line["status"]) for line in lines] == [
            (1, "ok"), (2, "error"), (3, "ok")], command
    broken = runner.invoke(main, ["check", "--json", "-"], input="<spml><entry")
    (line,) = [json.loads(x) for x in broken.stdout.splitlines()]
    assert line["entry"] is None and line["status"] == "error"
    assert line["diagnostics"][0]["code"] == "SW200"
    parsed = runner.invoke(main, ["parse", "--json", "-"], input="<spml><entry")
    assert json.loads(parsed.stdout)["diagnostics"][0]["code"] == "SW200"


@pytest.mark.slow
def test_the_whole_dev_dictionary(tmp_path):
    """The issue's run: every one of the 10,708 entries reported once, with --jobs 2."""
    report = tmp_path / "report.jsonl"
    done = batch(str(shared_file(DEV_DICTIONARY)), "-o", str(tmp_path / "out"), "--jobs", "2",
                 "--report", str(report))
    assert done.returncode == 1, done.stderr  # the dictionary has entries without a sign
    records = read_report(report)
    assert len(records) == 10708
    assert [r["entry"] for r in records] == list(range(1, 10709))
    failed = [r for r in records if r["status"] == "error"]
    assert failed and all(r["diagnostics"] for r in failed)
    assert {d["code"] for r in failed for d in r["diagnostics"]} >= {"SW205", "SW410"}
    written = [r for r in records if r["output"]]
    assert len(written) + 1 == len(list((tmp_path / "out").iterdir()))
    assert read_stamp(Path(written[-1]["output"]))["fingerprint"]


def test_texts_keep_their_sentence_alone_and_in_bundles(tmp_path):
    source = tmp_path / "texts.fsw"
    source.write_text((HELLO + " " + HELLO + "\n") * 2)
    assert batch(str(source), "-o", str(tmp_path / "files"), "--quiet").returncode == 0
    document, _ = read_glb((tmp_path / "files" / "00002-entry.glb").read_bytes())
    assert [a["name"] for a in document["animations"]] == ["sign-1", "sign-2", "sentence"]
    assert batch(str(source), "-o", str(tmp_path / "bundle"), "--bundle",
                 "--quiet").returncode == 0
    document, _ = read_glb((tmp_path / "bundle" / "bundle-001.glb").read_bytes())
    named = {a["name"]: [s["name"] for s in a["extras"].get("signs", ())]
             for a in document["animations"]}
    assert named["sentence-2"] == ["sign-1-2", "sign-2-2"] and named["sentence"] == [
        "sign-1", "sign-2"]


def test_a_signal_waits_while_a_task_is_being_reported():
    """SIGTERM during the writing of a task's records is raised only after it (a report with a
    task half written and then reported again as not done once lost entries)."""
    from slcompile.batch.runner import Interrupted, _Stop

    stop = _Stop()
    previous = stop.install()
    written = []
    try:
        with pytest.raises(Interrupted):
            with stop.held():
                os.kill(os.getpid(), signal.SIGTERM)
                written.append("after the signal")  # still runs: the block is not cut
        assert written == ["after the signal"]
        with pytest.raises(Interrupted):  # outside a held block it stops at once
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1)
    finally:
        stop.uninstall(previous)
    assert signal.getsignal(signal.SIGTERM) is previous[signal.SIGTERM]


def test_the_chunk_size_the_help_states_is_the_default():
    from slcompile.batch.work import CHUNK_ENTRIES

    help_text = CliRunner().invoke(main, ["batch", "--help"]).output
    assert f"(default {CHUNK_ENTRIES})" in " ".join(help_text.split())


def test_the_last_tasks_are_cut_finer_for_several_workers_and_keep_every_entry(tmp_path):
    """With several workers the run's last tasks (one per worker, across inputs) are cut in
    TAIL_CUTS; report slots stay in input order with an input's own record before its tasks,
    every entry in exactly one task; bundles and one worker keep their fixed slices."""
    from slcompile.batch.reading import Reading
    from slcompile.pipeline import TAIL_CUTS

    def lines(count):
        path = tmp_path / f"{count}.fsw"
        path.write_text("".join(HELLO + "\n" for _ in range(count)))
        return str(path)

    (tmp_path / "empty.fsw").write_text("")
    inputs = [lines(100), str(tmp_path / "empty.fsw"), lines(30)]
    for bundle, tail in ((False, 0), (False, 2), (True, 0)):
        reading = Reading(inputs, None, 1 << 20, 40, bundle, tail)
        tasks = list(reading.tasks())
        assert [t.index for t in tasks] == list(range(len(tasks)))
        slots = sorted([(reading.slot_of[t.index], t) for t in tasks]
                       + [(slot, records) for slot, records in reading.own_records()],
                       key=lambda pair: pair[0])
        assert [slot for slot, _ in slots] == list(range(len(slots)))
        assert [(type(item).__name__, getattr(item, "document", None)) for _, item in slots] \
            == [("Task", 0)] * (2 + TAIL_CUTS if tail else 3) + [("list", None)] \
            + [("Task", 2)] * (TAIL_CUTS if tail else 1)
        assert [r[0]["input"] for _, r in reading.own_records()] == [inputs[1]]
        covered = {(t.document, k) for t in tasks for k in range(t.start, t.stop)}
        assert len(covered) == sum(t.stop - t.start for t in tasks) == reading.total == 130
        assert all(t.piece.entries == tuple(reading.read[t.document].entries[t.start:t.stop])
                   and t.piece.first == (1 if t.document == 0 else 101) + t.start
                   for t in tasks)
        sizes = [(t.document, t.stop - t.start) for t in tasks]
        if tail:
            # a: 40, 40 and its last 20 cut in 4; b: its one task of 30 cut in 4 (8 at most)
            assert sizes == [(0, 40), (0, 40)] + [(0, 5)] * TAIL_CUTS + [(2, 8)] * 3 + [(2, 6)]
        else:
            assert sizes == [(0, 40), (0, 40), (0, 20), (2, 30)]
        assert [t.bundle for t in tasks] == ([1, 2, 3, 4] if bundle else [None] * len(tasks))


def test_tasks_go_out_while_a_dictionary_is_still_being_read(tmp_path):
    """A large XML input is cut into tasks as it is read: the first task comes before the
    reading has ended, the slices plainly not among the last are not held back, and the
    entries (with their parse diagnostics and texts) are those the whole document has."""
    from slcompile.batch.reading import Reading
    from slcompile.pipeline import TAIL_CUTS
    from slcompile.syntax import parse

    text = spml_subset(shared_file(DEV_DICTIONARY).read_text(encoding="utf-8"), 2000)
    path = tmp_path / "dictionary.spml"
    path.write_text(text, encoding="utf-8")
    reading = Reading([str(path)], None, 1 << 24, 200, False, 2)
    tasks = reading.tasks()
    first = next(tasks)
    assert reading.read[0].document is None  # still being read
    tasks = [first] + list(tasks)
    document = parse(text, name=str(path))
    assert reading.read[0].document == document
    assert [t.stop - t.start for t in tasks] == [200] * 8 + [50] * 2 * TAIL_CUTS
    assert tuple(e for t in tasks for e in t.piece.entries) == document.entries
    assert [d for t in tasks for d in t.piece.diagnostics] == [
        d for d in document.diagnostics if d.entry is not None]
    assert all(piece_text == text[e.span.start:e.span.end]
               for t in tasks for e, piece_text in zip(t.piece.entries, t.piece.texts))


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_a_signal_while_the_inputs_are_read_waits_and_every_entry_is_reported(tmp_path,
                                                                              monkeypatch,
                                                                              jobs):
    """SIGTERM while the inputs are still being read (the workers already started on the
    first tasks) stops the run once they are read: every entry gets its record, those not
    compiled SW412, and the exit code is 143."""
    from slcompile.batch import reading

    source = tmp_path / "signs.fsw"
    source.write_text("".join(HELLO + "\n" for _ in range(6)))
    steps = reading.parse_in_steps

    def signalled(*args, **kwargs):
        for step in steps(*args, **kwargs):
            os.kill(os.getpid(), signal.SIGTERM)
            yield step

    monkeypatch.setattr(reading, "parse_in_steps", signalled)
    report = tmp_path / "report.jsonl"
    done = CliRunner().invoke(main, ["batch", str(source), "-o", str(tmp_path / "out"),
                                     "--quiet", "--jobs", jobs, "--chunk-entries", "2",
                                     "--report", str(report)])
    assert done.exit_code == 128 + signal.SIGTERM, done.output
    records = read_report(report)
    assert [r["entry"] for r in records] == [1, 2, 3, 4, 5, 6]
    assert all(r["status"] == "ok" or [d["code"] for d in r["diagnostics"]] == ["SW412"]
               for r in records)
    if jobs == "1":  # nothing ran: the run stopped as soon as the input was read
        assert all(r["status"] == "error" for r in records)
    assert not [p for p in (tmp_path / "out").iterdir() if p.name.endswith(".part")]


def test_an_internal_failure_loses_only_its_entry(tmp_path, monkeypatch):
    """A sign the compiler fails on inside a task solved together, before or after it is
    solved: the entries handed out before it keep their files, it is reported (SW411) and the
    entries after it are compiled one by one, with the files of a run without the failure."""
    import slcompile.pipeline as pipeline
    from slcompile.batch import work
    from slcompile.solve.motion import SolvedSign

    thank_you = "AS15a00S26500S2ff00M535x535S26500521x497S2ff00482x482S15a00495x508"
    yes = "AS20320S23004M513x518S20320493x481S23004488x500"
    source = tmp_path / "signs.fsw"
    source.write_text("\n".join([HELLO, thank_you, yes, HELLO]) + "\n")
    clean = CliRunner().invoke(main, ["batch", str(source), "-o", str(tmp_path / "clean"),
                                      "--quiet"])
    assert clean.exit_code == 0, clean.output
    clean_files = outputs(tmp_path / "clean")
    del clean_files["00002-entry.glb"]
    resolve, clip = pipeline.resolve, SolvedSign.clip

    def failing_resolve(sign, *args, **kwargs):  # while the task is planned
        if any(symbol.key == "S15a00" for symbol in sign.symbols):
            raise RuntimeError("a made-up failure")
        return resolve(sign, *args, **kwargs)

    def failing_clip(solved):  # once the first entry is handed out
        if "S15a00" in solved.plan.source:
            raise RuntimeError("a made-up failure")
        return clip(solved)

    compile_alone, alone = work._compile_alone, []

    def counted(job, piece, found, entry, staged):
        alone.append(entry.number)
        return compile_alone(job, piece, found, entry, staged)

    for target, name, failing, one_by_one in ((pipeline, "resolve", failing_resolve, [1, 2, 3, 4]),
                                              (SolvedSign, "clip", failing_clip, [2, 3, 4])):
        alone.clear()
        with monkeypatch.context() as patched:
            patched.setattr(target, name, failing)
            patched.setattr(work, "_compile_alone", counted)
            out, report = tmp_path / name, tmp_path / f"{name}.jsonl"
            done = CliRunner().invoke(main, ["batch", str(source), "-o", str(out), "--quiet",
                                             "--report", str(report)])
        assert done.exit_code == 1, done.output
        records = read_report(report)
        assert [r["status"] for r in records] == ["ok", "error", "ok", "ok"], name
        assert [d["code"] for d in records[1]["diagnostics"]] == ["SW411"]
        assert "a made-up failure" in records[1]["diagnostics"][0]["message"]
        assert outputs(out) == clean_files, name
        assert alone == one_by_one, name


def test_a_resumed_run_compiles_only_the_entries_it_lacks(tmp_path, monkeypatch):
    """With --resume the entries whose files are whole and made the same way are reported
    from their stamps, not compiled again; the one whose file is missing is, to the same
    bytes."""
    import slcompile.pipeline as pipeline

    yes = "AS20320S23004M513x518S20320493x481S23004488x500"
    source = tmp_path / "signs.fsw"
    source.write_text("\n".join([HELLO, yes, HELLO]) + "\n")
    out = tmp_path / "out"
    assert CliRunner().invoke(main, ["batch", str(source), "-o", str(out), "--quiet"]
                              ).exit_code == 0
    before = outputs(out)
    (out / "00002-entry.glb").unlink()
    compiled, compile_entries = [], pipeline.compile_entries

    def counted(document, *args, **kwargs):
        compiled.extend(entry.number for entry in document.entries)
        return compile_entries(document, *args, **kwargs)

    monkeypatch.setattr(pipeline, "compile_entries", counted)
    report = tmp_path / "report.jsonl"
    done = CliRunner().invoke(main, ["batch", str(source), "-o", str(out), "--quiet",
                                     "--resume", "--report", str(report)])
    assert done.exit_code == 0, done.output
    assert compiled == [2]
    assert [r["resumed"] for r in read_report(report)] == [True, False, True]
    assert outputs(out) == before
