"""``dynmanip serve``: the service on uvicorn.

The token is read once here and handed to the workers; the server says on standard error where it
listens, and logs one line per request there in uvicorn's format (``--no-access-log`` to stop).
"""

from __future__ import annotations

import pathlib

from ..exceptions import DynmanipError

__all__ = ["cmd_serve"]


def _token(path_text: str) -> str:
    """The bearer token in ``--token-file``, read once here.

    The workers get it from this process, so a later change to the file cannot turn authentication
    off; a file that others may read is refused, as ssh refuses a private key.
    """
    path = pathlib.Path(path_text)
    if not path.is_file():
        raise DynmanipError(f"--token-file: {path_text!r} is not a file holding a token")
    if path.stat().st_mode & 0o077:
        raise DynmanipError(
            f"--token-file: {path_text!r} can be read by others (mode "
            f"{path.stat().st_mode & 0o777:o}): chmod 600 it"
        )
    token = path.read_text().strip()
    if not token or any(c.isspace() for c in token):
        raise DynmanipError(f"--token-file: {path_text!r} holds no token (one word, no spaces)")
    return token


def _log_config() -> dict:
    """Uvicorn's logging, with its access lines on standard error too (stdout stays silent)."""
    import copy

    from uvicorn.config import LOGGING_CONFIG

    config = copy.deepcopy(LOGGING_CONFIG)
    config["handlers"]["access"]["stream"] = "ext://sys.stderr"
    return config


def cmd_serve(args) -> int:
    """Run the service (uvicorn, ``--workers`` processes); a non-loopback bind needs a token.

    It says on standard error where it listens.
    """
    import os
    import shutil
    import sys
    import tempfile

    from ..validate import integer
    from .robots import is_loopback

    workers = integer(args.workers, "--workers", low=1, high=64)
    port = integer(args.port, "--port", low=1, high=65535)
    os.environ.pop("DYNMANIP_TOKEN_FILE", None)
    if args.token_file is not None:
        os.environ["DYNMANIP_TOKEN"] = _token(args.token_file)
    elif not is_loopback(args.host):
        raise DynmanipError(
            f"--host {args.host}: binding beyond loopback needs --token-file (a bearer token)"
        )
    else:
        os.environ.pop("DYNMANIP_TOKEN", None)
    import uvicorn

    metrics = tempfile.mkdtemp(prefix="dynmanip-metrics-")  # every worker's counters, summed
    os.environ["PROMETHEUS_MULTIPROC_DIR"] = metrics
    host = f"[{args.host}]" if ":" in args.host else args.host
    url = f"http://{host}:{port}"
    auth = "a bearer token required" if args.token_file is not None else "no token (loopback)"
    print(f"dynmanip serve: listening on {url} ({workers} worker{'s' if workers > 1 else ''}, "
          f"{auth}); API docs at {url}/docs; access log {'on' if args.access_log else 'off'}",
          file=sys.stderr, flush=True)  # fmt: skip
    try:
        uvicorn.run(
            "optimizer.app.service.app:app_from_environment",
            factory=True,
            host=args.host,
            port=port,
            workers=workers,
            log_level=args.log_level,
            access_log=args.access_log,
            log_config=_log_config(),
        )
    finally:
        shutil.rmtree(metrics, ignore_errors=True)
    return 0
