"""What ``gazectl serve`` and ``gazectl sim-robot`` share, whatever the transport: the profile by
name, a list of names from the command line, and running until SIGINT / SIGTERM (or a duration),
then printing (and writing) the statistics as one JSON line."""

from __future__ import annotations

import dataclasses
import json
import math
import signal
import sys
import threading
from typing import Any, Callable, Dict, List, Optional

__all__ = ["PROFILES", "profile_config", "names_arg", "run_until_stopped", "prompt_threads"]

#: Python's thread switch interval in the serving processes [s]: a thread waiting for the interpreter
#: (the tick, woken by a joint state the middleware's thread just took in) gets it within this time
#: of asking, not within CPython's default 5 ms, which set the p99 of the added latency before.
SWITCH_INTERVAL = 2e-4


def prompt_threads() -> None:
    """Set :data:`SWITCH_INTERVAL` (only ever shorter than it is)."""
    sys.setswitchinterval(min(sys.getswitchinterval(), SWITCH_INTERVAL))

PROFILES = ("servo", "tuned", "paper", "minjerk", "observed")


def profile_config(profile: str, delay: float = 0.0, encoder_counts: int = 0) -> Any:
    """The profile's ControllerConfig; ``delay`` [s], the robot's known measurement delay, is the servo
    profile's ``servo_lead`` and the observed profile's ``delay_compensation`` (the others ignore it);
    ``encoder_counts``, the robot's joint encoders' counts per turn (0: not known), gives the servo
    profile's ``servo_encoder`` (2 pi / counts: the eyes' goal on the neck's references within the
    measured counts)."""
    from ..control import ControllerConfig

    if not (isinstance(delay, (int, float)) and math.isfinite(delay) and 0.0 <= delay <= 0.1):
        raise ValueError(f"--delay must be a number of seconds in [0, 0.1], got {delay!r}")
    if not (isinstance(encoder_counts, int) and (encoder_counts == 0 or 629 <= encoder_counts <= 2 ** 24)):
        raise ValueError(f"--encoder-counts must be 0 (not known) or an integer of counts per turn in [629, 2^24] "
                         f"(a count of at most 0.01 rad), got {encoder_counts!r}")
    if profile == "servo":
        enc = 2.0 * math.pi / encoder_counts if encoder_counts else 0.0
        return dataclasses.replace(ControllerConfig.servo(), servo_lead=float(delay), servo_encoder=enc)
    if profile == "observed":
        return ControllerConfig.observed(delay=float(delay))
    return {"tuned": ControllerConfig.tuned, "paper": ControllerConfig.paper,
            "minjerk": ControllerConfig.minimum_jerk}[profile]()


def names_arg(text: Optional[str]) -> Optional[List[str]]:
    return None if not text else [n.strip() for n in text.split(",") if n.strip()]


def run_until_stopped(duration: Optional[float], stats: Callable[[], Dict[str, Any]], path: Optional[str],
                      closers: List[Callable[[], None]]) -> int:
    done = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: done.set())
    done.wait(duration)
    try:
        out = stats()
    finally:
        for close in closers:
            try:
                close()
            except Exception as e:  # noqa: BLE001 (report, go on closing)
                print(f"gazectl: while closing: {e}", file=sys.stderr)
    text = json.dumps(out)
    print(text, flush=True)
    if path:
        with open(path, "w") as f:
            f.write(text + "\n")
    return 0
