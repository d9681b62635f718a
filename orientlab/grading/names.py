"""Which submitted file is which notebook, under the names browsers, JupyterLab and LMSs give them.

A student downloads ``06-unit-quaternions.ipynb`` twice and uploads ``06-unit-quaternions
(1).ipynb``; JupyterLab's Duplicate makes ``06-unit-quaternions-Copy1.ipynb``; Windows makes
``06-unit-quaternions - Copy.ipynb``; some type ``06_Unit_Quaternions.ipynb``.  All of them are
that notebook.  An ``.html``, ``.pdf`` or ``.py`` of the same name is an export, not the notebook,
and is named as such, so the student learns what to upload instead of reading "missing".
"""

from __future__ import annotations

import os
import re
import unicodedata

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
