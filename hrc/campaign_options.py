"""The campaign's options as a schema: the bounds its flags parse with, and their reference.

``hrc campaign`` takes these as flags (each parsed by the ``argtype`` of
the same :class:`kit.schema.Bounds`), so the command line, the checks and
docs/formats.md state the same ranges.
"""

from __future__ import annotations

from pydantic import Field

from kit.schema import SEED, Bounds, Name, Schema

RUNS = Bounds(1, 10_000, whole=True)
JOBS = Bounds(1, 16, whole=True)
WALL_BOUND_S = Bounds(1.0, 86_400.0)


class CampaignOptions(Schema):
    """What `hrc campaign` draws and how it plays it (`--runs`, `--seed`, `--jobs`, `--wall-bound`, `--parts`, `--team`)."""

    runs: RUNS.typed(default=10, description="how many scenarios are drawn and played (`--runs`)")
    seed: SEED.typed(default=0, description="the draw's seed: run i depends only on (seed, i) (`--seed`)")
    jobs: JOBS.typed(default=1, description="runs at a time (`--jobs`; with `--ray` default the CPUs)")
    wall_bound_s: WALL_BOUND_S.typed(
        default=2000.0, description="wall-clock s a run may take before it is killed and counts as a hang (`--wall-bound`)")
    parts: list[Name] | None = Field(None, max_length=6, description="draw only these parts, the tree cut down to them "
                                     "(`--parts P,Q`; default all six)")
    team: bool = Field(False, description="two PR2s across the table (sim/scenes/eket_team.yaml), each fault met by the robot "
                       "on whose side its part lies (`--team`)")
