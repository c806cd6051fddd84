"""``/docs`` (Swagger UI) and ``/redoc`` (ReDoc), served without any CDN.

The JavaScript and CSS come from the pip package ``fastapi-standalone-docs``, which ships
Swagger UI (Apache-2.0) and ReDoc (MIT) with their licences; the app serves them under
``/docs/assets/`` and ``/redoc/assets/``, so both pages render with the network off.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from fastapi import FastAPI, Request
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html
from fastapi.responses import FileResponse, HTMLResponse
from fastapi.staticfiles import StaticFiles

FAVICON = "/ui/static/favicon.svg"


def assets_dir() -> Path:
    """The folder of the Swagger UI and ReDoc files inside ``fastapi-standalone-docs``."""
    return Path(str(resources.files("fastapi_standalone_docs") / "static"))


def install(app: FastAPI) -> None:
    """Serve ``/docs`` and ``/redoc`` and their assets (the app is built with
    ``docs_url=None, redoc_url=None``)."""
    static = assets_dir()
    app.mount("/docs/assets", StaticFiles(directory=static / "swagger"), name="swagger-assets")
    app.mount("/redoc/assets", StaticFiles(directory=static / "redoc"), name="redoc-assets")
    title = app.title

    @app.get("/docs", include_in_schema=False)
    def swagger(request: Request) -> HTMLResponse:
        root = request.scope.get("root_path", "")
        return get_swagger_ui_html(
            openapi_url=root + (app.openapi_url or "/openapi.json"),
            title=f"{title}: API (Swagger UI)",
            swagger_js_url=root + "/docs/assets/swagger-ui-bundle.js",
            swagger_css_url=root + "/docs/assets/swagger-ui.css",
            swagger_favicon_url=root + FAVICON,
        )

    @app.get("/redoc", include_in_schema=False)
    def redoc(request: Request) -> HTMLResponse:
        root = request.scope.get("root_path", "")
        return get_redoc_html(
            openapi_url=root + (app.openapi_url or "/openapi.json"),
            title=f"{title}: API (ReDoc)",
            redoc_js_url=root + "/redoc/assets/redoc.standalone.js",
            redoc_favicon_url=root + FAVICON,
            with_google_fonts=False,
        )

    @app.get("/redoc/logo-mini.svg", include_in_schema=False)
    def redoc_logo() -> FileResponse:
        # ReDoc asks for its logo beside the page, not beside its script
        return FileResponse(static / "redoc" / "logo-mini.svg", media_type="image/svg+xml")
