"""Submission checks the job kinds share: a time limit within the server's, active joints the
scene's robot has."""

from __future__ import annotations

from workbench.scenes.schema import Scene
from workbench.server.jobs import JobRequestError
from workbench.server.limits import Limits


def check_time_limit(seconds: float, limits: Limits, field: str, what: str = "") -> None:
    """Raise :class:`JobRequestError` naming ``field`` if ``seconds`` exceed the server's limit."""
    if seconds > limits.max_time_limit_s:
        raise JobRequestError(f"{field}: {seconds:g} s{what} exceeds this server's limit "
                              f"max_time_limit_s={limits.max_time_limit_s:g}")


def check_active_joints(scene: Scene, active: list[str] | str | None, field: str = "params.active_joints") -> None:
    """Raise :class:`JobRequestError` naming ``field`` unless the robot has these joints or group."""
    if active is None:
        return
    from workbench.scenes.world import robot_of

    try:
        robot_of(scene).indices(active)
    except ValueError as error:
        raise JobRequestError(f"{field}: {error}") from None
