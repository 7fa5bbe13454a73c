"""Loopback-only runs for tests and benches: a command inside a network namespace that
has nothing but ``lo`` (``unshare --net`` as root), so a local Ray registers 127.0.0.1
and nothing it starts can reach another address."""

from __future__ import annotations

from collections.abc import Sequence

LOOPBACK = "127.0.0.1"


def loopback_command(argv: Sequence[str]) -> list[str]:
    """``argv`` run in a fresh network namespace with only loopback up."""
    return ["unshare", "--net", "sh", "-c", 'ip link set lo up && exec "$@"', "sh", *argv]


def only_loopback(nodes: Sequence[str]) -> bool:
    return bool(nodes) and all(n == LOOPBACK for n in nodes)
