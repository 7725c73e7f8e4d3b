"""live-motion batch (live.corpus): a corpus rendered to BVH, JSON and .npz,
the manifest, nothing lost to a broken file or an interrupt, reruns."""
from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from live import cli
from live.commands.progress import Progress
from live.config.loader import load_config
from live.corpus import Settings, atomic, discover, pool, run_batch, runner_for
from live.corpus.synthetic import GOOD, write_corpus
from live.errors import LiveMotionError
from live.midi.song import load_song
from tests.support.corpus import (
    BROKEN,
    DATA,
    SHORT,
    bvh_world,
    by_input,
    manifest_lines,
    output_tree,
    partial_files,
    small_corpus,
)

ROOT = Path(__file__).resolve().parent.parent
FPS = "10"         # few frames: these tests are about the files, not the motion


def batch(*argv: str) -> int:
    return cli.main(["batch", *argv, "--fps", FPS])


def test_each_file_gets_what_render_writes_for_it_and_a_manifest_line(tmp_path, capsys):
    corpus = small_corpus(tmp_path / "in")
    out = tmp_path / "out"
    assert batch(str(corpus), "--out", str(out), "--jobs", "1") == 0
    summary = capsys.readouterr().out
    assert "4 files: 3 ok, 1 failed, 0 skipped" in summary

    records = by_input(out)
    assert set(records) == {str(corpus / name) for name in SHORT + BROKEN[:1]}
    for name in SHORT:
        rec = records[str(corpus / name)]
        stem = name.removesuffix(".mid")
        assert rec["status"] == "ok" and rec["reason"] is None
        assert rec["outputs"] == [f"{stem}.bvh", f"{stem}.json", f"{stem}.npz"]
        assert all((out / o).is_file() for o in rec["outputs"])    # the input tree, mirrored
        song = load_song(corpus / name)
        assert rec["duration_s"] == pytest.approx(song.duration_s, abs=1e-6)
        assert rec["notes"] == len(song.notes) and rec["segments"] > 0 and rec["seconds"] >= 0
    broken = records[str(corpus / BROKEN[0])]
    assert broken["status"] == "failed" and broken["outputs"] == []
    assert broken["reason"] and "\n" not in broken["reason"]

    # the same bytes as `render` writes for the one file
    name = SHORT[1]
    assert cli.main(["render", str(corpus / name), "--fps", FPS, "-o", str(tmp_path / "one.bvh"),
                     "--json", str(tmp_path / "one.json")]) == 0
    stem = out / name.removesuffix(".mid")
    assert (tmp_path / "one.bvh").read_bytes() == stem.with_suffix(".bvh").read_bytes()
    assert (tmp_path / "one.json").read_bytes() == stem.with_suffix(".json").read_bytes()


def test_every_bad_input_has_its_reason_and_the_batch_goes_on(tmp_path):
    """The whole folder of malformed and odd files: each has a record; those
    load_song refuses failed with its cause, the others rendered."""
    folder = DATA / "badinput"
    out = tmp_path / "out"
    assert batch(str(folder), "--out", str(out), "--formats", "npz") == 0
    records = by_input(out)
    files = sorted(p for p in folder.iterdir() if p.suffix == ".mid")
    assert set(records) == {str(p) for p in files}
    refused = {}
    for path in files:
        try:
            load_song(path)
        except LiveMotionError as err:
            refused[str(path)] = err
    assert refused and len(refused) < len(files)
    for key, rec in records.items():
        if key in refused:
            assert rec["status"] == "failed" and rec["reason"]
            assert "\n" not in rec["reason"] and rec["reason"] in str(refused[key])
        else:
            assert rec["status"] == "ok" and (out / rec["outputs"][0]).is_file()


