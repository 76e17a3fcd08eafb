"""The 3D workbench in the browser (viser): scene editing, robot state, joint subsets,
planning with live tree growth, path playback, analyses and benchmarks. It calls only the
engine (:mod:`workbench.server.engine`); ``workbench serve`` starts it. See ``docs/gui.md``."""
