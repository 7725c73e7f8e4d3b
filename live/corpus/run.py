"""A batch from start to end: which inputs are done already (and skipped),
the rest run by a runner (live.corpus.pool), every record into the manifest
as it comes, and the manifest rewritten with one line per input at the end,
interrupted or not."""
from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from live.corpus.atomic import sweep
from live.corpus.inputs import Source
from live.corpus.job import FORMATS, Settings, Task, record
from live.corpus.manifest import (
    DONE,
    FAILED,
    NAME,
    OK,
    SKIPPED,
    Appender,
    Record,
    read_manifest,
    rewrite,
)
from live.corpus.pool import Runner

DONE_BEFORE = "done in an earlier run"


@dataclass(frozen=True, slots=True)
class Summary:
    inputs: int
    ok: int                # rendered by this run
    failed: int            # by this run, or earlier and not tried again
    skipped: int           # done by an earlier run
    music_s: float         # of the files rendered by this run
    seconds: float
    manifest: Path
    interrupted: bool = False

    @property
    def left(self) -> int:
        return self.inputs - self.ok - self.failed - self.skipped


def _is_done(previous: Record | None, task: Task, out: Path, wanted: dict[str, Any]) -> bool:
    return (previous is not None and previous.get("status") in DONE
            and previous.get("settings") == wanted
            and all((out / task.output(fmt)).is_file() for fmt in task.formats))


def plan(sources: Sequence[Source], out: Path, formats: tuple[str, ...], settings: Settings,
         previous: dict[str, Record], retry_failed: bool) -> tuple[list[Task], dict[str, Record]]:
    """(the tasks to run, the records that stand without running: skipped,
    failed before and not tried again, or two inputs writing the same outputs)."""
    tasks: list[Task] = []
    standing: dict[str, Record] = {}
    stems: dict[str, str] = {}
    wanted = settings.as_json()
    for source in sources:
        task = Task(source.input, str(out), str(source.stem), formats, settings)
        before = previous.get(source.input)
        first = stems.setdefault(task.stem, source.input)
        if first != source.input:
            standing[source.input] = record(task, FAILED, time.perf_counter(),
                                            f"its outputs would overwrite those of {first}")
        elif _is_done(before, task, out, wanted):
            assert before is not None
            there = [task.output(fmt) for fmt in FORMATS if (out / task.output(fmt)).is_file()]
            standing[source.input] = {**before, "status": SKIPPED, "reason": DONE_BEFORE,
                                      "outputs": there}
        elif (before is not None and before.get("status") == FAILED and not retry_failed
              and before.get("settings") == wanted):
            standing[source.input] = before
        else:
            tasks.append(task)
    return tasks, standing


def run_batch(sources: Sequence[Source], out: str | Path, formats: tuple[str, ...],
              settings: Settings, runner: Runner, retry_failed: bool = False,
              on_record: Callable[[Record, int, int], None] | None = None) -> Summary:
    """Render ``sources`` into ``out``; ``on_record(record, done, to_do)`` after each."""
    started = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sweep(out)
    manifest = out / NAME
    previous = read_manifest(manifest)
    tasks, standing = plan(sources, out, formats, settings, previous, retry_failed)
    latest = dict(standing)
    shared = settings.as_json()     # one dict for every record's settings: a corpus has many
    done, music_s = 0, 0.0
    interrupted = False
    with Appender(manifest) as appender:
        for new in standing.values():
            if new.get("status") == FAILED and new is not previous.get(new["input"]):
                appender.add(new)

        def emit(rec: Record) -> None:
            nonlocal done, music_s
            appender.add(rec)
            if rec.get("settings") == shared:
                rec["settings"] = shared
            latest[rec["input"]] = rec
            done += 1
            if rec["status"] == OK:
                music_s += rec["duration_s"] or 0.0
            if on_record is not None:
                on_record(rec, done, len(tasks))
        try:
            runner(tasks, emit)
        except KeyboardInterrupt:
            interrupted = True
    ours = {s.input for s in sources}
    rewrite(manifest, [latest.get(s.input) or previous[s.input] for s in sources
                       if s.input in latest or s.input in previous]
            + [r for key, r in previous.items() if key not in ours])
    sweep(out)
    statuses = [latest[s.input]["status"] for s in sources if s.input in latest]
    return Summary(
        inputs=len(sources), ok=statuses.count(OK), failed=statuses.count(FAILED),
        skipped=statuses.count(SKIPPED),
        music_s=music_s,
        seconds=time.perf_counter() - started, manifest=manifest, interrupted=interrupted)
