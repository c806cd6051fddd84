"""The service's settings: one pydantic-settings class, read from the environment.

Every setting can be given as an environment variable prefixed ``MITL_``
(``MITL_PORT=9000``, ``MITL_API_KEY=secret``) or in a ``.env`` file.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Literal

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from app.jobs.memory import MIN_JOB_MEMORY_MB


class Settings(BaseSettings):
    """Host, port, limits, budgets, data directory, queue backend and API key."""

    model_config = SettingsConfigDict(env_prefix="MITL_", env_file=".env", extra="ignore")

    host: str = Field("127.0.0.1", description="Interface the server listens on.")
    port: int = Field(8000, ge=1, le=65535, description="TCP port of the server.")
    api_key: str | None = Field(
        None, description="When set, every /v1 route needs it (Bearer or X-API-Key)."
    )

    max_body_bytes: int = Field(1_000_000, ge=1, description="Largest request body (bytes).")
    max_formula_length: int = Field(10_000, ge=1, description="Longest formula (characters).")
    max_formula_depth: int = Field(200, ge=1, description="Deepest formula nesting.")
    max_grid_cells: int = Field(100_000, ge=1, description="Largest workspace grid (cells).")
    max_number_digits: int = Field(
        50, ge=1, le=1000, description="Most digits of one number, in a body (the mantissa, "
        "or each of p and q in 'p/q') or in a formula; checked on the text, before conversion."
    )
    max_number_exponent: int = Field(
        50, ge=0, le=1000, description="Largest exponent of a number in a body, in magnitude "
        "('1e-50' at the default); checked on the text, before conversion."
    )
    max_label_cells: int = Field(
        1_000_000, ge=1, description="Budget: cells labelled by a workspace's label_boxes, "
        "summed over the boxes (a box over the whole grid counts every cell)."
    )
    max_lattice_ticks: int = Field(
        10_000, ge=1, description="Budget: the task's largest interval bound and the shortest "
        "transition, each in time steps (the greatest common divisor of the durations); a "
        "finer lattice is refused before planning."
    )
    max_preview_picture_cells: int = Field(
        1_000, ge=0, description="Largest grid previewed with a picture (cells); larger grids "
        "are previewed with picture 'none'."
    )
    max_simulation_seconds: float = Field(
        3_600.0, gt=0, description="Longest simulated time of one simulation (s)."
    )

    max_result_bytes: int = Field(
        256 << 20, ge=1, description="Budget: estimated size of a simulation's samples "
        "(sample_rate x duration x channels, as JSON), checked at submission (422 "
        "result-too-large)."
    )
    max_inline_sample_values: int = Field(
        500_000, ge=0, description="Samples with more numbers than this are left out of the "
        "result (it stays small) and served only by GET /v1/jobs/{id}/samples (NDJSON)."
    )

    max_tba_locations: int = Field(20_000, ge=1, description="Budget: explicit TBA locations.")
    max_tba_clocks: int = Field(32, ge=1, description="Budget: clocks of one TBA.")
    max_tba_edges: int = Field(100_000, ge=1, description="Budget: explicit TBA edges.")
    automaton_time_budget_s: float = Field(
        30.0, gt=0, description="Budget: seconds per automaton export (in the planning pool; "
        "the export is stopped beyond it, and when its client leaves)."
    )
    plan_max_states: int = Field(2_000_000, ge=1, description="Budget: product states per plan.")
    plan_time_budget_s: float = Field(60.0, gt=0, description="Budget: seconds per plan.")
    planning_workers: int = Field(
        2, ge=1, description="Processes that compute plans, automata, verdicts and parses. A "
        "lone client may use every one; while clients wait, a freed one goes to the waiting "
        "client that computes fewest (round-robin among equals).")
    planning_wait_s: float = Field(
        5.0, ge=0, description="How long a plan request waits for a busy slot before 503."
    )
    verify_time_budget_s: float = Field(
        10.0, gt=0, description="Budget: seconds per POST /v1/verify (in the planning pool; "
        "stopped beyond it, 422 budget-exceeded).")
    verify_max_work: int = Field(
        200_000, ge=1, description="Budget: the word's positions (prefix and loop) times "
        "the formula's size, for POST /v1/verify; a larger check is refused (422 "
        "budget-exceeded) before it runs.")
    parse_time_budget_s: float = Field(
        5.0, gt=0, description="Budget: seconds per POST /v1/formulas/parse (in the planning "
        "pool; stopped beyond it, 422 budget-exceeded).")
    max_parse_answer_bytes: int = Field(
        2_000_000, ge=1, description="Budget: the size of a parse answer (its syntax trees and "
        "spellings, as JSON); a larger one answers 422 budget-exceeded.")
    planning_warm_up: bool = Field(
        True, description="The planning workers start with the server and each plans a tiny "
        "task first (imports, parser, planner), so that the first request is as fast as the "
        "next; /readyz answers 503 until they have. False: a worker starts at its first call."
    )
    planning_queue: int = Field(
        32, ge=0, description="Plan requests that may wait for a slot at once (then 503)."
    )

    trusted_proxies: str = Field(
        "", description="Comma-separated addresses or networks (CIDR) of reverse proxies "
        "whose X-Forwarded-For names the client; from any other peer the header is ignored. "
        "Empty (the default): it is always ignored, and a client is its API key, or else "
        "its transport peer address.")
    max_downloads: int = Field(
        8, ge=1, description="Result and artifact downloads (GET /v1/jobs/{id}/result, "
        "/samples, plots, pictures) streaming at once; beyond, 503 busy with Retry-After.")
    max_downloads_per_client: int = Field(
        2, ge=1, description="Downloads streaming at once per client; beyond, 429 "
        "too-many-downloads with Retry-After.")
    download_chunk_bytes: int = Field(
        256 * 1024, ge=4096, le=16 << 20, description="A download is read from the store "
        "and sent in pieces of this many bytes; memory per download is about one piece.")

    data_dir: Path = Field(Path("data"), description="Where jobs and results are stored.")
    queue_backend: Literal["embedded", "rq"] = Field(
        "embedded", description="Job backend: embedded SQLite queue, or RQ on Redis."
    )
    redis_url: str = Field("redis://127.0.0.1:6379/0", description="Redis for the RQ backend.")
    queue_bound: int = Field(1_000, ge=1, description="Most jobs waiting at once (then 429).")
    job_workers: int = Field(2, ge=0, description="Worker processes the server itself starts.")
    job_time_limit_s: float = Field(1_800.0, gt=0, description="A job running longer is killed.")
    job_memory_mb: int = Field(
        2048, ge=0, description="Resident memory (RSS, MB) a job's process may reach while "
        f"it runs the job (the worker, or RQ's work horse); a job past it fails with reason "
        f"'memory: ...' and is not retried. 0: no cap; else at least {MIN_JOB_MEMORY_MB} (what a "
        "worker needs at rest, measured)."
    )

    @field_validator("job_memory_mb")
    @classmethod
    def _memory_floor(cls, v: int) -> int:
        if 0 < v < MIN_JOB_MEMORY_MB:
            raise ValueError(
                f"{v} MB is below what a job worker needs at rest (about 225 MB resident with "
                f"the simulation stack loaded): no job could run; use 0 (no cap) or at least "
                f"{MIN_JOB_MEMORY_MB}")
        return v
    job_per_client: int = Field(
        0, ge=0, description="Jobs one client may run at once, on the workers of one store "
        "(embedded backend); its further jobs wait while they are queued, and other clients' "
        "jobs start first. 0: one less than job_workers, at least 1.")
    job_max_attempts: int = Field(3, ge=1, description="Attempts before a job is failed.")
    retention_s: float = Field(7 * 24 * 3600.0, gt=0, description="How long results are kept.")
    job_lease_s: float = Field(
        10.0, gt=0, description="A running job whose worker sent no heartbeat for this long "
        "is requeued (embedded backend)."
    )
    job_preload: bool = Field(
        True, description="Workers import the simulation stack when they start, so that no "
        "job pays for it."
    )
    rq_queue: str = Field("mitl-jobs", description="Name of the RQ queue (RQ backend).")
    store_min_free_bytes: int = Field(
        1 << 20, ge=0, description="Submissions answer 503 (and /readyz too) while the data "
        "directory's disk has less free space than this (bytes; embedded backend)."
    )
    header_timeout_s: float = Field(
        10.0, gt=0, description="A connection must send its request line and headers within "
        "this many seconds (of opening, or of its first byte after a keep-alive pause).")
    body_timeout_s: float = Field(
        30.0, gt=0, description="A request body must arrive whole within this many seconds "
        "(then 408, and the connection is closed).")
    keep_alive_s: float = Field(5.0, gt=0, description="Idle keep-alive connections are "
                                "closed after this many seconds.")
    max_connections: int = Field(
        1_000, ge=1, description="Open connections at once; a new one beyond is answered 503 "
        "and closed.")
    max_connections_per_client: int = Field(
        100, ge=1, description="Open connections per client address; beyond (or beyond "
        "max_connections), a connection is only answered for /healthz and /readyz (the "
        "reserved lane, at most max_connections more).")
    max_event_streams: int = Field(
        100, ge=1, description="Open job event streams (SSE) per server. A lone client may "
        "hold them all; when they are all open, a client with fewer than its fair share "
        "(the cap over the clients holding streams) takes the slot of the newest stream of "
        "the client holding most (that stream ends with an 'evicted' event); else 429.")
    event_poll_s: float = Field(
        0.25, gt=0, description="How often the server looks for changes of the jobs that "
        "event streams follow (one query for all of them).")
    enable_test_jobs: bool = Field(
        False, description="Accept the 'test' job kind (sleep with progress, or fail) over "
        "POST /v1/test-jobs: for the test suite and bench/jobs.py only."
    )


@lru_cache
def get_settings() -> Settings:
    """The settings of this process (read once)."""
    return Settings()
