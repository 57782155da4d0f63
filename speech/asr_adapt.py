"""Fit PocketSphinx's acoustic model to the recordings: one MLLR transform.

The en-us model was trained on other microphones, rooms and people than a
robot hears.  A global MLLR transform (a linear map of every Gaussian mean,
3 streams x 13 x 14 numbers) moves the model toward the recordings from a
few hundred labelled words, without learning the words themselves: on
held-out speakers it raised accuracy by 2.6 points at about the same false
accepts.  MAP adaptation with its default prior (it re-estimates every
Gaussian) fitted the calibration clips far better and the held-out ones
worse; with a strong prior it did no better than MLLR.

SphinxTrain's ``bw`` gathers the statistics and ``mllr_solve`` solves for
the transform; both are Debian programs (sphinxtrain, sphinxbase-utils and
pocketsphinx for the model-definition converter), needed only while
calibrating.  The transform ships as text inside asr_calibration.yaml and
PocketSphinx applies it when a decoder is built (its ``mllr`` option).
"""

from __future__ import annotations

import shutil
import struct
import subprocess
from pathlib import Path

import numpy as np

from kit.errors import InputError

from .asr_params import mllr_numbers
from .audio_source import write_wav

SPHINXTRAIN_DIR = Path("/usr/lib/sphinxtrain")
# program -> the Debian package that has it
TOOLS = {"sphinx_fe": "sphinxbase-utils", "pocketsphinx_mdef_convert": "pocketsphinx",
         "bw": "sphinxtrain", "mllr_solve": "sphinxtrain"}
MODEL_FILES = ("means", "variances", "transition_matrices", "noisedict", "feat.params")
MIN_WORDS = 40                      # fewer labelled words than this and the transform is mostly noise
#: seconds one SphinxTrain program may run (bw over ~600 clips takes well under a minute here); then it is killed
TOOL_TIMEOUT_S = 900.0


def find_tools() -> dict[str, str]:
    """Program name -> path; one line naming what is missing and how to get it."""
    found = {}
    for program, package in TOOLS.items():
        libexec = SPHINXTRAIN_DIR / program        # bw and mllr_solve are not on PATH in Debian
        path = shutil.which(program) or (libexec if libexec.exists() else None)
        if path is None:
            raise InputError(f"calibrate: program {program} not found (Debian package {package}); "
                             "run ./scripts/install.sh, or pass --no-adapt to calibrate without adapting the model")
        found[program] = str(path)
    return found


def mixture_weights_from_sendump(sendump: Path, out: Path) -> None:
    """Write SphinxTrain's mixture_weights from PocketSphinx's quantised sendump.

    The wheel ships only the sendump (8-bit log weights), and ``bw`` needs
    the weights as floats to find which Gaussians explain each frame.
    """
    data = sendump.read_bytes()
    order = "<" if struct.unpack("<I", data[:4])[0] < 65536 else ">"
    pos, header = 0, {}
    while True:                                        # length-prefixed strings, 0 ends the header
        size = struct.unpack(order + "I", data[pos:pos + 4])[0]
        pos += 4
        if size == 0:
            break
        key, *value = data[pos:pos + size - 1].decode().split()
        if value and value[0].isdigit():
            header[key] = int(value[0])
        pos += size
    if header.get("cluster_count", 0) != 0:
        raise InputError(f"{sendump}: a clustered sendump; adaptation needs the plain PTM model")
    codewords, senones = struct.unpack(order + "II", data[pos:pos + 8])
    pos += 8
    streams = header["feature_count"]
    shift = header.get("mixw_shift", 10)
    raw = np.frombuffer(data, dtype=np.uint8, count=streams * codewords * senones, offset=pos)
    logs = raw.reshape(streams, codewords, senones).astype(np.int64) << shift
    weights = np.power(1.0001, -logs.astype(np.float64)).transpose(2, 0, 1)     # senone x stream x codeword
    head = b"s3\nversion 1.0\n"
    pad = (len(head) + len(b"endhdr\n")) & 3
    head += (b" " * (4 - pad) if pad else b"") + b"endhdr\n"
    out.write_bytes(head + struct.pack("=i", 0x11223344)
                    + struct.pack("=IIII", senones, streams, codewords, weights.size)
                    + weights.astype("<f4").tobytes())


