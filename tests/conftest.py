import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def pytest_collection_modifyitems(items):
    """Tests that play into the one null sink run on one xdist worker (--dist loadgroup), never two at once."""
    for item in items:
        if item.get_closest_marker("live_audio"):
            item.add_marker(pytest.mark.xdist_group("null_sink"))


def pulse_running() -> bool:
    return subprocess.run(["pactl", "info"], capture_output=True).returncode == 0


@pytest.fixture(scope="module")
def null_sink():
    """The sink scripts/test.sh starts; started here when the test runs alone."""
    started = False
    if not pulse_running():
        subprocess.run([str(ROOT / "scripts/null_sink.sh"), "start"], check=True, capture_output=True)
        started = True
        rescan_audio_devices()
    assert pulse_running(), "PulseAudio null sink did not start (see scripts/null_sink.sh)"
    yield "pulse"
    if started:
        subprocess.run([str(ROOT / "scripts/null_sink.sh"), "stop"], capture_output=True)


def rescan_audio_devices() -> None:
    """PortAudio lists devices once, when sounddevice is imported: list them again now that pulse is up."""
    import sounddevice

    sounddevice._terminate()
    sounddevice._initialize()


@pytest.fixture(scope="session")
def paper_in_process(tmp_path_factory):
    """The paper's scenario in one process, run once for every test that needs it."""
    from hrc.commands.run import resolve_scenario
    from hrc.run import RunOptions, run_scenario

    return run_scenario(resolve_scenario("paper"), RunOptions(out=str(tmp_path_factory.mktemp("runs") / "paper"), quiet=True))
