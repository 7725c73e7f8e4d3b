"""A corpus of MIDI files rendered to a motion data set (docs/DATASET.md).

- ``discover(inputs, out) -> [Source]``: folders, globs, list files and files
  turned into sources, each with its outputs' path mirroring the input tree
  (live.corpus.inputs);
- ``render_file(Task) -> record``: one file read, rendered as ``render`` does
  and written atomically in the formats asked for; a broken file is a
  ``failed`` record with its one-line reason (live.corpus.job);
- ``runner_for(jobs, client)``: the tasks here, over a process pool, or on a
  Dask cluster (``connect(address)``) (live.corpus.pool);
- ``run_batch(...) -> Summary``: what is done already skipped, the rest run,
  ``DIR/manifest.jsonl`` kept true throughout (live.corpus.run,
  live.corpus.manifest, live.corpus.atomic).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from live import lazy_exports
from live.corpus.inputs import Source, discover, input_problem
from live.corpus.job import FORMATS, Settings, Task, render_file
from live.corpus.manifest import NAME as MANIFEST_NAME
from live.corpus.manifest import read_manifest
from live.corpus.pool import connect, require_dask, runner_for
from live.corpus.run import Summary, run_batch

if TYPE_CHECKING:   # handed out when first asked for
    from live.corpus.synthetic import write_corpus

__all__ = ["FORMATS", "MANIFEST_NAME", "Settings", "Source", "Summary", "Task", "connect",
           "discover", "input_problem", "read_manifest", "render_file", "require_dask",
           "run_batch", "runner_for", "write_corpus"]

__getattr__ = lazy_exports(__name__, __file__, __all__)
