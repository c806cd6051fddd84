"""The on-disk caches of the compiled code (numba's ``cache=True``): where, and kept readable.

Two caches: the lumped plant's integrator core (:mod:`sim.run.core`, ``sim-core-<hash>``) and
the MuJoCo plant's per-step law (:mod:`sim.plants.mujoco_fast`, ``sim-mujoco-<hash>``), each
in a directory keyed by a hash of its sources, numba's version and Python's: an edit or an
upgrade selects a new, empty directory. The base is ``MITL_SIM_CACHE_DIR``, else
``NUMBA_CACHE_DIR``, else the user cache directory (``$XDG_CACHE_HOME`` or ``~/.cache``,
``mitl-planner/``), else the temporary directory: the first writable one.

**A cache that heals.** numba reads its cache with ``pickle`` and lets the error out: an
index or data file overwritten with garbage (a torn write, a full disk, a bad copy) made
every simulation fail with ``UnpicklingError``, for good. :func:`check` reads every entry of
a cache before the compiled module is imported, as numba would (the index's version stamp
and its pickled body, each data file's pickle); a cache with an unreadable entry is
discarded (its files removed, a warning logged), and numba builds it again at the first
call. A cache that cannot be discarded raises :class:`CompiledCacheError`, which the job
workers report to ``/readyz``.
"""

from __future__ import annotations

import io
import logging
import os
import pickle
import tempfile
from pathlib import Path

from sim.errors import SimulationError

__all__ = ["CompiledCacheError", "cache_dir", "check"]

log = logging.getLogger("sim.compiled_cache")


class CompiledCacheError(SimulationError):
    """A compiled cache is unreadable and cannot be discarded (so it cannot be rebuilt)."""


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path):
            pass
    except OSError:
        return False
    return True


def cache_dir(leaf: str, what: str) -> Path:
    """The directory ``leaf`` under the first writable base (created; see the module doc)."""
    xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    bases = [os.environ.get("MITL_SIM_CACHE_DIR"), os.environ.get("NUMBA_CACHE_DIR"),
             str(Path(xdg) / "mitl-planner"),
             str(Path(tempfile.gettempdir()) / f"mitl-planner-{os.getuid()}")]
    for base in bases:
        if base and _writable(Path(base) / leaf):
            return Path(base) / leaf
    raise SimulationError(f"no writable directory for the {what}'s cache "
                          "(set MITL_SIM_CACHE_DIR)")


class _Stub:
    """Stands for every class a cache file's pickle names: the stream is read whole (so that
    garbage, a truncated or torn file fails as it would in numba), nothing is built or
    imported (100 data files take about 40 ms, not the 1.3 s of numba's own objects)."""

    def __new__(cls, *args: object, **kwargs: object) -> _Stub:
        return object.__new__(cls)

    def __init__(self, *args: object, **kwargs: object) -> None:
        pass

    def __setstate__(self, state: object) -> None:
        pass

    def __call__(self, *args: object, **kwargs: object) -> _Stub:
        return _Stub()


class _Probe(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> type[_Stub]:
        return _Stub


def _unreadable(path: Path) -> str | None:
    """Why numba could not read the cache file ``path``, or ``None`` when it can."""
    try:
        with open(path, "rb") as f:
            if path.suffix == ".nbi":
                _Probe(f).load()  # numba's version stamp, then the pickled (stamp, overloads)
                stamp_and_overloads = _Probe(io.BytesIO(f.read())).load()
                if not (isinstance(stamp_and_overloads, tuple) and len(stamp_and_overloads) == 2
                        and isinstance(stamp_and_overloads[1], dict)):
                    return "an index that is not (stamp, overloads)"
            else:
                _Probe(io.BytesIO(f.read())).load()
    except FileNotFoundError:
        return None  # removed meanwhile (another process healing it): nothing to read
    except Exception as exc:  # whatever the garbage makes pickle raise
        return f"{type(exc).__name__}: {exc}"[:200]
    return None


def check(folder: Path, what: str) -> list[str]:
    """Read every entry of the cache in ``folder``; if one is unreadable, discard the cache
    (log a warning) so that numba rebuilds it. Returns the names of the files removed.

    Raises :class:`CompiledCacheError` when an unreadable cache cannot be removed.
    """
    files = sorted(p for p in folder.rglob("*") if p.suffix in (".nbi", ".nbc"))
    bad = next(((p, why) for p in files if (why := _unreadable(p)) is not None), None)
    if bad is None:
        return []
    path, why = bad
    log.warning("the %s's compiled cache in %s has an unreadable entry (%s: %s): discarded, "
                "it is built again (about a minute)", what, folder, path.name, why)
    removed = []
    for p in files:
        try:
            p.unlink(missing_ok=True)
        except OSError as exc:
            raise CompiledCacheError(
                f"the {what}'s compiled cache in {folder} is unreadable ({path.name}: {why}) "
                f"and cannot be removed ({exc}): remove it, or set MITL_SIM_CACHE_DIR to a "
                "writable directory") from None
        removed.append(p.name)
    return removed
