"""The embedded backend's worker processes and their :class:`Supervisor`.

Workers are processes started with the ``spawn`` context (the server runs threads); they
inherit no socket, answer SIGTERM and die with their parent
(:func:`app.core.children.die_with_parent`). A :class:`Supervisor` (a thread in the server,
or the ``worker`` command) starts them, replaces any that dies (its job is requeued while
attempts last, else failed with the reason; one that keeps dying right after it starts is
replaced after a growing delay, not in a loop), kills one whose job is past its time limit
(the job fails with reason ``"timeout"``) or was cancelled and does not stop, requeues jobs
whose worker vanished (lease expired, or its process on this host is gone), and purges jobs
past retention.

When the store fails (disk full, read-only, I/O error) workers and supervisor back off,
exponentially up to 5 s, logging one line when it starts and one when it ends, and keep a
finished job's result until it can be stored (or the job was given to another worker).
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import sqlite3
import threading
import time
from collections.abc import Callable
from multiprocessing.process import BaseProcess
from typing import Any, TypeVar

from app.core.children import die_with_parent
from app.jobs.base import BackendUnavailable
from app.jobs.memory import GRACE_S, RssWatch, memory_reason, rss_bytes
from app.jobs.phases import Phases, shared_report
from app.jobs.sqlite_leases import LeasedStore, worker_id
from app.jobs.store_health import Backoff, is_store_error

log = logging.getLogger("app.jobs")

_T = TypeVar("_T")

QUICK_DEATH_S = 5.0  # a worker that dies sooner than this after its start is crash-looping


class _Patient:
    """Run store operations again, after a backoff, while the store fails."""

    def __init__(self, who: str, alive: Callable[[], bool],
                 store: LeasedStore | None = None) -> None:
        self.who, self.alive, self.store = who, alive, store
        self.backoff = Backoff(first_s=0.1, cap_s=5.0)

    def failed(self, exc: sqlite3.Error) -> None:
        """Note a failure and wait the backoff (raises what is not the store failing)."""
        if not is_store_error(exc):
            raise exc
        if self.store is not None:
            self.store.drop_connection()
        if not self.backoff.failing:
            log.warning("%s: the job store fails (%s); backing off", self.who, exc)
        time.sleep(self.backoff.next())

    def succeeded(self) -> None:
        if self.backoff.failing:
            log.warning("%s: the job store works again", self.who)
        self.backoff.reset()

    def call(self, op: Callable[[], _T]) -> _T:
        """``op()``, retried while the store fails; stops (exit 3) when the parent is gone."""
        while True:
            if not self.alive():
                os._exit(3)
            try:
                value = op()
            except sqlite3.Error as exc:
                self.failed(exc)
                continue
            self.succeeded()
            return value


def worker_main(path: str, options: dict[str, Any], warmed: Any = None,
                problem: Any = None, phase: Any = None) -> None:
    """Entry point of a worker process: claim jobs and run them until the parent goes away.

    ``problem`` (a shared byte array) receives why the simulation cannot run in this worker
    (its compiled core neither loads nor builds), for ``/readyz``; ``phase`` (shared doubles)
    whether and since when it compiles the core (:func:`app.jobs.phases.shared_report`)."""
    from app.jobs.runners import Cancelled, failure_reason, preload, run_job

    parent = int(options.get("parent") or os.getppid())
    die_with_parent(parent)  # SIGTERM ends it, Ctrl-C is the supervisor's, dies with it
    if options.get("preload"):
        why = preload(shared_report(phase))
        if why and problem is not None:
            problem.value = why.encode("utf-8", "replace")[: len(problem) - 1]
    cap_mb = int(options.get("memory_mb") or 0)
    if warmed is not None:
        warmed.set()  # the supervisor's ``ready``: this worker takes jobs warm
    me = worker_id()
    patient = _Patient(f"worker {me}", lambda: os.getppid() == parent)
    store = patient.call(lambda: LeasedStore(path, lease_s=options["lease_s"],
                                             retention_s=options["retention_s"]))
    store.per_client = int(options.get("per_client") or 0)
    patient.store = store
    state: dict[str, Any] = {"job": None, "flag": "ok"}
    lock = threading.Lock()
    beat = max(0.05, min(1.0, options["lease_s"] / 4))

    def heartbeat() -> None:
        while True:
            time.sleep(beat)
            if os.getppid() != parent:
                os._exit(3)  # the supervisor is gone: stop; the job's lease will lapse
            with lock:
                job = state["job"]
            if job is not None:
                try:
                    flag = store.heartbeat(job, me)
                except (sqlite3.Error, MemoryError):  # a job at the memory cap: next beat
                    continue
                with lock:
                    if state["job"] == job:
                        state["flag"] = flag

    threading.Thread(target=heartbeat, daemon=True, name="heartbeat").start()
    idle = 0.01
    while True:
        if os.getppid() != parent:
            return
        try:
            if not store.has_queued():
                time.sleep(idle)
                idle = min(0.05, idle * 2)
                continue
            claimed = store.claim(me)
        except sqlite3.Error as exc:
            patient.failed(exc)
            continue
        except BackendUnavailable:  # a corrupt store: wait for the operator
            time.sleep(patient.backoff.next())
            continue
        patient.succeeded()
        if claimed is None:  # another worker took it, or its client runs its share
            time.sleep(idle)
            idle = min(0.05, idle * 2)
            continue
        idle = 0.01
        job_id, kind, inputs = claimed
        with lock:
            state["job"], state["flag"] = job_id, "ok"
        last = [0.0]

        def progress(fraction: float, job_id: str = job_id, last: list[float] = last) -> None:
            now = time.monotonic()
            if now - last[0] >= 0.1 or fraction >= 1.0:
                last[0] = now
                try:
                    flag = store.heartbeat(job_id, me, fraction)
                except sqlite3.Error:  # progress is best effort; the job goes on
                    flag = "ok"
                with lock:
                    if state["flag"] == "ok":
                        state["flag"] = flag
            with lock:
                flag = state["flag"]
            if flag != "ok":
                raise Cancelled(flag)

        def over_cap(reason: str, job_id: str = job_id) -> None:
            # the watch's last resort (the job did not notice its MemoryError): fail the job
            # before the process ends, so that its death is not taken for a crash and retried
            patient.call(lambda: store.end(job_id, me, "failed", reason))

        settle: Callable[[], Any]
        watch = RssWatch(cap_mb, over_cap)
        try:
            with watch:
                result, artifacts = run_job(kind, inputs, progress)
            if watch.tripped is not None:
                raise MemoryError
        except Cancelled as exc:
            cancelled = bool(exc.args and exc.args[0] == "cancel")

            def settle(job_id: str = job_id, cancelled: bool = cancelled) -> Any:
                return cancelled and store.end(job_id, me, "cancelled", None)
        except MemoryError:
            reason = watch.tripped or memory_reason(cap_mb)

            def settle(job_id: str = job_id, reason: str = reason) -> Any:
                return store.end(job_id, me, "failed", reason)
        except Exception as exc:
            # a runner that caught the watch's MemoryError and failed otherwise: still memory
            reason = watch.tripped or failure_reason(exc)

            def settle(job_id: str = job_id, reason: str = reason) -> Any:
                return store.end(job_id, me, "failed", reason)
        else:
            def settle(job_id: str = job_id, result: Any = result,
                       artifacts: dict[str, bytes] = artifacts) -> Any:
                try:
                    return store.finish(job_id, me, result, artifacts)
                except (TypeError, ValueError) as exc:
                    return store.end(job_id, me, "failed", f"the result is not JSON: {exc}")
        # The outcome is kept until the store takes it (or the job went to another worker).
        patient.call(settle)
        with lock:
            state["job"] = None


class Supervisor:
    """Keeps ``n`` worker processes running against one store, and enforces time limits."""

    def __init__(self, store: LeasedStore, n: int, *, tick_s: float = 0.25,
                 cancel_grace_s: float = 2.0, preload: bool = True,
                 memory_mb: int = 0) -> None:
        self.store, self.n, self.tick_s, self.cancel_grace_s = store, n, tick_s, cancel_grace_s
        self._ctx = multiprocessing.get_context("spawn")
        self._procs: list[BaseProcess | None] = [None] * n
        self._started = [0.0] * n
        self._respawn_at = [0.0] * n
        self._crash = [Backoff(first_s=0.5, cap_s=30.0) for _ in range(n)]
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._options = {"lease_s": store.lease_s, "retention_s": store.retention_s,
                         "preload": preload, "memory_mb": memory_mb,
                         "per_client": store.per_client}
        self.memory_mb = memory_mb
        self._over_since: dict[int, float] = {}  # slot -> when its busy worker passed the cap
        self._lock = threading.Lock()
        self._warmed: list[Any] = [None] * n
        self._phases = Phases(n)  # whether, since when, each worker compiles the core
        self._problems: list[Any] = [None] * n
        self._ready = False

    @property
    def ready(self) -> bool:
        """Whether a worker of every slot has preloaded (always, without ``preload``); once
        true, stays true (a worker replaced later preloads before it claims a job).
        ``/readyz`` answers 503 until then."""
        if not self._ready:
            ready = not self._options["preload"] or all(
                e is not None and e.is_set() for e in self._warmed)
            if ready:
                self._tell()  # the log says a compile ended before /readyz says ready
            self._ready = ready
        return self._ready

    @property
    def warming(self) -> str | None:
        """What a worker that has not preloaded yet is doing, if it is more than importing:
        ``"compiling the simulation core (once per install): 34 s so far"`` (``/readyz``)."""
        return self._phases.warming(self._warmed)

    def _tell(self) -> None:
        """Log a worker's compiling when it starts and when it ends (with the time taken)."""
        self._phases.tell(self._procs)

    @property
    def problem(self) -> str | None:
        """Why the workers cannot run simulations (the compiled core neither loads nor
        builds, as the last worker to start found), or ``None``."""
        for shared in self._problems:
            if shared is not None and shared.value:
                return str(shared.value.decode("utf-8", "replace"))
        return None

    @property
    def pids(self) -> list[int]:
        """The worker processes' ids."""
        return [p.pid for p in self._procs if p is not None and p.pid is not None]

    def _spawn(self, slot: int) -> None:
        options = {**self._options, "parent": os.getpid()}
        warmed = self._warmed[slot] = self._ctx.Event()  # set by the worker once preloaded
        problem = self._problems[slot] = self._ctx.Array("c", 1000)  # its preload's problem
        phase = self._phases.new(self._ctx, slot)
        proc = self._ctx.Process(target=worker_main,
                                 args=(str(self.store.path), options, warmed, problem, phase),
                                 name=f"mitl-job-worker-{slot}", daemon=True)
        proc.start()
        self._procs[slot] = proc
        self._started[slot] = time.monotonic()

    def _mine(self) -> dict[str, int]:
        return {worker_id(p.pid): k for k, p in enumerate(self._procs)
                if p is not None and p.pid is not None}

    def start(self, *, thread: bool = True) -> None:
        """Recover jobs left by a crash, start the workers and (by default) the monitor."""
        try:
            n = self.store.recover()
        except (sqlite3.Error, BackendUnavailable) as exc:  # the monitor recovers them later
            log.warning("could not recover jobs left running: %s", exc)
            n = 0
        if n:
            log.warning("recovered %d job(s) left running", n)
        for slot in range(self.n):
            self._spawn(slot)
        if thread:
            self._thread = threading.Thread(target=self.run, daemon=True, name="job-supervisor")
            self._thread.start()

    def run(self) -> None:
        """The monitor loop (until :meth:`stop`); backs off while the store fails."""
        last_recover = last_purge = 0.0
        patient = _Patient("job supervisor", lambda: True, self.store)
        wait = self.tick_s
        while not self._stop.wait(wait):
            wait = self.tick_s
            try:
                self.tick()
                now = time.monotonic()
                if now - last_recover >= min(self.store.lease_s / 2, 2.0):
                    last_recover = now
                    mine = self._mine()
                    self.store.recover(skip=mine.__contains__)
                if now - last_purge >= 60.0:
                    last_purge = now
                    self.store.purge()
                patient.succeeded()
            except BackendUnavailable as exc:  # a corrupt store: /readyz says so
                if not patient.backoff.failing:
                    log.warning("job supervisor: %s", exc)
                wait = max(self.tick_s, patient.backoff.next())
            except sqlite3.Error as exc:
                if not is_store_error(exc):
                    log.exception("job supervisor tick failed")
                    continue
                self.store.drop_connection()
                if not patient.backoff.failing:
                    log.warning("job supervisor: the job store fails (%s); backing off", exc)
                wait = max(self.tick_s, patient.backoff.next())
            except Exception:  # pragma: no cover - keep supervising whatever happens
                log.exception("job supervisor tick failed")
                wait = max(self.tick_s, patient.backoff.next())

    def _kill(self, slot: int) -> None:
        proc = self._procs[slot]
        if proc is not None:
            proc.kill()
            proc.join(5)

    def _replace(self, slot: int, proc: BaseProcess) -> None:
        """Requeue the dead worker's job, and start another (later, if it keeps dying)."""
        now = time.monotonic()
        if self._respawn_at[slot] == 0.0:
            wid = worker_id(proc.pid)
            self.store.requeue_of(wid, f"worker process {wid} died (exit code {proc.exitcode})")
            quick = now - self._started[slot] < QUICK_DEATH_S
            delay = self._crash[slot].next() if quick else 0.0
            if not quick:
                self._crash[slot].reset()
            elif delay >= 2.0:
                log.warning("worker slot %d keeps dying (exit code %s); next start in %g s",
                            slot, proc.exitcode, delay)
            self._respawn_at[slot] = now + delay
        if now >= self._respawn_at[slot]:
            self._respawn_at[slot] = 0.0
            self._spawn(slot)

    def tick(self) -> None:
        """One round: replace dead workers, kill overrunning or cancelled jobs."""
        with self._lock:
            if self._stop.is_set():
                return
            self._tell()
            for slot, proc in enumerate(self._procs):
                if proc is not None and not proc.is_alive():
                    self._replace(slot, proc)
            mine = self._mine()
            now = time.time()
            rows = self.store.running_of(list(mine))
            busy = {mine[row["worker"]] for row in rows}
            for slot, proc in enumerate(self._procs):  # an idle worker resting over the cap
                if (self.memory_mb and slot not in busy and proc is not None and proc.pid
                        and (rss_bytes(proc.pid) or 0) > self.memory_mb << 20
                        and self._warmed[slot] is not None and self._warmed[slot].is_set()):
                    log.warning("job worker slot %d rests above the memory cap of %d MB: "
                                "replaced", slot, self.memory_mb)
                    self._kill(slot)
                    self._spawn(slot)
            for row in rows:
                slot = mine[row["worker"]]
                proc = self._procs[slot]
                used = None if proc is None or proc.pid is None else rss_bytes(proc.pid)
                # the worker's own watch fails the job first; this is the backstop for a
                # process that cannot (compiled code holding the GIL past the grace)
                over = bool(self.memory_mb and used is not None and used > self.memory_mb << 20)
                since = (self._over_since.setdefault(slot, time.monotonic()) if over
                         else self._over_since.pop(slot, None))
                if over and since is not None and time.monotonic() - since > GRACE_S + 1.0:
                    self._over_since.pop(slot, None)
                    self._kill(slot)
                    self.store.end(row["id"], row["worker"], "failed",
                                   memory_reason(self.memory_mb, used))
                    log.warning("job %s killed: over the memory cap of %d MB", row["id"],
                                self.memory_mb)
                    self._spawn(slot)
                elif now - row["started_at"] > row["time_limit_s"]:
                    self._kill(slot)
                    self.store.end(row["id"], row["worker"], "failed", "timeout")
                    log.warning("job %s killed: over its time limit of %g s", row["id"],
                                row["time_limit_s"])
                    self._spawn(slot)
                elif (row["cancel_requested_at"] is not None
                      and now - row["cancel_requested_at"] > self.cancel_grace_s):
                    self._kill(slot)
                    self.store.end(row["id"], row["worker"], "cancelled", None)
                    self._spawn(slot)

    def stop(self) -> None:
        """Stop the workers; their running jobs go back to the queue (attempt refunded)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(5)
        with self._lock:
            for proc in self._procs:
                if proc is not None:
                    proc.terminate()
            for proc in self._procs:
                if proc is not None:
                    proc.join(3)
                    if proc.is_alive():
                        proc.kill()
                        proc.join(3)
                    try:
                        self.store.requeue_of(worker_id(proc.pid), "the worker was stopped",
                                              refund=True)
                    except sqlite3.Error as exc:  # its lease lapses: the next start requeues
                        log.warning("could not requeue the job of a stopped worker: %s", exc)
            self._procs = [None] * self.n
