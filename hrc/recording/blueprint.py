"""The viewer's layout: cameras, the 3D scene, the task tree and the dialogue, all at once.

A newcomer opening a run should not have to drag panels around, so the
recording carries its own blueprint: the two cameras on the left, the 3D
scene in the middle, the tree's levels and its text panel next, the
dialogue and the fault log on the right, the time panel on simulated time.
"""

from __future__ import annotations

from . import rerun_module
from .recorder import SIM_TIMELINE


def run_blueprint():
    rerun_module()
    import rerun.blueprint as rrb

    cameras = rrb.Vertical(
        rrb.Spatial2DView(origin="world/head_camera", name="head camera"),
        rrb.Spatial2DView(origin="world/forearm_camera", name="forearm camera"),
        row_shares=[3, 2],
    )
    scene = rrb.Spatial3DView(origin="world", name="3D scene",
                              eye_controls=rrb.EyeControls3D(position=[-0.9, -1.1, 1.9], look_target=[0.6, -0.1, 0.6]))
    tree = rrb.Vertical(
        rrb.TextDocumentView(origin="tree/status", name="task tree"),
        rrb.TimeSeriesView(origin="tree/activation", name="activation level"),
        rrb.TimeSeriesView(origin="tree/potential", name="activation potential"),
        row_shares=[3, 2, 2],
    )
    talk = rrb.Vertical(
        rrb.TextLogView(origin="dialogue", name="dialogue", columns=_text_only()),
        rrb.TextLogView(origin="events", name="faults, resolutions, node events", columns=_text_only()),
        rrb.TimeSeriesView(origin="tree/state", name="leaf state (0 waiting, 1 running, 2 paused, 3 done, -1 given up)"),
    )
    return rrb.Blueprint(rrb.Horizontal(cameras, scene, tree, talk, column_shares=[2, 3, 2, 3]),
                         rrb.TimePanel(timeline=SIM_TIMELINE, state="collapsed"), collapse_panels=True)


def _text_only():
    """Simulated time and the text: the entity path and level would push the text out of a narrow panel."""
    import rerun.blueprint as rrb
    from rerun.blueprint.encodings import TextLogColumn

    return rrb.TextLogColumns(text_log_columns=[TextLogColumn("Body"), TextLogColumn("EntityPath", visible=False),
                                                TextLogColumn("LogLevel", visible=False)])
