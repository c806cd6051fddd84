"""The service layer: the FastAPI app, the job worker and the command line."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("mitl-planner")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0"
