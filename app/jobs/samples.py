"""A simulation's samples: their size estimated before the job is accepted, and their rows
as NDJSON, the separate resource ``GET /v1/jobs/{id}/samples``.

A sample row holds ``50 + 6 N`` numbers for ``N`` agents (``t``; the object's and the desired
pose, 12; six each of ``e_s``, ``rho_s``, ``xi_s``, ``e_v``, ``rho_v``, ``xi_v``; ``u``, six per
agent; the region and the transition). The trace has about ``sample_rate x duration`` rows
(one more per transition, at most, for its end). A JSON number takes at most
:data:`BYTES_PER_VALUE` bytes: 17 significant digits, a sign, a decimal point, an exponent and
a separator.
"""

from __future__ import annotations

import json
import math
from typing import Any

__all__ = ["BYTES_PER_VALUE", "channels", "estimate_bytes", "estimate_rows", "ndjson", "values"]

BYTES_PER_VALUE = 24
"""The longest a sample number is in JSON (``-1.2345678901234567e-05,``)."""


def channels(agents: int) -> int:
    """Numbers in one sample row for ``agents`` agents."""
    return 50 + 6 * agents


def estimate_rows(sample_rate: float, duration_s: float, transitions: int) -> int:
    """At most how many rows a trace of ``duration_s`` at ``sample_rate`` has."""
    return math.ceil(sample_rate * duration_s) + 1 + transitions


def estimate_bytes(sample_rate: float, duration_s: float, agents: int, transitions: int) -> int:
    """At most how many bytes the samples take as JSON (rate x duration x channels)."""
    return estimate_rows(sample_rate, duration_s, transitions) * channels(agents) * \
        BYTES_PER_VALUE


def values(samples: dict[str, Any]) -> int:
    """How many numbers the columns of ``samples`` (``execution.samples``) hold."""
    rows = len(samples["t"])
    return rows * channels(len(samples["u"]))


def ndjson(samples: dict[str, Any]) -> bytes:
    """The rows of ``samples`` (columns, as in ``execution.samples``) as NDJSON: one object
    per line with the same keys, each the row's value (``u``: one list of six per agent)."""
    keys = [k for k in samples if k != "u"]
    u = samples["u"]
    lines = []
    for i in range(len(samples["t"])):
        row = {k: samples[k][i] for k in keys}
        row["u"] = [agent[i] for agent in u]
        lines.append(json.dumps(row, allow_nan=False, separators=(",", ":")))
    lines.append("")
    return "\n".join(lines).encode()
