"""Task-oriented planning, the study's contribution: subdivided tasks through intermediate
configurations (:mod:`~workbench.tasks.subdivided`; the chain is planned by
:mod:`workbench.scenes.segments`), goal sets with RDTPRM
(:mod:`workbench.planning.planners.rdtprm`) and stored roadmaps of the invariant scene
(:mod:`~workbench.tasks.roadmaps`, run as jobs by :mod:`~workbench.tasks.jobs`); the study's
experiments are in :mod:`workbench.studies.experiments`. See docs/task_planning.md."""

ROADMAP_FILE = "roadmap.npz"  # a roadmap job's artefact, which plan jobs may name
