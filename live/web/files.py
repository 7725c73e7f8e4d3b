"""What the web server may serve: a table of URL paths to files, made once.

The table holds the package's page (``live/web/static``, with the vendored
three.js and three-vrm) and the avatars being performed, each under a name of
ours (``/avatar/0.vrm``). A request's path is looked up in it as it came,
never joined to a folder or decoded into one, so no spelling of ``..``, no
percent-encoding and no absolute path reaches another file: what is not a key
is a 404.

    files = served_files([Path("me.vrm")])     {"/": ..., "/page.js": ..., "/avatar/0.vrm": ...}
    lookup(files, "/page.js?x=1") -> ServedFile | None
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

STATIC = Path(__file__).resolve().parent / "static"
SAMPLE_AVATAR = Path(__file__).resolve().parent.parent / "data" / "avatar.vrm"

CONTENT_TYPES = {
    ".html": "text/html; charset=utf-8",
    ".js": "text/javascript; charset=utf-8",
    ".css": "text/css; charset=utf-8",
    ".json": "application/json",
    ".vrm": "model/gltf-binary",
    ".glb": "model/gltf-binary",
    ".png": "image/png",
    ".md": "text/plain; charset=utf-8",
    "": "text/plain; charset=utf-8",      # the LICENSE files
}


@dataclass(frozen=True, slots=True)
class ServedFile:
    path: Path
    content_type: str
    cache: bool          # the vendored libraries do not change while the package is installed


def avatar_of(rig: str) -> Path:
    """The avatar a performer's page shows: its rig's VRM, else the sample."""
    from live.body.rig import AVATAR_SUFFIXES
    return Path(rig) if str(rig).lower().endswith(AVATAR_SUFFIXES) else SAMPLE_AVATAR


def avatar_url(index: int) -> str:
    return f"/avatar/{index}.vrm"


def served_files(avatars: Sequence[Path], static: Path = STATIC) -> dict[str, ServedFile]:
    """URL path -> file: every file under ``static`` of a known type, ``/`` for
    its index.html, and each avatar at :func:`avatar_url`."""
    table: dict[str, ServedFile] = {}
    for path in sorted(static.rglob("*")):
        kind = CONTENT_TYPES.get(path.suffix.lower())
        if not path.is_file() or kind is None or "__pycache__" in path.parts:
            continue
        rel = path.relative_to(static).as_posix()
        table["/" + rel] = ServedFile(path, kind, rel.startswith("vendor/"))
    if "/index.html" in table:
        table["/"] = table["/index.html"]
    for i, avatar in enumerate(avatars):
        table[avatar_url(i)] = ServedFile(Path(avatar).resolve(), CONTENT_TYPES[".vrm"], False)
    return table


def lookup(files: Mapping[str, ServedFile], target: str) -> ServedFile | None:
    """The file of a request target (its path, the query ignored), or None."""
    path = target.split("?", 1)[0].split("#", 1)[0]
    return files.get(path)
