"""What a job runner is written against: its progress callback, its artifacts, its failure.

A runner (:mod:`app.jobs.runners` keeps the registry) is ``runner(inputs, progress)``: it
takes the job's JSON inputs and a :data:`Progress` callback (fraction done, 0..1) and returns
``(result, artifacts)``, JSON-able data and named bytes (:data:`Artifacts`); it raises
:class:`JobFailed` with the reason shown to the client. Nothing here imports a runner, so
runners (:mod:`app.jobs.simulation`) and the registry both import this module.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["Artifacts", "JobFailed", "Progress", "Runner"]

Progress = Callable[[float], None]
Artifacts = dict[str, bytes]
Runner = Callable[[dict[str, Any], Progress], tuple[Any, Artifacts]]


class JobFailed(Exception):
    """A runner's failure whose message is the reason shown to the client."""
