"""Task-oriented planning, the study's contribution: subdivided tasks through intermediate
configurations (:mod:`~workbench.tasks.subdivided`), goal sets with RDTPRM
(:mod:`workbench.planning.planners.rdtprm`), stored roadmaps of the invariant scene
(:mod:`~workbench.tasks.roadmaps`) and the study's experiments (:mod:`~workbench.tasks.experiments`).
See docs/task_planning.md."""
