"""The fairness key and the fair queue (issue 31), in process: the key is the API key or the
transport peer, never X-Forwarded-For unless it comes from a trusted proxy, and the warm-up
has its own; the queue is work-conserving (a lone client takes every slot) and gives a freed
slot to the waiting client holding fewest, round-robin among equals. The live cases are in
``test_fair_share.py``."""

from __future__ import annotations

import asyncio
from pathlib import Path
from typing import Any

import pytest

from app.core.clients import WARM_UP, client_key
from app.services.fairness import FairQueue, PoolBusy

ROOT = Path(__file__).resolve().parents[2]
A, B = "127.0.0.1", "127.0.0.2"


def _scope(peer: str, headers: dict[str, str] | None = None) -> dict[str, Any]:
    return {"client": (peer, 5000),
            "headers": [(k.lower().encode(), v.encode()) for k, v in (headers or {}).items()]}


def test_the_key_is_the_transport_peer_and_x_forwarded_for_is_ignored() -> None:
    spoofed = _scope(A, {"X-Forwarded-For": "10.0.0.1"})
    assert client_key(spoofed, None) == client_key(_scope(A), None) == "addr:127.0.0.1"
    # honoured only from a configured proxy, and then the right-most untrusted hop
    proxied = _scope("10.1.1.1", {"X-Forwarded-For": "6.6.6.6, 192.0.2.7, 10.1.1.2"})
    assert client_key(proxied, None, "10.1.1.0/24") == "addr:192.0.2.7"
    assert client_key(proxied, None, "10.9.0.0/16") == "addr:10.1.1.1"
    # with an API key, the key is the client, whatever the address
    keyed = [_scope(p, {"X-API-Key": "k1"}) for p in (A, B)]
    assert client_key(keyed[0], "k1") == client_key(keyed[1], "k1") != client_key(keyed[0], None)
    assert "k1" not in client_key(keyed[0], "k1")  # never kept in clear
    warm = {**_scope(A), "mitl.warm_up": True}
    assert client_key(warm, None) == WARM_UP != client_key(_scope(A), None)


def test_uvicorn_proxy_headers_are_off_wherever_the_server_starts() -> None:
    from app.server import uvicorn_options

    assert uvicorn_options()["proxy_headers"] is False
    cmd = next(line for line in (ROOT / "Dockerfile").read_text().splitlines()
               if line.startswith("CMD"))
    assert '"--no-proxy-headers"' in cmd


def _queue_run(script: Any) -> Any:
    return asyncio.run(asyncio.wait_for(script(), 10))


def test_a_lone_client_takes_every_slot_and_a_freed_one_goes_to_whoever_holds_fewest() -> None:
    async def script() -> list[str]:
        q = FairQueue(2, wait_s=5, queue=8)
        await q.acquire("a")
        await q.acquire("a")  # work-conserving: the lone client's second call runs at once
        assert q.busy == 2 and q.held("a") == 2
        order: list[str] = []

        async def wait(client: str) -> None:
            await q.acquire(client)
            order.append(client)

        tasks = [asyncio.create_task(wait(c)) for c in ("a", "a", "b", "c")]
        await asyncio.sleep(0.01)
        assert q.waiting == 4
        q.release("a")  # a holds 1 now: b (0) goes first, though a asked first
        await asyncio.sleep(0.01)
        q.release("a")  # a holds 0 (b 1): a and c hold 0; round-robin gives a (asked first)
        await asyncio.sleep(0.01)
        q.release("b")  # c holds 0, a 1: c
        await asyncio.sleep(0.01)
        q.release("a")
        await asyncio.gather(*tasks)
        return order

    assert _queue_run(script) == ["b", "a", "c", "a"]


def test_the_fair_queue_answers_busy_when_the_wait_or_the_queue_runs_out() -> None:
    async def script() -> None:
        q = FairQueue(1, wait_s=0.05, queue=1)
        await q.acquire("a")
        with pytest.raises(PoolBusy):
            await q.acquire("b")  # waited 0.05 s
        assert q.waiting == 0 and q.held("b") == 0
        waiter = asyncio.create_task(q.acquire("b"))
        await asyncio.sleep(0)
        with pytest.raises(PoolBusy):
            await q.acquire("c")  # the queue (1) is full: at once
        q.release("a")
        await waiter
        assert q.held("b") == 1 and q.busy == 1

    _queue_run(script)