def test_the_npz_holds_the_motion_of_the_bvh_of_the_same_file(tmp_path):
    corpus = small_corpus(tmp_path / "in", SHORT[:1])
    out = tmp_path / "out"
    assert batch(str(corpus), "--out", str(out)) == 0
    stem = out / SHORT[0].removesuffix(".mid")
    data = np.load(stem.with_suffix(".npz"), allow_pickle=False)
    parsed, names, bvh_pos, bvh_rot = bvh_world(stem.with_suffix(".bvh").read_text())

    frames = len(parsed.frames)
    assert data["rotations"].shape == (frames, len(names), 4)
    assert data["positions"].shape == (frames, len(names), 3)
    assert float(data["fps"]) == float(FPS) == pytest.approx(1.0 / parsed.frame_time)
    np.testing.assert_allclose(data["times_s"], np.arange(frames) / float(FPS))
    joints = list(data["joints"])
    assert sorted(joints) == sorted(names) and joints[0] == names[0] == "HumanoidRoot"
    order = [joints.index(n) for n in names]      # BVH lists the joints depth first
    for name in names[1:]:
        j = joints.index(name)
        assert joints[data["parents"][j]] == parsed.joint_parent(name).name
        np.testing.assert_allclose(data["offsets"][j], parsed.joint_offset(name), atol=1e-6)
    # world positions: the npz's, and the BVH's decoded from its channels alone
    np.testing.assert_allclose(data["positions"][:, order], bvh_pos, atol=2e-5)
    np.testing.assert_allclose(data["root_position"], bvh_pos[:, 0], atol=1e-6)
    # world rotations composed from the npz's local quaternions (x, y, z, w) down the tree
    world = np.empty((frames, len(joints), 3, 3))
    for j, parent in enumerate(data["parents"]):
        local = Rotation.from_quat(data["rotations"][:, j]).as_matrix()
        world[:, j] = local if parent < 0 else world[:, parent] @ local
    np.testing.assert_allclose(world[:, order], bvh_rot, atol=2e-5)

    trace = json.loads(stem.with_suffix(".json").read_text())
    assert len(data["segments"]) == len(trace["segments"])
    np.testing.assert_allclose(data["beats_s"], [n["onset_s"] for n in trace["notes"]
                                                 if n.get("is_beat")], atol=1e-6)
    assert len(data["note_onset_s"]) == len(trace["notes"])


def test_a_rerun_skips_what_is_done_and_retry_failed_tries_the_failures_again(tmp_path, capsys):
    corpus = small_corpus(tmp_path / "in", SHORT[:2] + BROKEN[:1])
    out = tmp_path / "out"
    assert batch(str(corpus), "--out", str(out), "--jobs", "1") == 0
    first = output_tree(out)
    stamps = {p: p.stat().st_mtime_ns for p in out.rglob("*.bvh")}
    capsys.readouterr()

    assert batch(str(corpus), "--out", str(out), "--jobs", "1") == 0
    assert "3 files: 0 ok, 1 failed, 2 skipped" in capsys.readouterr().out
    assert output_tree(out) == first
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*.bvh")} == stamps    # not rewritten
    lines = manifest_lines(out)
    assert len(lines) == 3                            # one line per input, the latest
    assert sorted(r["status"] for r in lines) == ["failed", "skipped", "skipped"]

    # the broken file mended: a plain rerun keeps its failure, --retry-failed renders it
    (corpus / BROKEN[0]).write_bytes((DATA / SHORT[2]).read_bytes())
    assert batch(str(corpus), "--out", str(out), "--jobs", "1") == 0
    assert by_input(out)[str(corpus / BROKEN[0])]["status"] == "failed"
    assert batch(str(corpus), "--out", str(out), "--jobs", "1", "--retry-failed") == 0
    assert "3 files: 1 ok, 0 failed, 2 skipped" in capsys.readouterr().out.splitlines()[-1]
    assert by_input(out)[str(corpus / BROKEN[0])]["status"] == "ok"

    # other settings are other outputs: everything renders again
    assert cli.main(["batch", str(corpus), "--out", str(out), "--jobs", "1", "--fps", "12"]) == 0
    assert "3 files: 3 ok" in capsys.readouterr().out


