"""Progress bars on stderr: every step seen where the steps are few, nothing for JSON."""

from workbench import terminal


def test_a_bar_of_few_steps_shows_every_step(capsys):
    with terminal.progress_bar(3, "work", "case", every=True) as report:
        for done, name in enumerate(("first", "second", "third")):
            report(done, note=name)
        report(3)
    err = capsys.readouterr().err
    assert all(f"work: {name}" in err for name in ("first", "second", "third"))


def test_a_quiet_bar_prints_nothing(capsys):
    with terminal.progress_bar(3, "work", quiet=True) as report:
        report(1, note="first")
    assert capsys.readouterr().err == ""
