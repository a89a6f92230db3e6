"""Start and stop a local Oxigraph SPARQL server (PyPI ``oxigraph``), for tests and benchmarks."""

from __future__ import annotations

import contextlib
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path
from typing import Iterator

from wba_rules.errors import KnowledgeBaseError

__all__ = ["oxigraph_executable", "serve", "free_port"]

_START_TIMEOUT_S = 20.0


def oxigraph_executable() -> str:
    """The ``oxigraph`` binary: beside this Python (the package's entry point), or on PATH."""
    candidate = Path(sys.executable).with_name("oxigraph")
    found = str(candidate) if candidate.exists() else shutil.which("oxigraph")
    if not found:
        raise KnowledgeBaseError("the oxigraph server is not installed: pip install 'oxigraph>=0.4,<0.6'",
                                 source="oxigraph")
    return found


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def serve(location: str | Path, port: int | None = None) -> Iterator[str]:
    """Run ``oxigraph serve`` on loopback with its data in ``location``; yields the base URL."""
    port = port or free_port()
    process = subprocess.Popen([oxigraph_executable(), "serve", "--location", str(location),
                                "--bind", f"127.0.0.1:{port}"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + _START_TIMEOUT_S
    try:
        while True:
            try:
                urllib.request.urlopen(f"{url}/query?query=ASK%7B%7D", timeout=1).read()
                break
            except OSError:
                if process.poll() is not None or time.monotonic() > deadline:
                    raise KnowledgeBaseError(f"oxigraph did not start: {process.stderr.read().decode()[:300]}",
                                             source=url) from None
                time.sleep(0.1)
        yield url
    finally:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