def test_an_interrupt_leaves_no_half_written_file_and_a_true_manifest(tmp_path, monkeypatch, capsys):
    """Ctrl-C at the worst moment: an output whole in its temporary file, not yet renamed."""
    corpus = small_corpus(tmp_path / "in", SHORT)
    out = tmp_path / "out"
    replace = os.replace
    calls = []

    def interrupted_replace(src, dst):
        calls.append(dst)
        if len(calls) == 5:          # the second file's second output
            raise KeyboardInterrupt
        replace(src, dst)
    monkeypatch.setattr(atomic.os, "replace", interrupted_replace)
    assert batch(str(corpus), "--out", str(out), "--jobs", "1") == 130
    assert "2 files left" in capsys.readouterr().err
    assert not partial_files(out)
    lines = manifest_lines(out)
    assert [r["status"] for r in lines] == ["ok"]
    for rec in lines:
        assert all((out / o).is_file() for o in rec["outputs"])
    monkeypatch.setattr(atomic.os, "replace", replace)

    clean = tmp_path / "clean"
    assert batch(str(corpus), "--out", str(clean), "--jobs", "1") == 0
    assert batch(str(corpus), "--out", str(out), "--jobs", "1") == 0      # goes on
    assert "3 files: 2 ok, 0 failed, 1 skipped" in capsys.readouterr().out.splitlines()[-1]
    assert output_tree(out) == output_tree(clean)


def test_a_process_pool_writes_the_same_files_as_one_process(tmp_path):
    corpus = small_corpus(tmp_path / "in")
    assert batch(str(corpus), "--out", str(tmp_path / "one"), "--jobs", "1") == 0
    assert batch(str(corpus), "--out", str(tmp_path / "two"), "--jobs", "2") == 0
    one, two = output_tree(tmp_path / "one"), output_tree(tmp_path / "two")
    assert one == two and len(one) == 9
    status = {k: r["status"] for k, r in by_input(tmp_path / "one").items()}
    assert status == {k: r["status"] for k, r in by_input(tmp_path / "two").items()}


def _killer(task):
    """A render that kills its worker process for one file."""
    if task.input.endswith("dusty_miller_magenta.mid"):
        os._exit(9)
    return _render_file(task)


_render_file = pool.render_file


def test_a_file_that_kills_its_worker_fails_and_the_others_finish(tmp_path, monkeypatch):
    corpus = small_corpus(tmp_path / "in", SHORT)
    monkeypatch.setattr(pool, "render_file", _killer)     # forked workers inherit it
    out = tmp_path / "out"
    assert batch(str(corpus), "--out", str(out), "--jobs", "2") == 0
    records = by_input(out)
    assert len(records) == 3
    for key, rec in records.items():
        if key.endswith("dusty_miller_magenta.mid"):
            assert rec["status"] == "failed" and "worker process died" in rec["reason"]
        else:
            assert rec["status"] == "ok"


