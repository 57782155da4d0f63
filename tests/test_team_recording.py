"""The recording of a team run: claims, robot-robot turns and each robot's frames (no simulator)."""

import numpy as np

from hrc.recording.recorder import RunRecorder
from hrc.recording.recorder import BoxPose


def test_claims_robot_turns_and_a_second_robot_are_recorded(tmp_path):
    """Breaks if RunRecorder.log_message drops claims/ messages or robot-robot turns, or log_robot
    writes a second robot over the first."""
    recorder = RunRecorder(tmp_path / "run.rrd")
    recorder.log_message("claims/granted", {"node": "purple_top", "robot": "B", "bid": 0.83})
    recorder.log_message("claims/released", {"node": "purple_top", "robot": "B", "why": "done"})
    recorder.log_message("dialogue/turn", {"object": "pink_bar", "issue": "dropped", "from": "A", "to": "B",
                                           "robot": "Robot B, I dropped the pink bar.", "heard": "no",
                                           "decoded": "the pink bar is beyond my reach", "confidence": 1.0})
    gripper = BoxPose((0.0, 0.0, 1.0), (0, 0, 0, 1), (0.1, 0.1, 0.1), (0.5, 0.5, 0.5), "gripper")
    for robot in ("robot", "robot_B"):
        recorder.log_robot(np.zeros((3, 3)), np.tile(np.eye(3), (3, 1, 1)), [-1, 0, 1], gripper, robot)
    assert recorder.counts["claims"] == 2 and recorder.counts["turns"] == 1
    assert recorder._frame_colours_logged == {"robot", "robot_B"}
    recorder.close()
    assert (tmp_path / "run.rrd").stat().st_size > 0
