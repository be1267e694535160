"""Tiny timing helpers shared by the benchmark scripts (numbers, never assertions)."""
from __future__ import annotations

import time


def microseconds_per_call(function, repeat: int = 5, minimum_time: float = 0.2) -> float:
    """Best-of-`repeat` mean wall time of `function()` in microseconds."""
    calls = 1
    while True:
        start = time.perf_counter()
        for _ in range(calls):
            function()
        if time.perf_counter() - start > minimum_time / 10:
            break
        calls *= 2
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(calls):
            function()
        best = min(best, (time.perf_counter() - start) / calls)
    return best * 1e6
