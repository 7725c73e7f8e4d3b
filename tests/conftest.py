"""Shared fixtures. ``jack_server``: one private JACK dummy server per test
session (tests/support/jack.py), with JACK_DEFAULT_SERVER set for this process while
it runs; mark the tests that use it ``@pytest.mark.jack``.

Without JACK a plain ``pytest`` skips the JACK tests and says why; under CI (the
``CI`` environment variable set) a missing JACK fails them, since
``tests/setup.sh`` installs it there."""
from __future__ import annotations

import os
import shutil
from collections.abc import Iterator

import pytest

from tests.support.jack import JackServer, JackUnavailable


def _without_jack(reason: str) -> None:
    if os.environ.get("CI"):
        pytest.fail(f"{reason} (CI must run the JACK tests: bash tests/setup.sh installs it)")
    pytest.skip(f"{reason}; bash tests/setup.sh installs it")


def pytest_runtest_setup(item: pytest.Item) -> None:
    if item.get_closest_marker("jack") and shutil.which("jackd") is None:
        _without_jack("JACK (jackd) is not installed")


@pytest.fixture(scope="session")
def jack_server() -> Iterator[JackServer]:
    server = JackServer()
    try:
        server.start()
    except JackUnavailable as err:
        _without_jack(str(err))
    saved = os.environ.get("JACK_DEFAULT_SERVER")
    os.environ["JACK_DEFAULT_SERVER"] = server.name
    try:
        yield server
    finally:
        if saved is None:
            os.environ.pop("JACK_DEFAULT_SERVER", None)
        else:
            os.environ["JACK_DEFAULT_SERVER"] = saved
        server.stop()
