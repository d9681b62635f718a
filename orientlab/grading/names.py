"""Which submitted file is which notebook, under the names browsers, JupyterLab and LMSs give them.

A student downloads ``06-unit-quaternions.ipynb`` twice and uploads ``06-unit-quaternions
(1).ipynb``; JupyterLab's Duplicate makes ``06-unit-quaternions-Copy1.ipynb``; Windows makes
``06-unit-quaternions - Copy.ipynb``; some type ``06_Unit_Quaternions.ipynb``.  All of them are
that notebook.  An ``.html``, ``.pdf`` or ``.py`` of the same name is an export, not the notebook,
and is named as such, so the student learns what to upload instead of reading "missing".

:func:`find` applies these rules to one student's folder; ``orientlab grade`` (each student
folder) and the Gradescope bundle (``/autograder/submission``) both use it, so a student reads the
same words about their files wherever they are graded.
"""

from __future__ import annotations

import os
import re
import unicodedata
from dataclasses import dataclass, field
from pathlib import Path

#: Folders searched below a student's folder (an uploaded zip or a download may nest notebooks).
MAX_DEPTH = 3

#: Suffixes a copy of a file gets: " (1)", "-Copy1", " - Copy", " copy 2".
_COPY = re.compile(r"(?:\s*\(\d+\)|\s*-?\s*copy\s*\d*(?:\s*\(\d+\))?)+$", re.IGNORECASE)


def _key(stem: str) -> str:
    return re.sub(r"[\s_-]+", "-", stem.strip().lower())


def notebook_of(filename: str, names) -> str | None:
    """The notebook of ``names`` that ``filename`` is (a copy of), or None.

    >>> notebook_of("06-unit-quaternions (1).ipynb", ["06-unit-quaternions"])
    '06-unit-quaternions'
    >>> notebook_of("06_Unit_Quaternions-Copy1.ipynb", ["06-unit-quaternions"]) is not None
    True
    >>> notebook_of("06-unit-quaternions.html", ["06-unit-quaternions"]) is None
    True
    """
    if not filename.lower().endswith(".ipynb"):
        return None
    key = _key(_COPY.sub("", filename[: -len(".ipynb")]))
    return next((n for n in names if _key(n) == key), None)


def export_of(filename: str, names) -> str | None:
    """The notebook of ``names`` that ``filename`` is an export of (``.html``, ``.pdf``, ``.py``,
    ``.md``, ``.txt``), or None."""
    stem, dot, ext = filename.rpartition(".")
    if not dot or ext.lower() not in ("html", "htm", "pdf", "py", "md", "txt"):
        return None
    return notebook_of(stem + ".ipynb", names)


def shown(name: str) -> str:
    r"""A folder or file name as text: what is not UTF-8 escaped (``caf\xe9`` for the Latin-1
    bytes of "café"), so any byte sequence can be graded, stored and shown.

    >>> shown("caf\udce9")
    'caf\\xe9'
    >>> shown("café")
    'café'
    """
    return os.fsencode(name).decode("utf-8", "backslashreplace")


def reads_as(name: str) -> str:
    """What a name looks like to a person: Unicode-normalised (NFKC: "é" one code point or two),
    case and runs of white space (newlines included) folded."""
    return " ".join(unicodedata.normalize("NFKC", name).split()).casefold()


def alike(names) -> list[list[str]]:
    """The groups of two or more ``names`` that read the same (:func:`reads_as`), sorted.

    >>> alike(["Ann", "ann", "Bob", "bo\\nb"])
    [['Ann', 'ann']]
    """
    groups: dict[str, list[str]] = {}
    for n in names:
        groups.setdefault(reads_as(n), []).append(n)
    return sorted(sorted(g) for g in groups.values() if len(g) > 1)


def _shown_path(path: Path, top: Path) -> str:
    return shown(path.relative_to(top).as_posix())[:100]


