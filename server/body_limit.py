"""Request bodies are cut off at their size limit while they stream in.

Why a middleware: a chunked upload declares no Content-Length, and the multipart parser spools what it
receives to disk before any route can count it (2 GB were written before the old 413). Here every
`http.request` message is counted as it arrives: a body over its limit stops being read and the
request gets a 413 naming the limit, whether or not it declared its size; a declared size over the
limit is refused before a byte is read. The limit is `upload_bytes` (the scene upload's
`max_upload_bytes` plus room for the multipart framing) for the scene upload, `json_bytes` for every
other request (mission requests and layer switches are a few hundred bytes).
"""

from __future__ import annotations

import json
from typing import Any

from starlette.exceptions import HTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

MULTIPART_OVERHEAD_BYTES = 64 * 1024  # boundaries and part headers of up to 32 files
JSON_BODY_BYTES = 64 * 1024
UPLOAD_PATH = "/api/scenes"


class BodyTooLarge(HTTPException):
    """Raised from inside `receive` (so the route's body parsing stops at once) and answered as 413."""

    def __init__(self, limit: int, field: str) -> None:
        super().__init__(413, f"{field}: the request body is more than the limit of {limit} bytes")


class BodyLimit:
    """ASGI middleware. `upload_bytes`: the limit of POST /api/scenes; `json_bytes`: of everything else."""

    def __init__(self, app: ASGIApp, upload_bytes: int, json_bytes: int = JSON_BODY_BYTES) -> None:
        self.app = app
        self.upload_bytes = upload_bytes
        self.json_bytes = json_bytes

    def _limit(self, scope: Scope) -> tuple[int, str]:
        if scope["method"] == "POST" and scope["path"].rstrip("/") == UPLOAD_PATH:
            return self.upload_bytes + MULTIPART_OVERHEAD_BYTES, "files"
        return self.json_bytes, "body"

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        limit, field = self._limit(scope)
        declared = _header(scope, b"content-length")
        if declared is not None:
            if not (declared.isascii() and declared.isdigit()):
                await _answer(send, 400, f"Content-Length: expected a number of bytes, got {declared[:40]!r}")
                return
            if int(declared) > limit:
                await _answer(send, 413, f"{field}: the request body is {declared} bytes, more than the limit "
                                         f"of {limit} bytes")
                return
        received = 0
        started = False

        async def limited_receive() -> Message:
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > limit:
                    raise BodyTooLarge(limit, field)
            return message

        async def watched_send(message: Message) -> None:
            nonlocal started
            if message["type"] == "http.response.start":
                started = True
            await send(message)

        try:
            await self.app(scope, limited_receive, watched_send)
        except BodyTooLarge as exc:
            if started:
                raise
            await _answer(send, 413, str(exc.detail))


def _header(scope: Scope, name: bytes) -> str | None:
    for key, value in scope.get("headers", ()):
        if key.lower() == name:
            return value.decode("latin-1")
    return None


async def _answer(send: Send, status: int, detail: str, headers: dict[str, str] | None = None) -> None:
    """A JSON `{"detail": ...}` answer straight from the middleware (the connection is closed after it,
    so an unread body does not matter)."""
    body = json.dumps({"detail": detail}).encode()
    raw: list[Any] = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode()),
                      (b"connection", b"close")]
    raw += [(k.lower().encode(), v.encode()) for k, v in (headers or {}).items()]
    await send({"type": "http.response.start", "status": status, "headers": raw})
    await send({"type": "http.response.body", "body": body})
