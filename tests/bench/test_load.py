"""The HTTP load test (workbench/bench/load.py) on a lab server, small: users' jobs all finish,
none is lost, and no user reads another's job or sees it listed; on worker processes and on a
local Ray instance."""

from __future__ import annotations

import pytest

from workbench.bench.load import format_load_report, run_load_test


@pytest.mark.parametrize("backend", ["processes", "ray"])
def test_users_jobs_on_both_backends_finish_without_leaks(backend, tmp_path):
    report = run_load_test(jobs=24, clients=6, readers=2, time_limit=0.5, workers=1, users=4, backend=backend,
                           data_dir=tmp_path, timeout=240.0)
    assert report["ok"], format_load_report(report)
    assert report["job_states"] == {"succeeded": 24} and report["lost_count"] == 0
    assert report["leak_count"] == 0 and report["users"] == 4 and report["backend"] == backend
