"""What a time parameterisation is asked for: limits, scaling, blending, sample rate.

Pydantic only (no toppra, ruckig or geometry), so the server checks a plan job's
``trajectory`` parameters when it is submitted, in the process that never plans, and every
error names its field (``max_velocity_scaling_factor: Input should be less than or equal to 1``).
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, StrictBool

from workbench.model.joint_limits import MAX_LIMIT

Limit = Annotated[float, Field(gt=0, le=MAX_LIMIT, allow_inf_nan=False)]
JointLimitOverrides = dict[str, Limit] | None

MAX_SAMPLE_RATE_HZ = 10_000.0


class TrajectorySettings(BaseModel):
    """How a geometric path becomes a trajectory (docs/trajectories.md).

    The scaling factors are MoveIt's: the robot's velocity and acceleration limits are
    multiplied by them (jerk limits are not scaled, as in MoveIt's Ruckig smoothing).
    """

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)

    max_velocity_scaling_factor: float = Field(1.0, gt=0, le=1, description="in (0, 1]: share of the velocity limits")
    max_acceleration_scaling_factor: float = Field(1.0, gt=0, le=1,
                                                   description="in (0, 1]: share of the acceleration limits")
    sample_rate: float = Field(100.0, gt=0, le=MAX_SAMPLE_RATE_HZ, description="samples per second of the output")
    max_deviation: float = Field(0.05, ge=0, le=10.0, description=(
        "metres: how far a corner blend may pass from the corner, measured as the most any point of the robot "
        "is off its place at the corner (0: stop at every waypoint). Blends are validated with the planner's "
        "collision checker at its resolution and shrunk, or dropped, where they would collide"))
    jerk_limited: StrictBool = Field(False, description=(
        "limit jerk too (Ruckig): the robot's jerk limits, or jerk_limits; stops at every waypoint"))
    velocity_limits: JointLimitOverrides = Field(None, description="per joint, replacing the URDF's (rad/s, m/s)")
    acceleration_limits: JointLimitOverrides = Field(None, description="per joint, replacing the groups file's")
    jerk_limits: JointLimitOverrides = Field(None, description="per joint, replacing the groups file's; "
                                                                "giving any implies jerk_limited")

    @property
    def limits_jerk(self) -> bool:
        """Whether jerk is limited (asked for, or jerk limits given)."""
        return self.jerk_limited or bool(self.jerk_limits)
