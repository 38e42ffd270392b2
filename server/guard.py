"""Requests from other web origins may not steer the console, on loopback too.

Two attacks need no token, since the browser that makes the request is the user's own:

- DNS rebinding: a page on evil.example makes its name resolve to 127.0.0.1, and its scripts then
  read and drive the console as if it were their own origin. Their requests carry `Host: evil.example`.
  Every request whose Host is not a name of this server is refused (400): an IP address (no DNS in
  between), `localhost`, this machine's host name, the address the server binds to, and the names the
  operator allowed (`explorer serve --allowed-host NAME`).
- Cross-site requests: a page anywhere can submit a form (or send a multipart upload) to
  http://127.0.0.1:8000/api/missions/ID/abort; the browser sends it with the page's `Origin` (and
  `Sec-Fetch-Site: cross-site`). A request that can change something (any method but GET, HEAD and
  OPTIONS) is refused (403) when its Origin is not this server's own (scheme, host and port of the
  request's Host), or is `null`, or, without an Origin, when `Sec-Fetch-Site` says another site. A
  client that is not a browser (curl, scripts) sends neither and is not affected; off loopback it needs
  the token all the same.
"""

from __future__ import annotations

import contextlib
import ipaddress
import json
import socket
from collections.abc import Iterable
from urllib.parse import urlsplit

from starlette.types import ASGIApp, Receive, Scope, Send

SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})


def _split_host(value: str) -> tuple[str, str]:
    """(host name lower-cased, port or "") of a Host header value such as `[::1]:8000`."""
    value = value.strip().lower()
    if value.startswith("["):
        host, _, rest = value[1:].partition("]")
        return host, rest.removeprefix(":")
    host, _, port = value.partition(":")
    return host, port


def _is_ip(host: str) -> bool:
    try:
        ipaddress.ip_address(host)
    except ValueError:
        return False
    return True


def server_names(bind_host: str, extra: Iterable[str] = ()) -> frozenset[str]:
    """The host names a request to this server may carry (besides IP addresses)."""
    names = {"localhost", bind_host.lower(), *(n.lower() for n in extra)}
    with contextlib.suppress(OSError):
        names.update({socket.gethostname().lower(), socket.getfqdn().lower()})
    return frozenset(n for n in names if n)


class RequestGuard:
    """ASGI middleware: the Host check on every HTTP request, the Origin check on the mutating ones."""

    def __init__(self, app: ASGIApp, names: frozenset[str]) -> None:
        self.app = app
        self.names = names

    def host_allowed(self, host_header: str | None) -> bool:
        if host_header is None:  # HTTP/1.0 without Host: no browser sends that
            return True
        host, _ = _split_host(host_header)
        return _is_ip(host) or host in self.names

    @staticmethod
    def origin_allowed(origin: str | None, fetch_site: str | None, host_header: str | None, scheme: str) -> bool:
        if origin is None:
            return fetch_site is None or fetch_site.lower() in ("same-origin", "none")
        if origin.strip().lower() == "null" or host_header is None:
            return False
        parts = urlsplit(origin.strip().lower())
        default = {"http": "80", "https": "443"}
        origin_port = str(parts.port) if parts.port else default.get(parts.scheme, "")
        host, port = _split_host(host_header)
        port = port or default.get(scheme, "")
        return parts.scheme == scheme and (parts.hostname or "") == host and origin_port == port

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers", ())}
        host = headers.get("host")
        if not self.host_allowed(host):
            shown = (host or "")[:60]
            await _refuse(send, 400, f"Host: {shown!r} is not a name of this server (a page of another site "
                                     "may not use it); use its address, localhost, or start it with "
                                     "--allowed-host NAME")
            return
        if scope["method"] not in SAFE_METHODS and not self.origin_allowed(
                headers.get("origin"), headers.get("sec-fetch-site"), host, scope.get("scheme", "http")):
            shown = (headers.get("origin") or headers.get("sec-fetch-site") or "")[:60]
            await _refuse(send, 403, f"Origin: a request from {shown!r} may not change anything here; only "
                                     "pages of this server may")
            return
        await self.app(scope, receive, send)


async def _refuse(send: Send, status: int, detail: str) -> None:
    body = json.dumps({"detail": detail}).encode()
    await send({"type": "http.response.start", "status": status,
                "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode()),
                            (b"connection", b"close")]})
    await send({"type": "http.response.body", "body": body})
