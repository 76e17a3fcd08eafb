"""One router per resource: robots, scenes, jobs, health."""
