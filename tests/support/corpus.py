"""Small corpora for the batch tests, and ways to read what a batch wrote:
its manifest, its output tree as bytes, a BVH decoded to world positions by
the independent ``bvh`` parser."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
from bvh import Bvh

DATA = Path(__file__).resolve().parent.parent / "data" / "midi"
# short pieces (under 45 s) with a melody and a rhythm
SHORT = ("permissive/drumkit_on_channel1_funk_kit_tonejs.mid",
         "permissive/drums_blues_shuffle_112bpm_gmd.mid",
         "permissive/folk_english_dusty_miller_magenta.mid")
BROKEN = ("badinput/jazzsoft_test-empty-file.mid",
          "badinput/jazzsoft_test-not-a-midi-file.mid",
          "badinput/nfroidure_MIDIBadTrackHdr.mid")


def small_corpus(folder: Path, names: tuple[str, ...] = SHORT + BROKEN[:1]) -> Path:
    """Copies of ``names`` under ``folder``, in their data sub-folders."""
    for name in names:
        target = folder / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(DATA / name, target)
    return folder


def manifest_lines(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "manifest.jsonl").read_text().splitlines()]


def by_input(out: Path) -> dict[str, dict]:
    return {r["input"]: r for r in manifest_lines(out)}


def output_tree(out: Path) -> dict[str, bytes]:
    """Every output file under ``out`` (the manifest aside) by its relative path."""
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*"))
            if p.is_file() and p.name != "manifest.jsonl"}


def partial_files(out: Path) -> list[Path]:
    return [p for p in out.rglob("*") if ".partial-" in p.name]


def axis_rotation(axis: str, degrees: np.ndarray) -> np.ndarray:
    """Elementary rotation matrices, written out here so the tests do not
    lean on scipy's Euler conventions."""
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    one, nil = np.ones_like(a), np.zeros_like(a)
    rows = {"X": [[one, nil, nil], [nil, c, -s], [nil, s, c]],
            "Y": [[c, nil, s], [nil, one, nil], [-s, nil, c]],
            "Z": [[c, -s, nil], [s, c, nil], [nil, nil, one]]}[axis]
    return np.moveaxis(np.array(rows), (0, 1), (-2, -1))


def bvh_world(text: str) -> tuple[Bvh, list[str], np.ndarray, np.ndarray]:
    """(the parsed file, its joint names, world positions (frames, joints, 3),
    world rotation matrices (frames, joints, 3, 3)) from the BVH's channels
    alone: each rotation the product of its channels in their listed order."""
    parsed = Bvh(text)
    names = parsed.get_joints_names()
    frames = np.array(parsed.frames, dtype=float)
    rot: dict[str, np.ndarray] = {}
    pos: dict[str, np.ndarray] = {}
    for name in names:
        channels = parsed.joint_channels(name)
        start = parsed.get_joint_channels_index(name)
        local = np.broadcast_to(np.eye(3), (len(frames), 3, 3))
        for k, channel in enumerate(channels):
            if channel.endswith("rotation"):
                local = local @ axis_rotation(channel[0], frames[:, start + k])
        parent = parsed.joint_parent(name)
        if parent is None:
            pos[name] = frames[:, start:start + 3]
            rot[name] = local
        else:
            pos[name] = pos[parent.name] + rot[parent.name] @ np.array(parsed.joint_offset(name))
            rot[name] = rot[parent.name] @ local
    return (parsed, names, np.stack([pos[n] for n in names], axis=1),
            np.stack([rot[n] for n in names], axis=1))
