"""The report writer takes snapshots and audio off the media channel: a run started by hand keeps
everything in the tree's folder, and a path from the bus cannot write outside the report."""

from transport.bus import InProcessBus
from hrc.report import Report
from hrc.topics import AUDIO_TOPIC, MAY_PUBLISH, SNAPSHOT_TOPIC


def test_media_from_other_nodes_land_in_the_report_and_nowhere_else(tmp_path):
    bus = InProcessBus(may_publish=MAY_PUBLISH)
    report = Report(tmp_path / "report")
    report.keep_media(bus)
    bus.view("robot").publish_media(SNAPSHOT_TOPIC, {"name": "01_pink_bar_dropped_head.png"}, b"\x89PNG head")
    bus.view("dialogue").publish_media(AUDIO_TOPIC, {"path": "audio/prompts/001.wav"}, b"RIFF prompt")
    (report.path / "audio/answers/002.wav").write_bytes(b"RIFF the dialogue's own")
    bus.view("dialogue").publish_media(AUDIO_TOPIC, {"path": "audio/answers/002.wav"}, b"RIFF sent again")
    for bad in ("../outside.wav", str(tmp_path / "absolute.wav"), "summary.json"):  # red if _keep stops checking the path
        bus.view("dialogue").publish_media(AUDIO_TOPIC, {"path": bad}, b"RIFF hostile")
    bus.spin()
    assert (report.path / "snapshots/01_pink_bar_dropped_head.png").read_bytes() == b"\x89PNG head"
    assert (report.path / "audio/prompts/001.wav").read_bytes() == b"RIFF prompt"
    assert (report.path / "audio/answers/002.wav").read_bytes() == b"RIFF the dialogue's own"  # never overwritten
    assert not (tmp_path / "outside.wav").exists() and not (tmp_path / "absolute.wav").exists()
    assert not (report.path / "summary.json").exists()
    assert bus.messages == []  # media never enter the record
