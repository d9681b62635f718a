"""The CLI is a thin layer: flags reach the right keyword arguments; errors exit 2 with a message."""

import argparse
import os
import subprocess
import sys
from dataclasses import fields

import pytest

from orientlab.grading import cli, grade, release
from orientlab.grading.options import DEFAULTS, GradeOptions, help_text


def test_grade_flags_reach_main(monkeypatch):
    seen = {}
    monkeypatch.setattr(grade, "main", lambda **kw: seen.update(kw) or
                        {"graded": 0, "skipped": 0, "problems": 0})
    rc = cli.main(["grade", "subs", "--db", "x.sqlite", "--csv", "x.csv", "--feedback", "fb",
                   "--gradescope", "r.json", "--jobs", "3", "--cell-timeout", "5", "--timeout", "50",
                   "--memory", "999", "--force", "--secret", "s.key", "--no-sandbox", "--run-as", "65534",
                   "--notebooks", "02-principal-rotations, 04-euler-angles.ipynb", "-vv"])
    assert rc == 0
    assert seen == {"submissions": "subs", "db": "x.sqlite", "csv": "x.csv", "feedback": "fb",
                    "gradescope": "r.json", "jobs": 3, "cell_timeout": 5.0, "timeout": 50.0,
                    "memory": 999, "force": True, "secret": "s.key", "sandbox": False,
                    "only": ["02-principal-rotations", "04-euler-angles"], "run_as": 65534, "verbose": 2}
    cli.main(["grade", "subs", "--verbose"])
    assert seen["verbose"] == 1


def test_grade_defaults_are_the_library_defaults(monkeypatch):
    seen = {}
    monkeypatch.setattr(grade, "main", lambda **kw: seen.update(kw) or
                        {"graded": 0, "skipped": 0, "problems": 0})
    cli.main(["grade", "subs"])
    assert {k: seen[k] for k in DEFAULTS} == DEFAULTS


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


def test_report_and_gradescope_flags_reach_their_functions(monkeypatch, tmp_path):
    from orientlab.grading import gradescope, report

    seen = {}
    monkeypatch.setattr(report, "main", lambda **kw: seen.update(kw) or [tmp_path / "i", tmp_path / "s"])
    assert cli.main(["report", "--db", "g.sqlite", "--out", "r", "--anonymous", "--secret", "k"]) == 0
    assert seen == {"db": "g.sqlite", "out": "r", "anonymous": True, "secret": "k"}
    cli.main(["report"])
    assert seen == {"db": report.DEFAULT_DB, "out": report.DEFAULT_OUT, "anonymous": False,
                    "secret": DEFAULTS["secret"]}
    monkeypatch.setattr(gradescope, "build", lambda **kw: seen.update(kw) or tmp_path / "a.zip")
    seen.clear()
    assert cli.main(["gradescope", "--out", "a.zip", "--secret", "k", "--notebooks", "04-euler-angles",
                     "--timeout", "100", "--deadline", "300"]) == 0
    assert seen == {"out": "a.zip", "secret": "k", "notebooks": ["04-euler-angles"],
                    "cell_timeout": DEFAULTS["cell_timeout"], "timeout": 100.0,
                    "memory": DEFAULTS["memory"], "deadline": 300.0}


def test_report_without_a_gradebook_exits_2_saying_what_to_run(tmp_path, capsys):
    assert cli.main(["report", "--db", str(tmp_path / "none.sqlite")]) == 2
    err = capsys.readouterr().err
    assert "no gradebook at" in err and "orientlab grade" in err


def test_grade_refuses_an_unknown_notebook_name(tmp_path, capsys):
    (tmp_path / "subs").mkdir()
    assert cli.main(["grade", str(tmp_path / "subs"), "--notebooks", "04-euler", "--no-sandbox",
                     "--db", str(tmp_path / "g.sqlite"), "--csv", str(tmp_path / "g.csv")]) == 2
    assert "unknown notebook 04-euler" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["grade", "release", "report", "gradescope"])
def test_help_says_what_it_does(command):
    out = subprocess.run([sys.executable, "-m", "orientlab", command, "--help"],
                         capture_output=True, text=True, check=True).stdout
    words = {"grade": ["--cell-timeout", "--memory", "--gradescope", "Exit status", "notes"],
             "release": ["BEGIN SOLUTION", "HIDDEN TESTS", "--out"],
             "report": ["--anonymous", "most frequent first", "summary.md"],
             "gradescope": ["setup.sh", "run_autograder", "results.json", "secret"]}[command]
    for w in words:
        assert w in out


def _grade_parser() -> argparse.ArgumentParser:
    sub = next(a for a in cli.build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices["grade"]


def test_every_grade_option_is_a_field_with_its_help_and_every_field_an_option():
    """The help is written once, on the field: the grade command's options are the fields."""
    options = {a.dest: a for a in _grade_parser()._actions if a.option_strings and a.dest != "help"}
    assert set(options) == {f.name for f in fields(GradeOptions)}
    for f in fields(GradeOptions):
        assert options[f.name].help == help_text(f) and f.metadata["help"]
        assert options[f.name].default == f.default
    out = subprocess.run([sys.executable, "-m", "orientlab", "grade", "--help"], capture_output=True,
                         text=True, check=True, env={**os.environ, "COLUMNS": "1000"}).stdout
    shown = " ".join(out.split())
    for f in fields(GradeOptions):
        a = options[f.name]
        value = [a.metavar or f.name.upper()] if a.nargs != 0 else []
        flag = " ".join([", ".join(a.option_strings), *value])
        assert f"{flag} {help_text(f)}" in shown
