"""The suite's tiers, and shared fixtures.

Tiers (chosen once, here and in pyproject.toml's markers): a test on real
clocks (JACK, UDP peers, windows, subprocess daemons, browsers: the ``jack``,
``display`` and ``network`` markers imply it) is ``realtime``; a long one is
``slow``. A plain ``python3 -m pytest`` runs the fast tier, the others
deselected with a line that says so; ``-m realtime``, ``-m slow`` or ``--all``
runs them, and so does naming test files or node ids on the command line.
Under CI (``CI`` set) every tier runs.

``jack_server``: one private JACK dummy server (real-time where allowed) per test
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

TIERS = ("realtime", "slow")                      # deselected by a plain run
IMPLIES_REALTIME = ("jack", "display", "network")


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--all", action="store_true", dest="all_tiers",
                     help="run every tier: fast, realtime and slow (the default under CI)")


def runs_every_tier(config: pytest.Config) -> bool:
    return bool(config.getoption("all_tiers") or os.environ.get("CI") or config.getoption("markexpr")
                or config.args_source == pytest.Config.ArgsSource.ARGS)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if any(item.get_closest_marker(name) for name in IMPLIES_REALTIME):
            item.add_marker(pytest.mark.realtime)
    if runs_every_tier(config):
        module_rank: dict[str, int] = {}
        for item in items:
            key = item.nodeid.split("::")[0]
            module_rank[key] = min(module_rank.get(key, 2), tier_rank(item))
        items.sort(key=lambda item: module_rank[item.nodeid.split("::")[0]])
        return
    kept, left = [], []
    for item in items:
        (left if any(item.get_closest_marker(t) for t in TIERS) else kept).append(item)
    if left:
        config.hook.pytest_deselected(items=left)
        config.stash[_DESELECTED] = len(left)
        if hasattr(config, "workeroutput"):     # an xdist worker: the count goes to the controller
            config.workeroutput["tiers_deselected"] = len(left)
        items[:] = kept


_DESELECTED = pytest.StashKey[int]()

# Workers for -n auto. The fast tier is CPU-bound: one a core. The realtime
# tests mostly wait on clocks (a piece replayed, a daemon started), so with
# them twice as many keep the cores busy.
REALTIME_WORKERS_PER_CORE = 2


def pytest_xdist_auto_num_workers(config: pytest.Config) -> int:
    cores = len(os.sched_getaffinity(0))
    return cores * (REALTIME_WORKERS_PER_CORE if runs_every_tier(config) else 1)


def tier_rank(item: pytest.Item) -> int:
    """Slow modules first, then realtime, then the fast tier: the long ones
    start at once on their workers instead of making the run's tail."""
    return 0 if item.get_closest_marker("slow") else 1 if item.get_closest_marker("realtime") else 2


def pytest_testnodedown(node, error) -> None:
    """xdist's controller collects nothing itself: it hears the count from a worker."""
    left = getattr(node, "workeroutput", {}).get("tiers_deselected")
    if left:
        node.config.stash[_DESELECTED] = left


def pytest_report_header(config: pytest.Config) -> str | None:
    if runs_every_tier(config):
        return "tiers: all (fast, realtime, slow)"
    return "tiers: fast only (python3 -m pytest --all runs realtime and slow too)"


def pytest_terminal_summary(terminalreporter, config: pytest.Config) -> None:
    left = config.stash.get(_DESELECTED, 0)
    if left:
        terminalreporter.write_line(f"fast tier: {left} realtime/slow tests not run "
                                    "(-m realtime, -m slow or --all runs them)")


def _without_jack(reason: str) -> None:
    if os.environ.get("CI"):
        pytest.fail(f"{reason} (CI must run the JACK tests: bash tests/setup.sh installs it)")
    pytest.skip(f"{reason}; bash tests/setup.sh installs it")


def pytest_runtest_setup(item: pytest.Item) -> None:
    if item.get_closest_marker("jack") and shutil.which("jackd") is None:
        _without_jack("JACK (jackd) is not installed")


@pytest.fixture(scope="session")
def jack_server() -> Iterator[JackServer]:
    # with real-time priority where the machine grants it, as on a musician's
    # machine: then a loaded machine makes the clients late, not JACK itself
    # miss cycles (and drop their MIDI for every client)
    server = JackServer(realtime=True)
    try:
        try:
            server.start()
        except RuntimeError:
            server = JackServer().start()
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
