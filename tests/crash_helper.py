"""A case function for the executor tests: dies like a segfaulting worker on request."""

import os


def run_or_die(payload: dict) -> dict:
    if payload.get("die"):
        os._exit(13)
    return {"id": payload["id"], "status": "ok", "result": {"metrics": {"value": payload["value"]}}, "error": None,
            "seconds": 0.0, "build_seconds": 0.0, "worker": os.getpid()}
