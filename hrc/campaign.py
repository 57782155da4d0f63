"""The randomized fault campaign: many drawn scenarios through the real stack, and what became of each.

Each run is drawn by :mod:`hrc.campaign_draw` into an ordinary scenario
file and played by ``hrc run FILE --json`` in a process of its own (the
same code path a user runs) under a wall-clock bound
(:mod:`hrc.campaign_play`), then judged from its summary and final world
(:mod:`hrc.campaign_judge`): completed, gave up (with the reason the
robot declared), not as drawn, not done, a dialogue that broke, a hang, a
crash; constraint violations, parts lost or placed twice.

Runs are played ``jobs`` at a time in this process's threads, or as Ray
tasks (:mod:`hrc.campaign_ray`).  Every finished run is appended to
``runs.jsonl`` and rewrites ``campaign.json`` (atomically: a reader never
sees half a file), so an interrupted campaign keeps what finished and
``resume`` goes on from there: the runs that finished are not played
again, those cut off are.  Every run keeps its scenario file, its
answers' audio and its report in the campaign's folder; the failing ones
are listed in ``failing.txt`` with the command that plays them again,
from any folder.
"""

from __future__ import annotations

import io
import json
import subprocess
import threading
import time
from collections.abc import Iterable, Iterator
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

from kit.errors import InputError
from kit.outputs import write_atomically

from .campaign_draw import PARTS
from .campaign_judge import WORKER_LOST, RunRecord
from .campaign_play import DEFAULT_WALL_BOUND_S, RunPlan, kill_group, play_run
from .campaign_progress import CampaignProgress
from .campaign_tally import tally

RESULT = "campaign.json"


class ThreadRuns:
    """Plays runs ``jobs`` at a time on this machine, each in a process of its own."""

    def __init__(self, plan: RunPlan, jobs: int) -> None:
        self.plan = plan
        self.jobs = jobs
        self.playing: set[subprocess.Popen] = set()
        self.stopping = threading.Event()
        self.pool = ThreadPoolExecutor(max_workers=jobs)

    def play(self, indices: Iterable[int]) -> Iterator[RunRecord]:
        futures = [self.pool.submit(self._one, index) for index in indices]
        for future in as_completed(futures):
            record = future.result()
            if record is not None:
                yield record

    def _one(self, index: int) -> RunRecord | None:
        if self.stopping.is_set():
            return None
        record = play_run(self.plan, index, started=self.playing.add, finished=self.playing.discard)
        return None if self.stopping.is_set() else record

    def stop(self) -> None:
        self.stopping.set()
        for process in list(self.playing):
            kill_group(process)
        self.pool.shutdown(wait=True, cancel_futures=True)


