"""Every flag of every command tried with bad values, as a new user would.

The commands and their flags are found by walking live.cli's parsers, so a
new flag or command is covered without editing this file. Each command runs
in-process up to ``checks.start_work`` (where its checks end and its work
would begin), which raises here: a daemon, a render or a benchmark never
starts. Every answer must be free of tracebacks; an answer that refuses is one
line on stderr and exit 2; a value that cannot be right for the kind of check
its flag declares must be refused before the work.
"""
from __future__ import annotations

import argparse
import copy
import json
import shutil
import tempfile
from pathlib import Path

import pytest
import yaml

from live import cli
from live.commands import checks

DATA = Path(__file__).parent / "data" / "midi"
REEL = DATA / "permissive" / "folk_reel_sally_gardens_cre.mid"   # 43 s, one melody


class Started(Exception):
    """The command got past all its checks."""


def leaves(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()):
    """(command words, parser) of every command that runs (``bench live``...)."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield path, parser
    for action in subs:
        for name, sub in action.choices.items():
            yield from leaves(sub, (*path, name))


def samples(tmp: Path) -> dict[str, str]:
    folder = tmp / "a-folder"
    folder.mkdir()
    blob = tmp / "blob.bin"
    blob.write_bytes(bytes(range(256)) * 8)
    text = tmp / "notes.txt"
    text.write_text("just a line of text\n")
    return {"nan": "nan", "inf": "inf", "-inf": "-inf", "negative": "-1", "zero": "0",
            "huge": "1e308", "huge integer": "9" * 400, "empty": "", "wrong type": "abc",
            "missing folder": str(tmp / "no-such-folder" / "x.out"), "folder": str(folder),
            "binary file": str(blob), "text file": str(text)}


NUMBERS = {"nan", "inf", "-inf", "huge", "huge integer", "empty", "wrong type",
           "missing folder", "folder", "binary file", "text file"}
EVERY = NUMBERS | {"negative", "zero"}


def must_refuse(action: argparse.Action, values: dict[str, str]) -> set[str]:
    """The samples no value of this flag's kind of check can accept."""
    kind = action.type
    if action.choices is not None:
        return {k for k, v in values.items() if v not in action.choices}
    if isinstance(kind, checks.Size | checks.Endpoint | checks.MidiFile):
        return set(EVERY)
    if isinstance(kind, checks.Setting | checks.Bounded | checks.Numbers):
        return set(NUMBERS)     # a negative number or zero may be allowed
    if isinstance(kind, checks.RigArg):
        return EVERY - {"text file"}     # whether a text is a rig is load_rig's to say
    if isinstance(kind, checks.InputFile):
        return EVERY - {"text file"} if kind.text else EVERY - {"text file", "binary file"}
    if isinstance(kind, checks.OutputFile):
        return {"empty", "missing folder", "folder"}
    if isinstance(kind, checks.OutputFolder):
        return {"empty", "missing folder", "binary file", "text file"}
    if isinstance(kind, checks.Name):
        return {"empty"}
    return set()      # a free string: no traceback is all that can be asked


def valid_value(action: argparse.Action) -> str:
    if isinstance(action.type, checks.MidiFile):
        return "demo"
    if isinstance(action.type, checks.CorpusInput):
        return str(DATA / "permissive")
    if isinstance(action.type, checks.OutputFolder):
        return tempfile.gettempdir()      # the probes stop before anything is written
    raise AssertionError(f"no valid value known for the required {action.dest}")


def probes(tmp: Path):
    """(argv, sample name or None, must be refused) for every flag of every command."""
    values = samples(tmp)
    for words, parser in leaves(cli.build_parser([])):
        actions = [a for a in parser._actions
                   if not isinstance(a, argparse._HelpAction | argparse._SubParsersAction)]
        required = {a: valid_value(a) for a in actions
                    if a.required or (not a.option_strings and a.nargs is None)}
        for action in actions:
            base = list(words)
            for other, value in required.items():
                if other is not action:
                    base += list(other.option_strings[:1]) + [value]
            if action.option_strings:
                flag = max(action.option_strings, key=len)
                if action.nargs == 0:      # a switch: it takes no value
                    yield [*base, f"{flag}=abc"], f"{flag}=abc", True
                    continue
                refuse = must_refuse(action, values)
                for name, value in values.items():
                    yield [*base, f"{flag}={value}"], name, name in refuse
            else:
                refuse = must_refuse(action, values)
                for name, value in values.items():
                    yield [*base, "--", value], name, name in refuse