class Adapter:
    """Learns MLLR transforms for subsets of one set of labelled clips.

    Features are computed once for every clip; each transform is one ``bw``
    pass over the chosen clips and one ``mllr_solve``.
    """

    def __init__(self, workdir: Path, dictionary: Path, model_dir: Path | None = None) -> None:
        import pocketsphinx

        self.tools = find_tools()
        self.work = Path(workdir)
        self.model_dir = Path(model_dir or Path(pocketsphinx.get_model_path()) / "en-us" / "en-us")
        self.dictionary = Path(dictionary)
        self.words = {line.split()[0] for line in self.dictionary.read_text().splitlines() if line.strip()}
        self.transcripts: dict[str, str] = {}
        self.model = self.work / "model"
        self.model.mkdir(parents=True)
        for name in MODEL_FILES:
            shutil.copy(self.model_dir / name, self.model / name)
        self._run("pocketsphinx_mdef_convert", "-text", self.model_dir / "mdef", self.model / "mdef.txt")
        mixture_weights_from_sendump(self.model_dir / "sendump", self.model / "mixture_weights")

    def add(self, clip_id: str, pcm: np.ndarray, word: str) -> bool:
        """Keep a clip for adaptation if the dictionary knows its word."""
        if word not in self.words:
            return False
        (self.work / "wav").mkdir(exist_ok=True)
        write_wav(self.work / "wav" / f"{clip_id}.wav", pcm)
        self.transcripts[clip_id] = word
        return True

    def extract(self) -> None:
        """Cepstra for every kept clip, with the model's own front-end settings."""
        ids = self._write_lists("all", list(self.transcripts))
        (self.work / "mfc").mkdir(exist_ok=True)
        self._run("sphinx_fe", "-argfile", self.model / "feat.params", "-samprate", "16000", "-c", ids,
                  "-di", self.work / "wav", "-do", self.work / "mfc", "-ei", "wav", "-eo", "mfc", "-mswav", "yes")

    def transform(self, name: str, clip_ids: list[str], min_words: int = MIN_WORDS) -> str:
        """The MLLR file's text for these clips; InputError if there are too few."""
        clip_ids = [c for c in clip_ids if c in self.transcripts]
        if len(clip_ids) < min_words:
            raise InputError(f"calibrate: only {len(clip_ids)} labelled words to adapt the model on "
                             f"(need {min_words}); add clips or pass --no-adapt")
        ids = self._write_lists(name, clip_ids)
        accum = self.work / name / "accum"
        accum.mkdir(parents=True)
        self._run("bw", "-hmmdir", self.model, "-moddeffn", self.model / "mdef.txt", "-ts2cbfn", ".ptm.",
                  "-feat", "1s_c_d_dd", "-svspec", "0-12/13-25/26-38", "-cmn", "batch", "-agc", "none",
                  "-dictfn", self.dictionary, "-fdictfn", self.model / "noisedict", "-ctlfn", ids,
                  "-lsnfn", self.work / name / "transcripts", "-cepdir", self.work / "mfc", "-accumdir", accum)
        matrix = self.work / name / "mllr"
        self._run("mllr_solve", "-meanfn", self.model / "means", "-varfn", self.model / "variances",
                  "-outmllrfn", matrix, "-accumdir", accum)
        text = "".join(line.rstrip() + "\n" for line in matrix.read_text().splitlines())
        mllr_numbers(text)
        return text

    def _write_lists(self, name: str, clip_ids: list[str]) -> Path:
        folder = self.work / name
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "fileids").write_text("".join(f"{c}\n" for c in clip_ids))
        (folder / "transcripts").write_text("".join(f"<s> {self.transcripts[c]} </s> ({c})\n" for c in clip_ids))
        return folder / "fileids"

    def _run(self, program: str, *args) -> None:
        command = [self.tools[program], *map(str, args)]
        try:
            done = subprocess.run(command, capture_output=True, text=True, timeout=TOOL_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            raise InputError(f"calibrate: {program} did not finish within {TOOL_TIMEOUT_S:.0f} s and was killed; "
                             "calibrate on fewer clips, or pass --no-adapt") from None
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or ["no message"])[-1]
            raise InputError(f"calibrate: {program} failed (exit {done.returncode}): {last[:200]}")
