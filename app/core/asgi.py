"""Small ASGI pieces of the service: HEAD answered as GET, safe content headers, and text
that is not Unicode.

>>> lone_surrogate(rb'{"formula": "\\ud800"}')
13
>>> lone_surrogate(rb'{"formula": "\\ud83d\\ude00 \\\\ud800"}') is None
True
>>> not_utf8(b'{"formula": "' + bytes([0xED, 0xA0, 0x80]) + b'"}'), not_utf8(b'{"f": 1}')
(13, None)
"""

from __future__ import annotations

import asyncio
import re
from typing import Any

from starlette.types import ASGIApp, Message, Receive, Scope, Send

__all__ = ["ARTIFACT_CSP", "HeadAsGet", "SafeContent", "lone_surrogate", "not_utf8"]

# Every backslash escape of a JSON string, left to right (so "\\\\ud800" is an escaped
# backslash followed by plain text, not an escape).
_ESCAPE = re.compile(rb"\\(?:u([0-9a-fA-F]{4})|.)", re.DOTALL)


def lone_surrogate(body: bytes) -> int | None:
    """The offset of the first ``\\uD800``-``\\uDFFF`` escape of ``body`` that is not half of
    a surrogate pair, or ``None``. Such a string is not Unicode text: it cannot be encoded
    in UTF-8, so no answer (nor any store) could hold it. Linear, in the regex engine."""
    if b"\\u" not in body and b"\\U" not in body:
        return None
    pending: int | None = None  # offset of a high surrogate waiting for its low half
    end_of_pending = -1
    for m in _ESCAPE.finditer(body):
        hexa = m.group(1)
        unit = int(hexa, 16) if hexa is not None else None
        if pending is not None:
            if m.start() == end_of_pending and unit is not None and 0xDC00 <= unit <= 0xDFFF:
                pending = None
                continue
            return pending
        if unit is None or not 0xD800 <= unit <= 0xDFFF:
            continue
        if unit >= 0xDC00:
            return m.start()
        pending, end_of_pending = m.start(), m.end()
    return pending


def not_utf8(body: bytes) -> int | None:
    """The offset of the first byte of ``body`` that is not (part of) strict UTF-8, or
    ``None``. A lone surrogate sent as raw bytes (``ED A0 80``) is such a byte: Python's JSON
    decoder would let it through (``surrogatepass``) into a string no answer can encode."""
    try:
        body.decode("utf-8")
    except UnicodeDecodeError as exc:
        return exc.start
    return None


ARTIFACT_CSP = "default-src 'none'; img-src data:; style-src 'unsafe-inline'; sandbox"
"""The Content-Security-Policy of what the API serves (JSON, SVG plots, pictures): nothing
runs, nothing is fetched; an SVG keeps its inline styles and embedded images."""


class SafeContent:
    """Every answer of the API (``/v1``) says ``X-Content-Type-Options: nosniff`` and, unless it
    has its own, carries :data:`ARTIFACT_CSP`: an SVG plot or a JSON result opened in a
    browser cannot run script (an SVG is a document that could), and no answer is sniffed
    into another type. The page (``/``) sets its own policy."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or not str(scope.get("path", "")).startswith("/v1/"):
            await self.app(scope, receive, send)
            return

        async def safe_send(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = list(message.get("headers") or [])
                names = {k.lower() for k, _ in headers}
                if b"x-content-type-options" not in names:
                    headers.append((b"x-content-type-options", b"nosniff"))
                if b"content-security-policy" not in names:
                    headers.append((b"content-security-policy", ARTIFACT_CSP.encode()))
                message = {**message, "headers": headers}
            await send(message)

        await self.app(scope, receive, safe_send)


class HeadAsGet:
    """Answer ``HEAD`` on every ``GET`` route as ``GET`` does, without the body.

    The route runs as a GET; the status and headers (``Content-Length`` included) are sent,
    the body is not, and a streaming answer (an event stream) is told the client left as
    soon as its headers are out (its next chunk fails as a send to a closed connection).
    """

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope["method"] != "HEAD":
            await self.app(scope, receive, send)
            return
        done = asyncio.Event()

        async def head_receive() -> Message:
            if done.is_set():
                return {"type": "http.disconnect"}
            waiter = asyncio.ensure_future(receive())
            stop = asyncio.ensure_future(done.wait())
            finished, _ = await asyncio.wait({waiter, stop},
                                             return_when=asyncio.FIRST_COMPLETED)
            if waiter in finished:
                stop.cancel()
                message: Message = waiter.result()
                return message
            waiter.cancel()
            return {"type": "http.disconnect"}

        async def head_send(message: Message) -> None:
            if done.is_set():
                if message["type"] == "http.response.body" and message.get("more_body"):
                    raise OSError("HEAD: the body is not sent")  # ends a stream
                return
            if message["type"] == "http.response.start":
                await send(message)
                await send({"type": "http.response.body", "body": b"", "more_body": False})
                done.set()
            elif message["type"] != "http.response.body":
                await send(message)

        get_scope: dict[str, Any] = {**scope, "method": "GET", "mitl.method": "HEAD"}
        await self.app(get_scope, head_receive, head_send)