@pytest.fixture
def stopped(monkeypatch):
    def stop() -> None:
        raise Started
    monkeypatch.setattr(checks, "start_work", stop)


@pytest.fixture
def parser_once(monkeypatch):
    """One parser per command for all the probes (argparse keeps no state
    between parses), as building one costs more than most probes."""
    built: dict[str, argparse.ArgumentParser] = {}
    build = cli.build_parser

    def build_parser(argv=None, every=True):
        word = argv[0] if argv else ""
        if (word, every) not in built:
            built[word, every] = build(argv, every)
        return built[word, every]
    monkeypatch.setattr(cli, "build_parser", build_parser)


@pytest.fixture
def yaml_once(monkeypatch):
    """The same few YAML files (config.yaml, the rigs) are read by hundreds of
    probes: each text is parsed once (pure-Python PyYAML takes 50 ms a file),
    and every probe gets its own copy."""
    parsed: dict[str, object] = {}
    parse = yaml.safe_load

    def safe_load(text):
        if not isinstance(text, str):
            return parse(text)
        if text not in parsed:
            parsed[text] = parse(text)
        return copy.deepcopy(parsed[text])
    monkeypatch.setattr(yaml, "safe_load", safe_load)


def ask(argv: list[str], capsys) -> tuple[int | None, str]:
    """The exit code (None: the command got to its work) and stderr."""
    try:
        code = cli.main(argv)
    except Started:
        code = None
    return code, capsys.readouterr().err


def test_every_flag_of_every_command_refuses_bad_values_in_one_line(
        tmp_path, monkeypatch, capsys, stopped, yaml_once, parser_once):
    monkeypatch.chdir(tmp_path)      # default outputs (bench-*.json) land here, if anywhere
    accepted_wrongly, answered_badly = [], []
    count = 0
    for argv, sample, refuse in probes(tmp_path):
        count += 1
        code, err = ask(argv, capsys)
        lines = err.strip().splitlines()
        if "Traceback" in err:
            answered_badly.append((argv, "a traceback"))
        elif code is None:
            if refuse:
                accepted_wrongly.append((argv, sample))
        elif code != 2 or len(lines) != 1:
            answered_badly.append((argv, f"exit {code}, {len(lines)} lines: {err[-300:]}"))
    assert not answered_badly, answered_badly[:10]
    assert not accepted_wrongly, accepted_wrongly[:20]
    assert count > 500        # the walk found the commands and their flags


def test_the_walk_finds_every_command_and_their_flags():
    words = {w for w, _ in leaves(cli.build_parser([]))}
    assert {("run",), ("segment",), ("render",), ("batch",), ("replay",), ("ports",),
            ("bench", "segment"), ("bench", "render"), ("bench", "live"),
            ("bench", "view")} <= words
    flags = {f for _, p in leaves(cli.build_parser([])) for a in p._actions
             for f in a.option_strings}
    assert {"--lookahead", "--stats-json", "--json", "--plot", "--frames", "--video",
            "--out", "--config", "--rig"} <= flags


def test_every_flag_that_takes_a_value_declares_its_check():
    """So that the walk above knows what each must refuse: a choice, or a
    check from live.commands.checks (a bare type=float would let NaN in)."""
    unchecked = [(words, a.option_strings or a.dest)
                 for words, parser in leaves(cli.build_parser([])) for a in parser._actions
                 if a.nargs != 0 and a.choices is None
                 and not isinstance(a, argparse._HelpAction | argparse._SubParsersAction)
                 and type(a.type).__module__ != checks.__name__]
    assert not unchecked


@pytest.mark.parametrize("argv", [["run", "--lookahead", "nan"],
                                  ["segment", "demo", "--online", "--lookahead", "nan"],
                                  ["bench", "live", "--lookahead", "nan"]])
