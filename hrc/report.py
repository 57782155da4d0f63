"""The report folder of one run.

Everything is written into ``runs/.<name>.partial/`` and the folder is
renamed to ``runs/<name>/`` only when the run has finished, so an
interrupted or failed run never leaves a report that looks complete.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import time
from pathlib import Path

from kit.errors import InputError

from .topics import AUDIO_TOPIC, SNAPSHOT_TOPIC

log = logging.getLogger(__name__)


class Report:
    def __init__(self, out: str | Path | None = None, runs_dir: str | Path = "runs") -> None:
        if out:
            self.final = self.check_out(out)
            self.path = self._claim(self.final)
        else:
            self.path = self._claim_next(Path(runs_dir), time.strftime("%Y%m%d-%H%M%S"))
        for sub in ("snapshots", "audio/prompts", "audio/answers"):
            (self.path / sub).mkdir(parents=True, exist_ok=True)

    @staticmethod
    def check_out(out: str | Path) -> Path:
        """``--out`` as a report folder to be: new, or an empty folder (checked before any work)."""
        final = Path(out).resolve()
        if final.exists() and (not final.is_dir() or any(final.iterdir())):
            raise InputError(f"--out {out}: already exists and is not an empty folder; choose a new folder for the report")
        return final

    @classmethod
    def existing(cls, partial: str | Path, final: str | Path | None = None) -> "Report":
        """The report folder another process claimed (``hrc run --transport zenoh``): write into it, never rename it."""
        report = cls.__new__(cls)
        report.path = Path(partial).resolve()
        report.final = Path(final).resolve() if final else report.path
        if not report.path.is_dir():
            raise InputError(f"--report-dir {partial}: no such folder; it is made by 'hrc run', or give --out instead")
        for sub in ("snapshots", "audio/prompts", "audio/answers"):
            (report.path / sub).mkdir(parents=True, exist_ok=True)
        return report

    def _claim(self, final: Path) -> Path:
        """Make this run's own partial folder; never take over another run's."""
        partial = final.with_name(f".{final.name}.partial")
        try:
            final.parent.mkdir(parents=True, exist_ok=True)
            partial.mkdir()
        except FileExistsError:
            raise InputError(f"{partial}: another run is writing this report (or one was interrupted); "
                             f"remove it or choose another --out") from None
        except OSError as err:
            raise InputError(f"{final}: cannot create the report folder in {final.parent} ({err.strerror or err}); "
                             "choose another --out") from None
        return partial

    def _claim_next(self, runs_dir: Path, stamp: str) -> Path:
        for suffix in range(1, 1000):
            self.final = runs_dir.resolve() / (stamp if suffix == 1 else f"{stamp}-{suffix}")
            if self.final.exists():
                continue
            try:
                return self._claim(self.final)
            except InputError:
                continue
        raise InputError(f"{runs_dir}: cannot find a free report name for {stamp}; clean up the folder")

    def file(self, name: str) -> Path:
        return self.path / name

    def write_json(self, name: str, data) -> Path:
        path = self.file(name)
        path.write_text(json.dumps(data, indent=2) + "\n")
        return path

    def write_events(self, messages) -> Path:
        path = self.file("events.jsonl")
        with path.open("w") as out:
            for message in messages:
                out.write(json.dumps(message.to_json(), default=str) + "\n")
        return path

    def write_transcript(self, sessions: list[dict]) -> Path:
        lines = []
        for session in sessions:
            by = f" [robot {session['robot']}]" if session.get("robot") else ""
            lines.append(f"== {session['object']}: {session['issue']} (step {session.get('step', '?')}){by} -> {session['resolution']}")
            for turn in session["turns"]:
                if turn.get("to"):  # between robots: the words are text on the bus, the answer the teammate's reply
                    lines.append(f"  [{turn.get('sim_t', 0):7.2f} s] robot {turn['from']} to robot {turn['to']}: {turn['robot']}")
                    if turn["heard"] is not None:
                        lines.append(f"             robot {turn['to']} replied: {turn['heard']} ({turn.get('decoded', '')})")
                    continue
                lines.append(f"  [{turn.get('sim_t', 0):7.2f} s] robot said: {turn['robot']}")
                if turn.get("waited_s"):
                    lines.append(f"             (the human asked it to wait: it waited {turn['waited_s']:g} s before asking again)")
                if turn["heard"] is not None:
                    delay = turn.get("end_of_speech_to_decision_ms")
                    when = "" if delay is None else f", decided {delay:.0f} ms after the end of speech"
                    lines.append(f"             heard as:   {turn['heard']} (confidence {turn['confidence']:.2f}{when})")
            if session.get("failed"):
                lines.append(f"  FAILED: {session['failed']}")
            lines.append("")
        path = self.file("transcript.txt")
        path.write_text("\n".join(lines))
        self.write_json("transcript.json", sessions)
        return path

    def keep_audio(self, wav: str | None, kind: str) -> str | None:
        """Copy one prompt or answer WAV into the report; returns its report path."""
        if not wav or not Path(wav).is_file():
            return None
        folder = self.path / "audio" / kind
        target = folder / f"{len(list(folder.iterdir())) + 1:03d}_{Path(wav).name}"
        shutil.copyfile(wav, target)
        return str(target.relative_to(self.path))

    def keep_media(self, bus) -> None:
        """Write the snapshots and the audio other nodes put on the media channel into this report
        (what is there already, written by a node that shares this folder, is left as it is)."""
        bus.subscribe_media(SNAPSHOT_TOPIC, lambda message: self._keep(f"snapshots/{message.payload['name']}", message.data))
        bus.subscribe_media(AUDIO_TOPIC, lambda message: self._keep(message.payload["path"], message.data))

    def _keep(self, inside: str, data: bytes) -> None:
        relative = Path(inside)
        if relative.is_absolute() or ".." in relative.parts or relative.parts[0] not in ("snapshots", "audio"):
            log.warning("media for the report: %r is not a path inside its snapshots/ or audio/ folder; not kept", inside)
            return
        target = self.path / relative
        if not target.exists():
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)

    def discard(self) -> None:
        shutil.rmtree(self.path, ignore_errors=True)

    def relative(self, path: str | None) -> str | None:
        """A path inside the report as it will be once the report is finished."""
        if not path:
            return path
        resolved = Path(path).resolve()
        return str(resolved.relative_to(self.path.resolve())) if resolved.is_relative_to(self.path.resolve()) else path

    def finish(self) -> Path:
        """The run is complete: make the report visible under its final name."""
        if self.final.exists():
            self.final.rmdir()  # only ever the empty folder --out named
        os.replace(self.path, self.final)
        return self.final
