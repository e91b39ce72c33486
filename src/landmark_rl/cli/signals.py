"""How an interrupted command ends: SIGTERM handled like Ctrl-C, the exit status 128 + n."""

from __future__ import annotations

import signal

#: The signal that interrupted the command (SIGINT or SIGTERM), for its exit status 128 + n.
interrupted_by: list[int] = []


def terminate(signum: int, frame: object) -> None:
    """SIGTERM (kill, timeout, a batch scheduler) is handled like Ctrl-C: workers are stopped,
    temporary files removed, finished runs kept; the command exits with 128 + 15."""
    interrupted_by.append(signum)
    raise KeyboardInterrupt


def interrupt_status() -> int:
    """The exit status of an interrupted command: 130 for SIGINT, 143 for SIGTERM."""
    return 128 + (interrupted_by[-1] if interrupted_by else signal.SIGINT)
