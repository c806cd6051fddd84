"""The service layer: the FastAPI app, the job worker and the command line.

``__version__`` is read from the installed metadata on first use (PEP 562): reading it costs
about 30 ms of imports that the command line's plan and verify do not need.
"""

from __future__ import annotations


def __getattr__(name: str) -> str:
    if name != "__version__":
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from importlib.metadata import PackageNotFoundError, version

    try:
        found = version("mitl-planner")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        found = "0.0.0"
    globals()["__version__"] = found
    return found
