"""Dependencies point one way; this test fails the day one does not."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: package -> top-level modules it must never import
FORBIDDEN = {
    "architecture": {"dialogue", "speech", "perception", "sim", "hrc", "pybullet", "cv2", "pocketsphinx", "pyttsx3",
                     "sounddevice", "onnxruntime"},
    "dialogue": {"speech", "perception", "sim", "hrc", "pybullet", "cv2", "pocketsphinx", "pyttsx3", "sounddevice",
                 "onnxruntime"},
    "speech": {"perception", "sim", "hrc", "pybullet", "cv2"},
    "perception": {"dialogue", "speech", "sim", "hrc", "pybullet", "pocketsphinx", "pyttsx3", "sounddevice",
                   "onnxruntime"},
    "sim": {"dialogue", "speech", "hrc", "pocketsphinx", "pyttsx3", "sounddevice", "onnxruntime"},
    "transport": {"architecture", "dialogue", "speech", "perception", "sim", "hrc", "pybullet", "cv2", "pocketsphinx",
                  "pyttsx3", "sounddevice", "onnxruntime"},
    "kit": {"architecture", "transport", "dialogue", "speech", "perception", "sim", "hrc", "pybullet", "cv2",
            "pocketsphinx", "pyttsx3", "sounddevice", "onnxruntime", "zenoh"},
}
#: what dialogue/ may use of the architecture: its message interface and basic types
DIALOGUE_MAY_USE = {"architecture.messages", "transport.bus", "transport.clock", "kit.errors",
                    "kit.yaml_lines", "kit.schema"}
#: what speech/ may use of the rest: the Speaker / Listener ports and the shared error type
SPEECH_MAY_USE = {"dialogue.answers", "kit.errors"}


def imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_no_forbidden_imports(package):
    offenders = []
    for path in sorted((ROOT / package).rglob("*.py")):
        for name in imports(path):
            if name.split(".")[0] in FORBIDDEN[package]:
                offenders.append(f"{path.relative_to(ROOT)} imports {name}")
            if package == "dialogue" and name.split(".")[0] in {"architecture", "transport"} \
                    and name not in DIALOGUE_MAY_USE:
                offenders.append(f"{path.relative_to(ROOT)} imports {name}")
            if package == "speech" and name.split(".")[0] in {"architecture", "dialogue"} and name not in SPEECH_MAY_USE:
                offenders.append(f"{path.relative_to(ROOT)} imports {name}")
    assert offenders == []


def test_the_recorder_knows_messages_and_rerun_not_the_simulator():
    """Only the sampler touches the world; the recorder must work wherever the messages arrive."""
    offenders = [f"{path.name} imports {name}" for path in sorted((ROOT / "hrc/recording").glob("*.py"))
                 if path.name != "sampler.py" for name in imports(path)
                 if name.split(".")[0] in {"sim", "pybullet", "cv2", "speech", "dialogue"}]
    assert offenders == []