def test_one_value_has_the_same_bounds_in_every_command(argv, capsys, stopped):
    code, err = ask(argv, capsys)
    assert code == 2
    assert "live.lookahead_s = nan: must be a number in [0.0, 60.0]" in err


@pytest.mark.parametrize("argv,needle", [
    (["render", "demo", "-o", "/nonexistent/dir/x.bvh"], "no folder /nonexistent/dir"),
    (["render", "demo", "--json", "/nonexistent/dir/x.json"], "--json: /nonexistent/dir/x.json"),
    (["render", "demo", "--plot", "{folder}"], "is a folder, not a file"),
    (["render", "demo", "--frames", "{blob}"], "is a file, not a folder"),
    (["render", "demo", "--plot", "x.nosuchformat"], "matplotlib writes no .nosuchformat"),
    (["run", "demo", "--stats-json", "/nonexistent/x.json"], "--stats-json: /nonexistent/x.json"),
    (["segment", "demo", "--config", "{blob}"], "blob.bin: not a config file (binary)"),
    (["render", "demo", "--rig", "{vrm}"], "avatar.vrm: not a VRM"),
    (["render", "demo", "--rig", "avatar.vrm"], "avatar.vrm: not a VRM"),
    (["render", "demo", "--rig", "{blob}"], "blob.bin: not a rig file (binary)"),
    (["run", "--config", "{shots}"], "view.screenshot_dir /nonexistent/shots: no folder"),
])
def test_named_refusals_name_the_flag_the_path_and_the_cause(argv, needle, tmp_path, monkeypatch,
                                                             capsys, stopped):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a-folder").mkdir()
    (tmp_path / "blob.bin").write_bytes(b"\x00\xff" * 100)
    shutil.copy(tmp_path / "blob.bin", tmp_path / "avatar.vrm")
    (tmp_path / "shots.yaml").write_text("view:\n  screenshot_dir: /nonexistent/shots\n")
    paths = {"folder": tmp_path / "a-folder", "blob": tmp_path / "blob.bin",
             "vrm": tmp_path / "avatar.vrm", "shots": tmp_path / "shots.yaml"}
    code, err = ask([a.format(**paths) for a in argv], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert needle in err and "Traceback" not in err


def test_render_output_lost_during_the_work_is_kept_aside(tmp_path, monkeypatch, capsys):
    """The folder of -o is there at the start and gone when the BVH is written."""
    gone = tmp_path / "gone"
    gone.mkdir()
    monkeypatch.setattr(checks, "start_work", lambda: gone.rmdir())
    code = cli.main(["render", str(REEL), "--fps", "10", "-o", str(gone / "x.bvh"),
                     "--json", str(tmp_path / "x.json")])
    out, err = capsys.readouterr()
    assert code == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert f"-o/--output {gone / 'x.bvh'}: cannot write" in lines[0]
    kept = Path(lines[0].split("kept in ")[1].split(";")[0].strip())
    try:
        text = kept.read_text()
        assert text.startswith("HIERARCHY") and "MOTION" in text
        # the kept BVH has the render's frames: 10 fps over the piece
        frames = int(text.split("Frames:")[1].split()[0])
        doc = json.loads((tmp_path / "x.json").read_text())   # the other output was written
        assert frames == doc["frames"] > 0
        assert str(tmp_path / "x.json") in out
    finally:
        kept.unlink(missing_ok=True)


def test_run_stats_lost_during_the_show_are_printed_to_stderr(tmp_path, monkeypatch, capsys):
    """A real headless run of a short piece whose --stats-json folder is removed
    once the checks are done: the figures come out on stderr, exit non-zero."""
    gone = tmp_path / "gone"
    gone.mkdir()
    monkeypatch.setattr(checks, "start_work", lambda: gone.rmdir())
    code = cli.main(["run", str(REEL), "--headless", "--no-vmc", "--no-control",
                     "--speed", "20", "--lookahead", "0.5", "--stats-json", str(gone / "s.json")])
    err = capsys.readouterr().err
    assert code == 1 and "Traceback" not in err
    lines = err.strip().splitlines()
    assert f"--stats-json {gone / 's.json'}: cannot write" in lines[-1]
    figures = json.loads(lines[-2])
    assert figures["frames"] > 0 and figures["segments"] > 0
    assert not gone.exists()
