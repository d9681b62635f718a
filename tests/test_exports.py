"""The exports are registered by name: `orientlab grade` and `orientlab report` write them through
the registry, so a new export is one function and its name."""

from __future__ import annotations

from dataclasses import fields

import pytest

from orientlab.grading import exports, gradebook, lms, report
from orientlab.grading.options import GradeOptions, GradingError


def _gradebook(path):
    conn = gradebook.connect(path)
    gradebook.record(conn, student="ann", notebook="02-principal-rotations", path=None, sha256="x",
                     status="graded", reason="", results=[
                         {"exercise_id": "principal.rot_x", "score": 1.0, "max_score": 1.0,
                          "status": "correct", "message": "right", "diagnosis": None}])
    return conn


def test_every_export_has_a_name_and_the_graders_are_named_by_their_option():
    assert list(exports.EXPORTS) == ["csv", "feedback", "gradescope", "canvas", "moodle"]
    assert exports.EXPORTS["csv"] is exports.export_csv and exports.EXPORTS["canvas"] is lms.export_canvas
    assert {"csv", "feedback", "gradescope"} <= {f.name for f in fields(GradeOptions)}


def test_grading_writes_the_exports_its_options_give_a_path_and_no_other(tmp_path):
    conn = _gradebook(tmp_path / "g.sqlite")
    options = GradeOptions(csv=str(tmp_path / "g.csv"), feedback=None,
                           gradescope=str(tmp_path / "results.json"))
    assert exports.export_all(conn, options) == ["csv", "gradescope"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.csv", "g.sqlite", "g.sqlite-shm",
                                                          "g.sqlite-wal", "results.json"]
    assert (tmp_path / "g.csv").read_text().startswith("student,")
    exports.export_all(conn, options.but(feedback=str(tmp_path / "fb"), gradescope=None))
    assert [p.name for p in (tmp_path / "fb").iterdir()] == ["ann.md"]


def test_an_export_is_found_by_its_name_and_a_name_is_registered_once(tmp_path, monkeypatch):
    monkeypatch.setattr(exports, "EXPORTS", dict(exports.EXPORTS))
    seen = []

    @exports.exporter("roster")
    def roster(conn, path, **options):
        seen.append((path, options))

    exports.export("roster", None, tmp_path / "r.txt", header=False)
    assert seen == [(tmp_path / "r.txt", {"header": False})]
    with pytest.raises(ValueError, match="'roster' is registered already"):
        exports.exporter("roster")(roster)
    with pytest.raises(GradingError, match="unknown export 'rooster'; the exports are canvas, csv"):
        exports.export("rooster", None, tmp_path / "r.txt")


def test_the_report_writes_the_lms_files_through_the_registry(tmp_path, monkeypatch):
    _gradebook(tmp_path / "g.sqlite").close()
    seen = {}
    for name in lms.FILES:
        monkeypatch.setitem(exports.EXPORTS, name, lambda conn, path, name=name, **options:
                            seen.update({name: (path, options)}) or path.write_text(name))
    written = report.main(db=tmp_path / "g.sqlite", out=tmp_path / "r", assignment="HW 1")
    assert seen == {"canvas": (tmp_path / "r" / "lms-canvas.csv", {"assignment": "HW 1"}),
                    "moodle": (tmp_path / "r" / "lms-moodle.csv", {"assignment": "HW 1"})}
    assert written[-2:] == [tmp_path / "r" / "lms-canvas.csv", tmp_path / "r" / "lms-moodle.csv"]
