"""The page's files as the package ships them (live/web/static): every module
the import map and the page name is there, and each vendored library is the
pinned file live/web/static/vendor/VENDOR.md names by sha256."""
from __future__ import annotations

import hashlib
import re
from pathlib import Path

from live.web.files import SAMPLE_AVATAR, STATIC, served_files

VENDOR = STATIC / "vendor"
PINS = Path(__file__).resolve().parent.parent / "live/web/static/vendor/VENDOR.md"
PINNED = re.compile(r"^\s+([0-9a-f]{64})\s+(\S+)$", re.MULTILINE)
IMPORTED = re.compile(r"""["'](/vendor/[^"']+)["']""")


def test_every_vendored_file_is_the_pinned_one():
    pins = PINNED.findall(PINS.read_text(encoding="utf-8"))
    assert len(pins) >= 6
    for digest, name in pins:
        path = VENDOR / name
        assert path.is_file(), f"{name} is missing from the package"
        assert hashlib.sha256(path.read_bytes()).hexdigest() == digest, name


def test_what_the_page_imports_is_served():
    table = served_files([SAMPLE_AVATAR])
    named = set(IMPORTED.findall((STATIC / "index.html").read_text(encoding="utf-8")))
    assert named, "the import map names no vendored module"
    for url in named:
        if url.endswith("/"):           # a prefix ("three/addons/"): every file under it
            assert any(u.startswith(url) for u in table), url
        else:
            assert url in table and table[url].path.is_file(), url
    assert SAMPLE_AVATAR.is_file()
