"""Observers for people: a progress line (simulated time, real-time factor, ETA) and the
end-of-run metrics summary."""
from __future__ import annotations

import sys
import time as clock

from .master import NS, Observer


class ProgressBar(Observer):
    """One updating line on a terminal; every 10 % a plain line otherwise (CI logs)."""

    WIDTH = 30

    def __init__(self, stream=None, interval=0.25):
        self.stream = stream or sys.stderr
        self.interactive = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.interval = interval
        self.last_print = 0.0
        self.last_decile = -1

    def start(self, master):
        self.begin = clock.perf_counter()
        self.start_ns, self.stop_ns = master.time_ns, master.stop_ns
        self.name = master.scenario.name

    def step(self, record, values):
        now = clock.perf_counter()
        done = (record.time_ns + record.step_ns - self.start_ns) / max(1, self.stop_ns - self.start_ns)
        decile = int(done * 10)
        if self.interactive and now - self.last_print < self.interval and done < 1.0:
            return
        if not self.interactive and decile == self.last_decile:
            return
        self.last_print, self.last_decile = now, decile
        wall = now - self.begin
        simulated = (record.time_ns + record.step_ns - self.start_ns) / NS
        factor = wall / simulated if simulated > 0 else 0.0
        eta = wall * (1.0 - done) / done if done > 0 else 0.0
        filled = int(self.WIDTH * done)
        line = (f"{self.name} [{'#' * filled}{'.' * (self.WIDTH - filled)}] "
                f"t = {simulated:7.3f} s  {100 * done:5.1f} %  wall/sim {factor:6.3f}  "
                f"ETA {eta:6.1f} s")
        if self.interactive:
            self.stream.write("\r" + line)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def finish(self, summary):
        if self.interactive:
            self.stream.write("\n")
            self.stream.flush()


def summary_lines(summary) -> list[str]:
    """The metrics summary printed at the end of `hht run`."""
    lines = [f"status: {summary.status}" + (f" ({summary.message})" if summary.message else ""),
             f"simulated {summary.simulated_time:.4g} s in {summary.wall_time:.3g} s wall "
             f"(wall/sim {summary.real_time_factor:.3f}); steps accepted "
             f"{summary.accepted_steps}, rejected {summary.rejected_steps}"]
    wall = max(summary.wall_time, 1e-12)
    parts = [f"{name} {seconds:.2f} s ({100 * seconds / wall:.0f} %)"
             for name, seconds in summary.component_time.items()]
    parts.append(f"observers/logging {summary.observer_time:.2f} s "
                 f"({100 * summary.observer_time / wall:.0f} %)")
    parts.append(f"master {summary.master_time:.2f} s")
    lines.append("time split: " + ", ".join(parts))
    return lines
