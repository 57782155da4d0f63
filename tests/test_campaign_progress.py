"""The campaign's progress on stderr: runs done / total, outcomes so far, runs per hour and the time left;
a live line on a terminal, one line per run elsewhere."""

import io

from hrc.campaign_judge import COMPLETED, GAVE_UP, HANG, RunRecord
from hrc.campaign_progress import CampaignProgress


class Clock:
    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        return self.t


def record(index, outcome=COMPLETED):
    return RunRecord(index, f"run_{index:03d}.yaml", ["missed"], {}, outcome=outcome, wall_s=60.0, sim_s=80.0)


def test_off_a_terminal_each_finished_run_is_one_line_with_rate_and_eta():
    """Two runs in 10 minutes: 12 runs/h, 8 left at that rate is 40 minutes.  A wrong rate, a count that
    does not move or an outcome left out turns this red."""
    stream, clock = io.StringIO(), Clock()
    with CampaignProgress(10, stream=stream, clock=clock) as progress:
        clock.t += 300
        progress.finished(record(0))
        clock.t += 300
        progress.finished(record(1, HANG))
    lines = stream.getvalue().splitlines()
    assert len(lines) == 2
    assert lines[0].startswith("[  1/10] run   0  completed")
    assert lines[1].endswith("| 2/10 done; completed 1, hang 1; 12.0 runs/h; ETA 0:40:00")


def test_a_resumed_campaign_counts_its_earlier_runs_but_not_in_the_rate():
    stream, clock = io.StringIO(), Clock()
    progress = CampaignProgress(4, done=2, stream=stream, clock=clock, live=False)
    progress.already([record(0), record(1, GAVE_UP)])
    clock.t += 1800
    progress.finished(record(2))
    assert stream.getvalue().strip().endswith("3/4 done; completed 2, gave up 1; 2.0 runs/h; ETA 0:30:00")


def test_on_a_terminal_a_live_line_stays_below_the_finished_runs():
    stream, clock = io.StringIO(), Clock()
    with CampaignProgress(3, stream=stream, clock=clock, live=True) as progress:
        progress.note("campaign: 3 runs")
        clock.t += 600
        progress.finished(record(0))
    text = stream.getvalue()
    assert "campaign: 3 runs" in text and "[  1/3] run   0  completed" in text
    assert "1/3 done; completed 1; 6.0 runs/h; ETA 0:20:00" in text      # the live line, drawn by rich
    assert "\x1b[" in text                                               # as a terminal line
