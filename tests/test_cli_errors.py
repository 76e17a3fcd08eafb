"""Rough edges of the command line: bad numbers and unwritable outputs give one line of error
and exit code 1 or 2, never a traceback."""

from __future__ import annotations

import pytest

from workbench.cli import EXIT_ERROR, main


@pytest.mark.parametrize("argv, message", [
    (["bench", "kr16_cell_pillar", "--workers", "0"], "'0' is not a positive whole number"),
    (["bench", "kr16_cell_pillar", "--runs", "-3"], "'-3' is not a positive whole number"),
    (["serve", "--port", "99999"], "'99999' is not a port number"),
])
def test_bad_numbers_are_usage_errors(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2 and message in capsys.readouterr().err


def test_an_unwritable_output_is_one_line(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    code = main(["bench", "kr16_cell_pillar", "--runs", "1", "--time-limit", "0.5", "--workers", "1",
                 "--output", str(blocker / "results"), "--json"])
    err = capsys.readouterr().err
    assert code == EXIT_ERROR and err.startswith("error: ") and "Traceback" not in err
