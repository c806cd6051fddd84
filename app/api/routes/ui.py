"""``/`` and ``/ui``: the page that plans and simulates in the browser.

Plain HTML, CSS and JavaScript from ``app/ui/static/`` (shipped as package data, no CDN, no
build step). The page calls the same ``/v1`` routes a client would; it is open even when an
API key is set (the key is typed into the page and kept in the tab's session storage).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fastapi import APIRouter, FastAPI
from fastapi.responses import FileResponse
from fastapi.staticfiles import StaticFiles

STATIC = Path(__file__).resolve().parents[2] / "ui" / "static"

router = APIRouter(include_in_schema=False)

CSP = ("default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' blob: data:; "
       "connect-src 'self'; object-src 'none'; base-uri 'none'; form-action 'none'; "
       "frame-ancestors 'none'")
"""The page's Content-Security-Policy: its own scripts and styles only (no inline script, no
style attribute), images also from the blobs it fetches the plots into. Scoped to the page:
/docs and /redoc start from inline scripts of their own."""


def _page() -> FileResponse:
    return FileResponse(STATIC / "index.html", media_type="text/html",
                        headers={"Cache-Control": "no-cache", "Content-Security-Policy": CSP,
                                 "X-Content-Type-Options": "nosniff"})


@router.get("/")
def root() -> FileResponse:
    """The page."""
    return _page()


@router.get("/ui")
def ui() -> FileResponse:
    """The page, at its own name."""
    return _page()


@router.get("/ui/model.json")
def model() -> dict[str, Any]:
    """What the page draws but the API does not return: the grasp points of the paper's
    three agents in the object frame (m), the only system ``/v1/simulations`` simulates."""
    from sim.model.params import paper_rod_system

    system = paper_rod_system()
    return {
        "grasps": [list(g.offset) for g in system.grasps],
        "agents": [a.name or f"agent {i + 1}" for i, a in enumerate(system.agents)],
    }


def install(app: FastAPI) -> None:
    """Serve the page and its files."""
    app.include_router(router)
    app.mount("/ui/static", StaticFiles(directory=STATIC), name="ui-static")
