import inspect
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def pytest_collection_modifyitems(items):
    """Put tests on xdist workers (--dist loadgroup) so that what they share is made once and used by one at a time.

    Tests that play into the one null sink run on one worker, never two at once.  Tests that share one of our
    module- or session-scoped fixtures (a whole run of a scenario, say) run on one worker, so the fixture is
    built once rather than once per worker: such groups are joined when a test links them.
    """
    group = {}  # union-find over fixture keys

    def root(key):
        while group.setdefault(key, key) != key:
            key = group[key]
        return key

    shared_by_item = {}
    for item in items:
        keys = shared_fixtures(item)
        shared_by_item[item] = keys
        for key in keys[1:]:
            group[root(key)] = root(keys[0])
    for item in items:
        if item.get_closest_marker("live_audio"):
            item.add_marker(pytest.mark.xdist_group("null_sink"))
        elif shared_by_item[item]:
            item.add_marker(pytest.mark.xdist_group(root(shared_by_item[item][0])))


def shared_fixtures(item) -> list[str]:
    """The module- and session-scoped fixtures of tests/ that ``item`` uses, as keys: a module's by module."""
    keys = []
    for name in getattr(item, "fixturenames", ()):
        for fixture in item._fixtureinfo.name2fixturedefs.get(name, ()):
            if name == "null_sink" or ROOT / "tests" not in Path(inspect.getfile(fixture.func)).parents:
                continue
            if fixture.scope == "session":
                keys.append(name)
            elif fixture.scope == "module":
                keys.append(f"{item.module.__name__}::{name}")
    return keys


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
