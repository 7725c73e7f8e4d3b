"""Shared fixtures. ``jack_server``: one private JACK dummy server per test
session (tests/jack.py), with JACK_DEFAULT_SERVER set for this process while
it runs; mark the tests that use it ``@pytest.mark.jack``."""
from __future__ import annotations

import os
from collections.abc import Iterator

import pytest

from tests.jack import JackServer, JackUnavailable


@pytest.fixture(scope="session")
def jack_server() -> Iterator[JackServer]:
    server = JackServer()
    try:
        server.start()
    except JackUnavailable as err:
        pytest.fail(str(err))   # never skip: tests/setup.sh installs jackd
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
