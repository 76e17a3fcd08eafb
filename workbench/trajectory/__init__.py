"""Time-parameterised trajectories from validated paths: joint velocity, acceleration and
(optionally) jerk limits, TOPP-RA and Ruckig, corner blends checked like the planner's lines,
samples and their export formats. See docs/trajectories.md.

:mod:`~workbench.trajectory.parameterize` is the entry (``parameterize_plan(result, world,
settings)``); :mod:`~workbench.trajectory.settings`, :mod:`~workbench.trajectory.samples` and
:mod:`~workbench.trajectory.formats` import neither toppra nor the geometry stack, so the server
checks settings and serves stored trajectories without them."""
