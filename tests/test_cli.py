"""The CLI is a thin layer: flags reach the right keyword arguments; errors exit 2 with a message."""

import subprocess
import sys

import pytest

from orientlab.grading import cli, grade, release


def test_grade_flags_reach_main(monkeypatch):
    seen = {}
    monkeypatch.setattr(grade, "main", lambda **kw: seen.update(kw) or
                        {"graded": 0, "skipped": 0, "problems": 0})
    rc = cli.main(["grade", "subs", "--db", "x.sqlite", "--csv", "x.csv", "--feedback", "fb",
                   "--gradescope", "r.json", "--jobs", "3", "--cell-timeout", "5", "--timeout", "50",
                   "--memory", "999", "--force", "--secret", "s.key", "--no-sandbox"])
    assert rc == 0
    assert seen == {"submissions": "subs", "db": "x.sqlite", "csv": "x.csv", "feedback": "fb",
                    "gradescope": "r.json", "jobs": 3, "cell_timeout": 5.0, "timeout": 50.0,
                    "memory": 999, "force": True, "secret": "s.key", "sandbox": False}


def test_grade_defaults_are_the_library_defaults(monkeypatch):
    seen = {}
    monkeypatch.setattr(grade, "main", lambda **kw: seen.update(kw) or
                        {"graded": 0, "skipped": 0, "problems": 0})
    cli.main(["grade", "subs"])
    assert {k: seen[k] for k in grade.DEFAULTS} == grade.DEFAULTS


def test_release_flags_reach_main(monkeypatch):
    seen = {}
    monkeypatch.setattr(release, "main", lambda **kw: seen.update(kw) or [])
    assert cli.main(["release", "--source", "src", "--out", "rel"]) == 0
    assert seen == {"source": "src", "out": "rel"}
    cli.main(["release"])
    assert seen == {"source": release.DEFAULT_SOURCE, "out": release.DEFAULT_OUT}


def test_grader_error_exits_2_with_message(tmp_path, capsys):
    rc = cli.main(["grade", str(tmp_path / "missing")])
    assert rc == 2
    assert "orientlab grade: error:" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["grade", "release"])
def test_help_says_what_it_does(command):
    out = subprocess.run([sys.executable, "-m", "orientlab", command, "--help"],
                         capture_output=True, text=True, check=True).stdout
    words = {"grade": ["--cell-timeout", "--memory", "--gradescope", "Exit status", "notes"],
             "release": ["BEGIN SOLUTION", "HIDDEN TESTS", "--out"]}[command]
    for w in words:
        assert w in out
