"""Who a request is from, for the fair shares (planning slots, downloads, event streams, job
workers): a key that a client cannot forge.

* With an API key configured (``api_key``), the key the request carries (hashed, never kept
  in clear): every holder of the key is one client.
* Else the transport peer address (the TCP connection's source), never a header:
  ``X-Forwarded-For`` counts only when the peer is one of ``trusted_proxies``; then the
  client is the right-most address of that header that is not itself a trusted proxy.
* The server's own warm-up request (:mod:`app.core.warm_up`) is :data:`WARM_UP`, a client of
  its own, never counted against anyone.

uvicorn's own ``X-Forwarded-For`` handling (``proxy_headers``, which trusts loopback by
default and rewrites the peer address) is off wherever the server is started
(:func:`app.server.uvicorn_options`, the Dockerfile); this module reads the peer as uvicorn
got it from the socket.
"""

from __future__ import annotations

import hashlib
import ipaddress
from collections.abc import Mapping
from functools import lru_cache
from typing import Any

__all__ = ["WARM_UP", "client_key", "trusted_networks"]

WARM_UP = "warm-up"
"""The key of the server's warm-up request."""

Network = ipaddress.IPv4Network | ipaddress.IPv6Network


@lru_cache(maxsize=8)
def trusted_networks(spec: str) -> tuple[Network, ...]:
    """The networks of a ``trusted_proxies`` setting (``"10.0.0.1, 192.168.0.0/16"``)."""
    out = []
    for part in spec.split(","):
        part = part.strip()
        if part:
            out.append(ipaddress.ip_network(part, strict=False))
    return tuple(out)


def _trusted(host: str, networks: tuple[Network, ...]) -> bool:
    try:
        address = ipaddress.ip_address(host.strip())
    except ValueError:
        return False
    return any(address in net for net in networks)


def _header(scope: Mapping[str, Any], name: bytes) -> list[str]:
    return [v.decode("latin-1") for k, v in scope.get("headers") or () if k.lower() == name]


def _given_key(scope: Mapping[str, Any]) -> str | None:
    for value in _header(scope, b"x-api-key"):
        return value
    for value in _header(scope, b"authorization"):
        scheme, _, token = value.partition(" ")
        if scheme.lower() == "bearer":
            return token.strip()
    return None


def client_key(scope: Mapping[str, Any], api_key: str | None, trusted_proxies: str = "") -> str:
    """The fairness key of the request with ASGI ``scope`` (see the module's docstring)."""
    if scope.get("mitl.warm_up"):
        return WARM_UP
    if api_key:
        given = _given_key(scope) or ""
        return "key:" + hashlib.sha256(given.encode()).hexdigest()[:16]
    client = scope.get("client")
    peer = str(client[0]) if client else ""
    networks = trusted_networks(trusted_proxies) if trusted_proxies else ()
    if networks and _trusted(peer, networks):
        hops = [h.strip() for v in _header(scope, b"x-forwarded-for") for h in v.split(",")]
        for hop in reversed([h for h in hops if h]):
            if not _trusted(hop, networks):
                return "addr:" + hop
    return "addr:" + peer