class Campaign:
    """``runs`` drawn scenarios seeded ``seed``, everything kept under ``out``.

    ``jobs`` at a time here, or with ``ray`` (``"local"`` or a cluster's
    address) as Ray tasks on at most ``jobs`` CPUs of a local instance.
    ``parts`` limits the draw (and the tree) to those parts.  With
    ``resume`` the folder holds a campaign already: its seed and parts are
    kept, ``runs`` (None: as before) may only raise its count, and its
    finished runs are not played again.
    """

    def __init__(self, runs: int | None, seed: int, out: Path, jobs: int = 1, wall_bound_s: float = DEFAULT_WALL_BOUND_S,
                 parts: tuple[str, ...] = PARTS, ray: str | None = None, progress: CampaignProgress | None = None,
                 resume: bool = False, team: bool = False) -> None:
        self.out = Path(out).resolve()
        self.records: list[RunRecord] = []
        if resume:
            saved = load_campaign(self.out)
            runs = saved["options"]["runs"] if runs is None else max(runs, saved["options"]["runs"])
            seed, parts = saved["options"]["seed"], tuple(saved["options"]["parts"])
            team = bool(saved["options"].get("team", False))
            self.records = [RunRecord.from_json(r) for r in saved["runs"] if r["outcome"] != WORKER_LOST]
        self.runs = runs
        self.seed = seed
        self.parts = parts
        self.jobs = jobs
        self.ray = ray
        self.team = team
        self.plan = RunPlan(seed, str(self.out), wall_bound_s, parts, team)
        self.progress = progress or CampaignProgress(runs, stream=io.StringIO(), live=False)
        self.stopped_by: KeyboardInterrupt | None = None       # Ctrl-C, or the signal (hrc.stopping)
        self.started = time.perf_counter()
        self.playing_since = self.started

    @property
    def options(self) -> dict:
        return {"runs": self.runs, "seed": self.seed, "parts": list(self.parts), "wall_bound_s": self.plan.wall_bound_s,
                "team": self.team}

    def run(self) -> dict:
        """Every run, or those finished when interrupted (Ctrl-C / SIGTERM): the runs still going are stopped
        and left out (a resume plays them), and the result says ``interrupted``."""
        for folder in ("scenarios", "reports", "workers"):
            (self.out / folder).mkdir(parents=True, exist_ok=True)
        finished = {r.index for r in self.records}
        todo = [i for i in range(self.runs) if i not in finished]
        where = f"on Ray ({self.ray})" if self.ray else f"{self.jobs} at a time"
        self.progress.total, self.progress.done = self.runs, len(self.records)
        self.progress.already(self.records)
        self.progress.note(f"campaign: {self.runs} {'team ' if self.team else ''}runs, seed {self.seed}, {where}, wall bound "
                           f"{self.plan.wall_bound_s:.0f} s per run, in {self.out}"
                           + (f"; {len(finished)} finished before, {len(todo)} to go" if finished else ""))
        interrupted = not self._play_all(todo)
        result = self._write(interrupted)
        if interrupted:
            self.progress.note(f"campaign: interrupted; {len(self.records)} of {self.runs} runs finished "
                               f"(go on with: hrc campaign --resume {self.out})")
        return result

    def _runner(self):
        if self.ray:
            from .campaign_ray import RayRuns

            return RayRuns(self.plan, self.ray, cpus=self.jobs)
        return ThreadRuns(self.plan, self.jobs)

    def _play_all(self, todo: list[int]) -> bool:
        """Play the runs, recording each as it ends; False if interrupted."""
        runner = None
        try:
            runner = self._runner()
            self.playing_since = time.perf_counter()      # after Ray (if any) has started: rates leave it out
            for record in runner.play(todo):
                self.records.append(record)
                with (self.out / "runs.jsonl").open("a") as log:
                    log.write(json.dumps(record.to_json()) + "\n")
                self._write(interrupted=False, final=False)
                self.progress.finished(record)
            return True
        except KeyboardInterrupt as err:
            self.stopped_by = err
            return False
        finally:
            if runner is not None:
                runner.stop()

    def _write(self, interrupted: bool, final: bool = True) -> dict:
        """campaign.json (every time a run finishes), and at the end failing.txt and campaign.png."""
        self.records.sort(key=lambda r: r.index)
        result = tally(self.records)
        result.update(seed=self.seed, planned_runs=self.runs, options=self.options, finished=final,
                      interrupted=interrupted, wall_s=round(time.perf_counter() - self.started, 1),
                      failing=[r.scenario for r in self.records if r.failing],
                      chart=str(self.out / "campaign.png"))
        _write_text(self.out / RESULT, json.dumps(result, indent=2))
        if final:
            from .campaign_chart import draw_outcomes

            _write_text(self.out / "failing.txt", "".join(f"hrc run {path}\n" for path in result["failing"]))
            draw_outcomes(result["by_fault"], self.out / "campaign.png",
                          title=f"hrc campaign: {len(self.records)} runs of seed {self.seed}, outcomes by fault type")
        return result


def load_campaign(out: Path) -> dict:
    """A campaign folder's campaign.json, for ``--resume``; one clear line if it is not one."""
    path = Path(out) / RESULT
    try:
        saved = json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"--resume {out}: no {RESULT} there; name the folder of a campaign that started") from None
    except ValueError:
        saved = None
    options = saved.get("options") if isinstance(saved, dict) else None
    if not isinstance(options, dict) or not {"runs", "seed", "parts"} <= set(options) or not isinstance(saved.get("runs"), list):
        raise InputError(f"--resume {out}: {path} is not a campaign's result; name the folder of a campaign")
    return saved


def _write_text(path: Path, text: str) -> None:
    write_atomically(path, lambda temporary: temporary.write_text(text))
