"""Fixtures every test folder may use.

``live_servers`` gives live HTTP servers shared across tests: a test (or a module- or
session-scoped fixture) asks for ``live_servers(**env)`` and gets the base URL of a server with
those ``MITL_*`` settings, started on first use and shared by every later request for the same
settings in this pytest process (one xdist worker); all are stopped at the end of the session.
Starting a server (uvicorn, the app, its planning and job workers warming up) costs seconds of
CPU: share one wherever a test does not need a server of its own (one it kills, fills or
starves). Each server gets its own data directory.

    def test_something(live_servers):
        url = live_servers()                      # the default settings, 2 job workers
        keyed = live_servers(MITL_API_KEY="k")    # another shared server
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import ExitStack

import pytest

from tests.contract.live import live_server


@pytest.fixture(scope="session")
def live_servers(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Callable[..., str]]:
    """``live_servers(**env)``: the URL of the shared live server with these settings."""
    started: dict[tuple[tuple[str, str], ...], str] = {}
    with ExitStack() as stack:

        def get(**env: str) -> str:
            key = tuple(sorted(env.items()))
            if key not in started:
                folder = tmp_path_factory.mktemp("live-data")
                started[key] = stack.enter_context(live_server(folder, **env))
            return started[key]

        yield get
