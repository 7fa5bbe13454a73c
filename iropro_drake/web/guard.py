"""What every request passes before a route: the Host and Origin allow-list, one limit on
the body, and the headers that keep the pages out of other sites' frames.

The trust model: the server answers only requests addressed to it by one of its own names
(``127.0.0.1``, ``localhost``, ``[::1]`` with its port, plus the names given with
``--allow-remote``), so a page whose name resolves to 127.0.0.1 (DNS rebinding) gets
nothing; and a request a browser sends from a page of any other origin (``null``
included) is refused. A client that sends no Origin (curl, scripts) is served.
"""

from __future__ import annotations

from dataclasses import dataclass

from starlette.datastructures import Headers
from starlette.responses import JSONResponse
from starlette.types import ASGIApp, Message, Receive, Scope, Send

LOOPBACK_NAMES = ("127.0.0.1", "localhost", "[::1]")
MAX_BODY_BYTES = 8 * 1024 * 1024
SECURITY_HEADERS = [
    (b"x-frame-options", b"DENY"),
    (b"content-security-policy", b"frame-ancestors 'none'"),
    (b"x-content-type-options", b"nosniff"),
]


@dataclass(frozen=True)
class WebSettings:
    """The web app's settings: ``remote_names`` are the host names or addresses, other
    than loopback, that browsers may use to reach the server (``--allow-remote``)."""

    remote_names: tuple[str, ...] = ()
    max_body_bytes: int = MAX_BODY_BYTES

    def hosts(self, port: int) -> frozenset[str]:
        """The ``Host`` values accepted when listening on ``port``."""
        names = [*LOOPBACK_NAMES, *(host_name(n) for n in self.remote_names)]
        bare = names if port == 80 else []  # a browser leaves out the default port
        return frozenset([f"{n}:{port}" for n in names] + bare)


def host_name(name: str) -> str:
    name = name.strip().lower()
    return f"[{name}]" if ":" in name and not name.startswith("[") else name


def refuse(status: int, field: str, detail: str) -> JSONResponse:
    return JSONResponse(status_code=status, content={"detail": detail, "field": field})


class Guard:
    """Pure ASGI middleware (an SSE stream passes through untouched)."""

    def __init__(self, app: ASGIApp, settings: WebSettings):
        self.app = app
        self.settings = settings

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return

        async def send_secure(message: Message) -> None:
            if message["type"] == "http.response.start":
                message["headers"] = [*message.get("headers", []), *SECURITY_HEADERS]
            await send(message)

        refusal = self.refusal(scope, Headers(scope=scope))
        body = None
        if refusal is None and _has_body(scope):
            body = await _read_bounded(receive, self.settings.max_body_bytes)
            if body is None:
                refusal = self.too_large()
        if refusal is not None:
            await refusal(scope, receive, send_secure)
            return
        await self.app(scope, _replay(body, receive) if body is not None else receive, send_secure)

    def refusal(self, scope: Scope, headers: Headers) -> JSONResponse | None:
        port = (scope.get("server") or ("", 80))[1]
        allowed = self.settings.hosts(port)
        host = headers.get("host", "").lower()
        if host not in allowed:
            return refuse(400, "host", f"host: {host or 'none'} is not this server's name")
        origin = headers.get("origin")
        if origin is not None and origin.lower() not in {f"http://{h}" for h in allowed}:
            return refuse(403, "origin", f"origin: requests from {origin} are not allowed")
        length = headers.get("content-length", "0")
        if not length.isdigit():
            return refuse(400, "content-length", "content-length: not a number")
        if int(length) > self.settings.max_body_bytes:
            return self.too_large()
        return None

    def too_large(self) -> JSONResponse:
        limit = self.settings.max_body_bytes // (1024 * 1024)
        return refuse(413, "body", f"body: larger than {limit} MB")


def _has_body(scope: Scope) -> bool:
    return any(k in (b"content-length", b"transfer-encoding") for k, _ in scope["headers"])


async def _read_bounded(receive: Receive, limit: int) -> bytes | None:
    """The whole body, or None as soon as it is longer than ``limit`` (chunked bodies
    declare no length: they are counted as they come)."""
    chunks, size = [], 0
    while True:
        message = await receive()
        if message["type"] != "http.request":
            return b""  # the client left; the app sees an empty body and then the disconnect
        chunk = message.get("body", b"")
        size += len(chunk)
        if size > limit:
            return None
        chunks.append(chunk)
        if not message.get("more_body", False):
            return b"".join(chunks)


def _replay(body: bytes, receive: Receive) -> Receive:
    sent = False

    async def replay() -> Message:
        nonlocal sent
        if sent:
            return await receive()
        sent = True
        return {"type": "http.request", "body": body, "more_body": False}

    return replay
