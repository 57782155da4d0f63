"""The fault campaign for a team: the same draw, played by two PR2s across the table (``hrc campaign --team``).

A run of a team campaign is drawn as :class:`~hrc.campaign_draw.ScenarioDraw`
draws one (it depends only on (seed, index), and on ``--parts``), in the
team's scene (sim/scenes/eket_team.yaml), so each fault strikes the robot on
whose side its part lies: robot A's legs, pink bar and orange top, robot B's
yellow bar and purple top.  What differs from the one-robot draw:

- no part lies beyond every robot's reach: the purple top, beyond A's, is
  B's, so it faults only as any part may;
- no part is moved beyond reach (``unreachable``): a part in the middle of
  the table is beyond both robots, and which of them bids for it is a
  matter of centimetres, so the draw would not say which robot meets the
  fault; the team's own unreachable case is the purple top, which B takes;
- the purple top is not slid away (``missed``), as the orange top never is;
- each robot has a voice of its own, drawn from the robot's voices.

The judge also counts a part claimed by two robots at once
(``double_claims`` in the run's summary) as a failing run.
"""

from __future__ import annotations

from pathlib import Path

from .campaign_draw import PARTS, ROBOT_VOICES, Draw, ScenarioDraw
from .scenario import REPO

TEAM_SCENE = REPO / "sim" / "scenes" / "eket_team.yaml"


class TeamScenarioDraw(ScenarioDraw):
    scene = TEAM_SCENE
    always_unreachable = None

    def _allowed(self, part: str) -> list[str]:
        """As for one robot, but nothing moved beyond reach, and no top slid away (turned across the table, a top
        would have to slide along x, which the draw's missed spot does not do)."""
        return [kind for kind in super()._allowed(part)
                if kind != "unreachable" and not (kind == "missed" and part == "purple_top")]

    def _robot_voices(self) -> dict:
        other = str(self.rng.choice([v for v in ROBOT_VOICES if v != self.draw.robot_voice]))
        return {"robot_voices": {"A": self.draw.robot_voice, "B": other}}


def draw_team_scenario(seed: int, index: int, folder: Path, parts: tuple[str, ...] = PARTS) -> tuple[Path, Draw]:
    """Write run ``index`` of team campaign ``seed`` into ``folder``; its scenario file and what was drawn."""
    return TeamScenarioDraw(seed, index, folder, parts).write()
