"""Progress for people: tqdm bars on a terminal (a pseudo-terminal here), plain lines in
logs; the same observer interface (start/step/finish) in every run."""
import fcntl
import io
import os
import pty
import re
import select
import struct
import termios

import pytest

from orchestrator.progress import PointsProgress, ProgressBar
from orchestrator.run import run

SCENARIO = "scenarios/abduction_6dof.yaml"


def terminal():
    """(a text stream that is a 100-column TTY, a function reading what was written)."""
    leader, follower = pty.openpty()
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    stream = os.fdopen(follower, "w", buffering=1)

    def written():
        stream.flush()
        chunks = []
        while select.select([leader], [], [], 0.2)[0]:
            chunks.append(os.read(leader, 65536))
        return b"".join(chunks).decode()
    return stream, written


def test_a_run_off_a_terminal_prints_a_plain_line_every_10_percent(tmp_path, built_fmus):
    stream = io.StringIO()
    result = run(SCENARIO, ["experiment.stop_time=0.3"], tmp_path / "plain.mcap",
                 observers=[ProgressBar(stream)])
    assert result.summary.status == "finished"
    lines = stream.getvalue().splitlines()
    assert "\r" not in stream.getvalue() and len(lines) == 11
    percentages = [float(re.search(r"(\d+\.\d)%", line).group(1)) for line in lines]
    assert percentages == pytest.approx([10.0 * k for k in range(11)], abs=1.7)
    assert lines[-1].startswith("abduction_6dof: 100.0%|") and "t = 0.300/0.3 s" in lines[-1]
    assert "wall/sim" in lines[-1]


def test_a_run_on_a_terminal_shows_a_tqdm_bar(tmp_path, built_fmus):
    stream, written = terminal()
    bar = ProgressBar(stream, interval=0.0)
    assert bar.interactive
    run(SCENARIO, ["experiment.stop_time=0.3"], tmp_path / "tty.mcap", observers=[bar])
    text = written()
    stream.close()
    updates = [u for u in re.split(r"[\r\n]+", text) if u.strip()]
    assert len(updates) > 5 and "\r" in text                 # one line, redrawn
    assert "100.0%" in updates[-1] and "t = 0.300/0.3 s" in updates[-1]
    assert "█" in updates[-1] and "wall/sim" in updates[-1]


def test_sweep_progress_counts_points_done_out_of_all():
    stream = io.StringIO()
    progress = PointsProgress("cartilage", 8, 3, stream)           # 3 done before a resume
    for status in ("finished", "failed"):
        progress.point(status)
    progress.close()
    lines = stream.getvalue().splitlines()
    assert [line.split("  ")[0] for line in lines] == ["cartilage: 4/8 points",
                                                        "cartilage: 5/8 points"]
    assert "failed" in lines[1] and "ETA" in lines[1]
    stream, written = terminal()
    progress = PointsProgress("cartilage", 8, 3, stream)
    progress.point("finished")
    progress.close()
    text = written()
    stream.close()
    assert "4/8" in text and "point" in text and "\r" in text
