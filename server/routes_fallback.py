"""What /api answers when no route takes a request: 404 for a path nothing serves, 405 with an `Allow`
header listing the methods the path does take, and OPTIONS with that `Allow` header (204).

Why a route of its own: the console's static files are mounted at "/", and a mount matches every path,
so without it a request with a method the API does not take on a path it serves fell through to the
static files, which answered `405, Allow: GET, HEAD` for OPTIONS /api/scenes although POST exists.
This route sits after the API routes and before the mount, and takes every method. The methods it
allows are read from the OpenAPI schema, so `Allow` and the schema cannot disagree.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

from starlette.requests import Request
from starlette.responses import JSONResponse, Response
from starlette.routing import Route
from starlette.types import Receive, Scope, Send

API_PREFIX = "/api"
HTTP_METHODS = {"get", "put", "post", "delete", "options", "head", "patch", "trace"}


def path_methods(schema: dict[str, Any]) -> list[tuple[re.Pattern[str], set[str]]]:
    """(regex of a concrete path, its methods) for every path of an OpenAPI `schema`; a path parameter
    with an `enum` matches only those values, any other one segment."""
    out = []
    for template, item in schema.get("paths", {}).items():
        methods = {m.upper() for m in item if m in HTTP_METHODS}
        params: dict[str, Any] = {}
        for operation in (item[m] for m in item if m in HTTP_METHODS):
            for param in operation.get("parameters", []):
                if param.get("in") == "path":
                    params[param["name"]] = param.get("schema", {})
        pattern = ""
        for literal, name in re.findall(r"([^{]*)(?:\{([^}]+)\})?", template):
            pattern += re.escape(literal)
            if name:
                enum = params.get(name, {}).get("enum")
                pattern += "(?:" + "|".join(re.escape(str(v)) for v in enum) + ")" if enum else "[^/]+"
        out.append((re.compile(pattern + "$"), methods))
    return out


class _Fallback:
    """An ASGI app, not a function, so that its route takes every method (a function's takes GET)."""

    def __init__(self, openapi: Callable[[], dict[str, Any]], hints: list[Callable[[str], str | None]]) -> None:
        self.openapi = openapi
        self.hints = hints
        self._paths: list[tuple[re.Pattern[str], set[str]]] | None = None

    def allowed(self, path: str) -> set[str]:
        if self._paths is None:
            self._paths = path_methods(self.openapi())
        methods: set[str] = set()
        for regex, verbs in self._paths:
            if regex.match(path):
                methods |= verbs
        return methods

    def answer(self, request: Request) -> Response:
        path = request.url.path
        methods = self.allowed(path)
        if not methods:
            detail = next((text for hint in self.hints if (text := hint(path))), None) or "Not Found"
            return JSONResponse({"detail": detail}, status_code=404)
        allow = ", ".join(sorted(methods | {"OPTIONS"}))
        if request.method == "OPTIONS":
            return Response(status_code=204, headers={"Allow": allow})
        return JSONResponse({"detail": f"method {request.method} is not allowed on {path}; allowed: {allow}"},
                            status_code=405, headers={"Allow": allow})

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        await self.answer(Request(scope, receive))(scope, receive, send)


def fallback_route(openapi: Callable[[], dict[str, Any]], hints: list[Callable[[str], str | None]]) -> Route:
    """The catch-all route for /api/...: `openapi()` gives the app's schema (read once, at the first
    request); `hints(path)` may give a better 404 detail than "Not Found" (an unknown download name
    says which names there are)."""
    return Route(API_PREFIX + "/{rest:path}", _Fallback(openapi, hints), include_in_schema=False)
