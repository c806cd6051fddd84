"""Fixtures of the browser tests: Debian's chromium driven by Playwright, a live server.

Playwright's own browser builds cannot be downloaded here, so the tests launch the
system's ``/usr/bin/chromium`` (``apt-get install chromium``; ``.ci/run`` installs it) and
are skipped, saying why, where it or the ``playwright`` package is missing. Screenshots of
each state go to ``tests/ui/artifacts/`` (git-ignored).
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

ARTIFACTS = Path(__file__).resolve().parent / "artifacts"
CHROMIUM = os.environ.get("MITL_TEST_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run",
                 "--disable-quic"]
API_KEY = "ui-test-key"
LOOPBACK = ("127.0.0.1", "localhost", "[::1]", "::1")


def _why_not() -> str | None:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "the playwright package is not installed (it is in the 'test' extra)"
    if not Path(CHROMIUM).is_file():
        return (f"no chromium at {CHROMIUM}: install Debian's package (apt-get install -y "
                "chromium; .ci/run does) or set MITL_TEST_CHROMIUM")
    return None


@pytest.fixture(scope="session")
def browser() -> Iterator[Any]:
    """One headless chromium for the session."""
    reason = _why_not()
    if reason is not None:
        pytest.skip(reason)
    from playwright.sync_api import sync_playwright

    ARTIFACTS.mkdir(exist_ok=True)
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture(scope="module")
def server(live_servers: Callable[..., str]) -> str:
    """A live server with no API key (shared: tests/conftest.py)."""
    return live_servers()


@pytest.fixture(scope="module")
def keyed_server(live_servers: Callable[..., str]) -> str:
    """A live server that asks for the API key ``API_KEY`` (shared: tests/conftest.py)."""
    return live_servers(MITL_API_KEY=API_KEY)


@dataclass
class Page:
    """A browser page with what it logged and every host it tried to reach."""

    page: Any
    base: str
    errors: list[str] = field(default_factory=list)
    hosts: set[str] = field(default_factory=set)
    requests: list[str] = field(default_factory=list)

    def shot(self, name: str) -> Path:
        """A full-page screenshot in the artefact folder, and the requests so far beside it."""
        path = ARTIFACTS / f"{name}.png"
        self.page.screenshot(path=str(path), full_page=True)
        path.with_suffix(".requests.txt").write_text("\n".join(self.requests) + "\n")
        return path


@pytest.fixture
def open_page(browser: Any) -> Iterator[Any]:
    """``open_page(base_url, path="/")``: a fresh context and page (its own session storage),
    its console errors and page errors recorded, and the host of any request that leaves
    the loopback address recorded."""
    from urllib.parse import urlsplit

    contexts = []

    def make(base: str, path: str = "/") -> Page:
        context = browser.new_context(viewport={"width": 1400, "height": 1000})
        contexts.append(context)
        page = context.new_page()
        page.set_default_timeout(60_000)
        out = Page(page, base)

        def request(r: Any) -> None:
            out.requests.append(f"-> {r.method} {r.url}")
            host = urlsplit(r.url).hostname or ""
            if r.url.startswith(("http:", "https:", "ws:", "wss:")) and host not in LOOPBACK:
                out.hosts.add(host)

        # Requests are watched, not intercepted: an intercepted request waits for this
        # process to let it go, and there is no network here anyway.
        page.on("request", request)
        page.on("requestfinished", lambda r: out.requests.append(f"<- {r.method} {r.url}"))
        page.on("requestfailed", lambda r: out.requests.append(
            f"!! {r.method} {r.url} {r.failure}"))
        page.on("console", lambda m: out.errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: out.errors.append(f"page error: {e}"))
        page.goto(base + path)
        return out

    yield make
    for c in contexts:
        c.close()
