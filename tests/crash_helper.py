"""A case function for the executor tests: dies like a segfaulting worker on request."""

import os


def run_or_die(payload: dict) -> dict:
    if payload.get("die"):
        os._exit(13)
    return {
        "id": payload["id"],
        "status": "ok",
        "result": {"metrics": {"value": payload["value"]}},
        "error": None,
        "seconds": 0.0,
        "build_seconds": 0.0,
        "worker": os.getpid(),
    }


def sleep_then_return(payload: dict) -> dict:
    """A case that takes ``payload['sleep']`` seconds (a long-running case, for interrupts and kills)."""
    import time

    time.sleep(payload.get("sleep", 0.0))
    return run_or_die(payload)