@pytest.mark.realtime
def test_ctrl_c_stops_a_pool_batch_cleanly_and_the_rerun_finishes(tmp_path):
    """A real SIGINT to a real `batch --jobs 2` once its first file is recorded."""
    made = write_corpus(tmp_path / "in", 16, seed=3, broken_every=0, min_s=20, max_s=40)
    out = tmp_path / "out"
    argv = [sys.executable, "-m", "live", "batch", str(tmp_path / "in"), "--out", str(out),
            "--jobs", "2", "--fps", "30"]
    proc = subprocess.Popen(argv, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    manifest = out / "manifest.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if manifest.is_file() and manifest.read_text().strip():
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "files left" in err
    assert not partial_files(out)
    lines = manifest_lines(out)
    assert 0 < len(lines) < len(made)
    for rec in lines:
        assert rec["status"] == "ok" and all((out / o).is_file() for o in rec["outputs"])
    done = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"{len(lines)} skipped" in done.stdout
    assert sorted(r["status"] for r in manifest_lines(out)) == \
        sorted(["ok"] * (len(made) - len(lines)) + ["skipped"] * len(lines))


@pytest.mark.realtime
def test_a_second_ctrl_c_stops_the_running_files_and_leaves_no_temporary_file(tmp_path):
    write_corpus(tmp_path / "in", 4, seed=4, broken_every=0, min_s=150, max_s=180)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "live", "batch", str(tmp_path / "in"),
                             "--out", str(out), "--jobs", "2", "--fps", "240"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not (out / "manifest.jsonl").is_file() and time.monotonic() < deadline:
        time.sleep(0.05)              # the manifest opens as the work starts
    time.sleep(0.3)                   # the workers are writing their first files
    proc.send_signal(signal.SIGINT)
    time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "Traceback" not in err, err
    assert not partial_files(out)
    for rec in manifest_lines(out):
        assert rec["status"] == "ok" and all((out / o).is_file() for o in rec["outputs"])


def test_inputs_are_folders_globs_and_list_files_mirrored_under_out(tmp_path):
    corpus = small_corpus(tmp_path / "in")
    listing = tmp_path / "in" / "some.txt"
    listing.write_text(f"# a list\n{SHORT[0]}\n\n{corpus / SHORT[1]}\n")
    out = corpus / "out"                            # inside an input: not an input itself
    (out / "permissive").mkdir(parents=True)
    (out / "permissive" / "old.mid").write_bytes(b"")
    sources = discover([str(listing), str(corpus / "permissive" / "*.mid"), str(corpus)], out)
    stems = [str(s.stem) for s in sources]
    assert stems[:2] == [n.removesuffix(".mid") for n in SHORT[:2]]      # the list, in its order
    assert sorted(stems) == sorted(n.removesuffix(".mid") for n in SHORT + BROKEN[:1])
    assert len({os.path.abspath(s.input) for s in sources}) == len(sources) == 4   # each once

    # x.mid and x.midi would share outputs: the second is failed with the reason
    (corpus / "permissive" / "x.mid").write_bytes((DATA / SHORT[0]).read_bytes())
    (corpus / "permissive" / "x.midi").write_bytes((DATA / SHORT[0]).read_bytes())
    summary = run_batch(discover([str(corpus / "permissive" / "x.*")]), tmp_path / "o2",
                        ("bvh",), Settings(fps=10.0), runner_for(1))
    assert (summary.ok, summary.failed) == (1, 1)
    reasons = [r["reason"] for r in manifest_lines(tmp_path / "o2") if r["status"] == "failed"]
    assert reasons == [f"its outputs would overwrite those of {corpus / 'permissive' / 'x.mid'}"]


@pytest.mark.parametrize("argv,needle", [
    (["{data}", "--out", "{out}", "--jobs", "0"], "--jobs: '0': must be an integer in [1, 4096]"),
    (["{data}", "--out", "{out}", "--formats", "bvh,mp4"], "--formats: 'mp4': not one of bvh, json, npz"),
    (["{data}", "--out", "{out}", "--formats", ","], "--formats: ',': must be a comma-separated list"),
    (["{missing}", "--out", "{out}"], "{missing}: no such file or folder"),
    (["{missing}*.mid", "--out", "{out}"], "the pattern matches no file"),
    (["{data}", "--out", "{blob}"], "is a file, not a folder"),
    (["{data}"], "the following arguments are required: --out"),
])
def test_bad_arguments_are_one_line(argv, needle, tmp_path, capsys):
    blob = tmp_path / "blob.bin"
    blob.write_bytes(b"\0" * 10)
    paths = {"data": DATA / "permissive", "out": tmp_path / "out", "missing": tmp_path / "missing",
             "blob": blob}
    code = cli.main(["batch", *(a.format(**paths) for a in argv)])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert needle.format(**paths) in err
    assert not (tmp_path / "out").exists()


def test_a_folder_without_midi_and_a_missing_dask_are_one_line(tmp_path, capsys, monkeypatch):
    (tmp_path / "empty").mkdir()
    assert cli.main(["batch", str(tmp_path / "empty"), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "no MIDI files in" in err
    monkeypatch.setitem(sys.modules, "distributed", None)      # import fails as if not installed
    code = cli.main(["batch", str(DATA / "permissive"), "--out", str(tmp_path / "out"),
                     "--dask", "tcp://127.0.0.1:8786"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "live-motion[cluster]" in err
    assert not (tmp_path / "out").exists()                     # refused before any work


def test_a_synthetic_corpus_renders_its_good_files_and_records_its_broken_ones(tmp_path):
    made = write_corpus(tmp_path / "in", 20, seed=1, broken_every=5, max_s=30)
    out = tmp_path / "out"
    summary = run_batch(discover([str(tmp_path / "in")]), out, ("npz",), Settings(fps=10.0),
                        runner_for(2))
    records = by_input(out)
    assert len(records) == 20 == summary.inputs
    for item in made:
        rec = records[str(item.path)]
        assert rec["status"] == ("ok" if item.kind == GOOD else "failed"), (item, rec)
        if item.kind == GOOD:
            assert rec["duration_s"] == pytest.approx(item.seconds, rel=0.2, abs=2.0)
    assert summary.ok == sum(m.kind == GOOD for m in made) == 16
    assert summary.music_s == pytest.approx(sum(r["duration_s"] or 0 for r in records.values()))


def test_the_progress_bar_shows_the_rate_and_the_time_left_on_a_terminal():
    clock = iter([100.0, 100.0, 110.0])
    stream = io.StringIO()
    bar = Progress(stream, "batch", True, unit="files", rate=True, now=lambda: next(clock))
    bar(0, 40)
    bar(20, 40)                       # 20 files in 10 s: 2/s, 10 s left
    assert stream.getvalue().endswith("20/40 files, 2.0/s, 10 s left")
    quiet = io.StringIO()
    Progress(quiet, "batch", False, unit="files", rate=True)(1, 2)
    assert quiet.getvalue() == ""


def test_settings_of_a_record_name_what_the_file_was_rendered_with(tmp_path):
    corpus = small_corpus(tmp_path / "in", SHORT[:1])
    config = tmp_path / "c.yaml"
    config.write_text("live:\n  fps: 50\n")
    load_config(config)
    assert cli.main(["batch", str(corpus), "--out", str(tmp_path / "out"), "--fps", "15",
                     "--config", str(config), "--rig", "child", "--formats", "bvh"]) == 0
    (rec,) = manifest_lines(tmp_path / "out")
    assert rec["settings"]["fps"] == 15.0 and rec["settings"]["rig"] == "child"
    assert rec["settings"]["config"] == str(config.resolve()) and rec["settings"]["config_digest"]
    assert rec["outputs"] == [SHORT[0].removesuffix(".mid") + ".bvh"]


def test_bench_batch_writes_both_corpora_and_both_job_counts(tmp_path, capsys):
    corpus = small_corpus(tmp_path / "in")
    out = tmp_path / "bench.json"
    assert cli.main(["bench", "batch", "--data", str(corpus), "--files", "20", "--rounds", "1",
                     "--fps", FPS, "--loop-steps", "100000", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    data, synthetic = doc["results"]
    assert (data["files"], data["failed"]) == (4, 1)
    assert (synthetic["files"], synthetic["failed"]) == (20, 1)
    for result in doc["results"]:
        assert sorted(r["jobs"] for r in result["runs"]) == [1, 2]
        assert all(r["files_per_s"] > 0 and r["music_h_per_s"] > 0 for r in result["runs"])
        assert all(r["loop_per_s"] > 0 for r in result["runs"])
        assert result["relative"] == pytest.approx(result["speedup"] / result["loop_speedup"])
        hours = doc["lakh_hours"][result["corpus"]]
        assert hours["1"] > hours["64"] > hours["1000"] > 0
    assert "Lakh MIDI Dataset" in capsys.readouterr().out
