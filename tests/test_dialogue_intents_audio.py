"""A dialogue with its own intents, from config alone, answered in real synthesised speech.

data/dialogues_examples/which_part.yaml declares pink, yellow and either;
`hrc dialogue run` decodes each answer with the default recogniser in the
question's context.  The answers are spoken by flite's voices, which the
recogniser never learns from (speech/synthetic.py): voices it has never
heard, through the real endpointer and recogniser, no text shortcut.
"""

import json
import subprocess
from pathlib import Path

import pytest

from hrc.cli import main

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "data" / "dialogues_examples" / "which_part.yaml"

pytestmark = pytest.mark.slow


def spoken(tmp_path: Path, text: str, voice: str) -> Path:
    """``text`` in one of flite's voices, as a WAV."""
    out = tmp_path / f"{voice}_{text.replace(' ', '_')}.wav"
    subprocess.run(["flite", "-voice", voice, "-t", text, "-o", str(out)], check=True, timeout=60, capture_output=True)
    return out


def run_which_part(capsys, *wavs: Path) -> dict:
    code = main(["dialogue", "run", str(EXAMPLE), "--object", "pink_bar", "--text-only", "--json",
                 "--answers", ",".join(str(w) for w in wavs)])
    out = capsys.readouterr().out
    assert code == 0, out
    return json.loads(out)


@pytest.mark.parametrize("text, voice, final_state", [
    ("the pink one", "slt", "take_pink"),
    ("the yellow bar", "rms", "take_yellow"),
    ("pink", "awb", "take_pink"),
])
def test_a_dialogue_s_own_intent_is_heard_in_a_voice_never_learned(capsys, tmp_path, text, voice, final_state):
    result = run_which_part(capsys, spoken(tmp_path, text, voice))
    heard = [t["heard"] for t in result["turns"] if t["heard"] is not None]
    assert (result["final_state"], heard) == (final_state, [final_state.split("_")[1]]), result["turns"]


def test_repeat_wait_either_then_yes(capsys, tmp_path):
    """"what did you say" and "hold on" are understood in a question of the dialogue's own intents; neither costs a try."""
    result = run_which_part(capsys, spoken(tmp_path, "what did you say", "rms"), spoken(tmp_path, "hold on", "rms"),
                            spoken(tmp_path, "you choose", "rms"), spoken(tmp_path, "yes please", "slt"))
    heard = [t["heard"] for t in result["turns"] if t["heard"] is not None]
    assert heard == ["repeat", "wait", "either", "yes"] and result["final_state"] == "closer", result["turns"]
    assert [t["waited_s"] for t in result["turns"]][2] == 5.0 and not result["warnings"]