def _age(path: Path, notebook: str) -> tuple:
    """Sort key of the files that are ``notebook``, newest first: modification time (of the entry
    itself, no link followed), then the notebook's own name, then the shallower path."""
    try:
        mtime = path.lstat().st_mtime
    except OSError:
        mtime = 0.0
    return (-mtime, path.name != f"{notebook}.ipynb", len(path.parts), path.as_posix())


@dataclass
class Found:
    """What one student's folder holds for an assignment of the notebooks ``names``."""

    top: Path
    names: list[str]
    #: notebook -> every file that is it (under its own name or a copy's), newest first
    copies: dict[str, list[Path]] = field(default_factory=dict)
    #: notebook -> its exports (.html, .pdf, ...) found, as paths relative to ``top``
    exports: dict[str, list[str]] = field(default_factory=dict)
    #: files that are no notebook of the assignment, relative to ``top``
    ignored: list[str] = field(default_factory=list)

    def chosen(self, notebook: str) -> Path | None:
        """The file graded as ``notebook``: the newest of its copies, None if there is none."""
        paths = self.copies.get(notebook)
        return paths[0] if paths else None

    def notes(self, notebook: str) -> list[str]:
        """What the student is told about the file graded as ``notebook`` (or its absence)."""
        paths = self.copies.get(notebook, [])
        shown_ = [_shown_path(p, self.top) for p in paths]
        if len(paths) > 1:
            return [f"{notebook}: {len(paths)} copies were uploaded ({', '.join(shown_)}); graded "
                    f"the newest, {shown_[0]}"]
        if paths:
            return [] if shown_[0] == f"{notebook}.ipynb" else [f"graded {shown_[0]} as {notebook}.ipynb"]
        if notebook in self.exports:
            return [f"{notebook}: only {', '.join(self.exports[notebook])} was uploaded, an export, "
                    f"not the notebook; upload {notebook}.ipynb (JupyterLab: File > Download)"]
        return [f"{notebook}.ipynb was not uploaded"]

    def ignored_note(self) -> list[str]:
        """The files that were not graded, if any, in one line."""
        if not self.ignored:
            return []
        return [f"ignored (not a notebook of this assignment): {', '.join(self.ignored[:20])}"
                + (f" and {len(self.ignored) - 20} more" if len(self.ignored) > 20 else "")]

    def all_notes(self) -> list[str]:
        """Every note, the notebooks' in assignment order, then what was ignored."""
        return [n for nb in self.names for n in self.notes(nb)] + self.ignored_note()


def find(top: Path, names) -> Found:
    """What ``top`` (one student's files) holds for the notebooks ``names``: nothing followed, at
    most :data:`MAX_DEPTH` folders down, folders whose names start with a dot skipped.

    A file is a notebook under any name a copy of it gets (:func:`notebook_of`); an assignment of
    one notebook takes any ``.ipynb`` when none has its name; of several copies the newest is
    graded (the notes say which); an export without the notebook is named as such."""
    top = Path(top)
    found = Found(top=top, names=list(names))
    lone: list[Path] = []
    for folder, dirs, files in os.walk(top, followlinks=False):
        depth = len(Path(folder).relative_to(top).parts)
        dirs[:] = sorted(d for d in dirs if not d.startswith(".") and depth < MAX_DEPTH)
        for name in sorted(files):
            path = Path(folder) / name
            nb = notebook_of(name, found.names)
            if nb is not None:
                found.copies.setdefault(nb, []).append(path)
            elif export_of(name, found.names):
                found.exports.setdefault(export_of(name, found.names), []).append(_shown_path(path, top))
            elif name.lower().endswith(".ipynb"):
                lone.append(path)
            else:
                found.ignored.append(_shown_path(path, top))
    if len(found.names) == 1 and not found.copies and lone:    # one notebook asked for: any name
        found.copies[found.names[0]] = lone
    else:
        found.ignored = sorted(found.ignored + [_shown_path(p, top) for p in lone])
    for nb, paths in found.copies.items():
        paths.sort(key=lambda p, nb=nb: _age(p, nb))
    return found
