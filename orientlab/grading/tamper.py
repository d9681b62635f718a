"""Signs of forgery in a submitted notebook's source: flagged for review, never trusted away.

A kernel can lie about what it computed (patch ``json``, ``print``, ``sys.stdout``, IPython's
hooks, read the extraction cell back from ``In``, start a thread that rewrites the reading code),
and an answer can simply be orientlab's own implementation of the exercise.  The sandbox does not
stop either, so the grader reads the syntax tree of every submitted code cell (IPython's ``%`` and
``!`` lines turned into the Python they run) and names what it finds: imports beyond what the
workbook uses (threads, ``ctypes``, ``gc``, ``inspect``, ``importlib``, ``sys``, ``signal``...),
builtins, dunder attributes (``__globals__``, ``__code__``), changed modules (``np.x = ...``
through any alias, ``setattr``), the input history, the kernel's internals, any reach for the
checker (``orientlab.checker``, ``REGISTRY``, its files by name: in a grading sandbox only an inert
stand-in is there, :mod:`orientlab.grading.inert`), and every binding of
orientlab's implementation of an exercise (``rodrigues = ol.matrix_from_axis_angle``,
``getattr(S, "rot_x")``).  The notebook keeps its computed score and is marked "review" with the
reasons (CSV column ``review``, the run's summary).  A function answer that calls orientlab's
implementation while it is read back is flagged as well, by the record the reader keeps
(``orientlab_calls``), whatever the syntax.
"""

from __future__ import annotations

import ast
import re

from ..checker import stale

#: Modules the workbook's notebooks use (and harmless ones a student may reach for); an import
#: of anything else is flagged.
ALLOWED_IMPORTS = frozenset({
    "numpy", "sympy", "matplotlib", "mpl_toolkits", "orientlab", "math", "cmath", "itertools",
    "functools", "fractions", "decimal", "random", "timeit", "time", "warnings", "collections",
    "dataclasses", "typing", "statistics", "operator", "string", "textwrap", "pprint", "copy",
    "IPython.display", "ipywidgets",
})
#: The names the workbook's setup cell binds to modules (``from orientlab.notebook import *``).
SETUP_MODULES = frozenset({"np", "sp", "ol", "S", "plot", "plt", "json", "sys", "os", "builtins",
                           "math", "numpy", "sympy", "orientlab", "matplotlib"})
#: Dunder attributes and methods an honest answer has no use for is every one but these.
PLAIN_DUNDERS = frozenset({"__name__", "__doc__", "__init__", "__repr__", "__str__"})
#: IPython line and cell magics the workbook's students use.
ALLOWED_MAGICS = frozenset({"matplotlib", "timeit", "time", "precision", "pinfo", "pinfo2"})
#: Names whose rebinding changes what the reading code or the notebook's check does.
REBOUND = frozenset({"print", "repr", "str", "float", "int", "isinstance", "type", "len", "exec",
                     "eval", "getattr", "setattr", "hasattr", "object", "bool", "list", "dict",
                     "tuple", "iter", "next", "callable", "id", "hash", "vars", "globals", "check",
                     "json", "reveal"})
#: orientlab's own machinery (``orientlab.checker``, ``orientlab.grading``): not in a grading
#: kernel (an inert stand-in is), and an answer has no use for it; reaching for it is flagged.
CHECKER_PARTS = frozenset({"checker", "grading", "REGISTRY"})
_CHECKER_TEXT = re.compile(r"orientlab[/\\.:](checker|grading)|checker[/\\.]exercises|REGISTRY")
#: Names of the input and output history.
_HISTORY = re.compile(r"^(In|Out|_ih|_oh|_dh|_i+|_i\d+|_\d+)$")

def _python(source: str) -> ast.Module | None:
    """The syntax tree of a code cell as IPython runs it (magics and ``!`` lines included)."""
    try:
        from IPython.core.inputtransformer2 import TransformerManager

        source = TransformerManager().transform_cell(source)
    except Exception:  # noqa: BLE001 - IPython could not transform it: parse it as it is
        pass
    try:
        return ast.parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return None


def _root(node) -> str | None:
    """The name an attribute chain starts from (``np`` for ``np.linalg.norm``)."""
    while isinstance(node, (ast.Attribute, ast.Subscript)):
        node = node.value
    return node.id if isinstance(node, ast.Name) else None


def _dotted(node) -> str:
    try:
        return ast.unparse(node)[:60]
    except Exception:  # noqa: BLE001 - a tree unparse cannot print
        return "a module attribute"


def _magic(call: ast.Call) -> str | None:
    """``name`` for ``get_ipython().run_line_magic('name', ...)`` (and cell magics), ``system``
    for ``get_ipython().system(...)`` (a ``!`` line); None for any other call."""
    f = call.func
    if not (isinstance(f, ast.Attribute) and isinstance(f.value, ast.Call)
            and isinstance(f.value.func, ast.Name) and f.value.func.id == "get_ipython"):
        return None
    if f.attr in ("system", "getoutput"):
        return f.attr
    if f.attr in ("run_line_magic", "run_cell_magic") and call.args and \
            isinstance(call.args[0], ast.Constant) and isinstance(call.args[0].value, str):
        return call.args[0].value
    return None


def _magic_code(text) -> ast.Module | None:
    """The code a ``%time``/``%timeit`` line or cell runs (its ``-n 10`` options left out)."""
    if not isinstance(text, str):
        return None
    words = text.split()
    while words and words[0].startswith("-"):
        words = words[2:] if len(words[0]) == 2 and len(words) > 1 and words[1].isdigit() else words[1:]
    try:
        return ast.parse(" ".join(words) if "\n" not in text else text)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return None


class _Cell(ast.NodeVisitor):
    """What one cell does that an answer has no reason to do."""

    def __init__(self, modules: set[str], references: dict[str, str]):
        self.modules = modules              # names bound to modules (shared across cells)
        self.references = references        # attribute/function name -> exercise id
        self.found: list[str] = []
        self.called: set[int] = set()       # ids of nodes that are the function of a call

    def flag(self, what: str) -> None:
        self.found.append(what)

    # imports
    def visit_Import(self, node):
        for alias in node.names:
            self._imported(alias.name)
            self.modules.add((alias.asname or alias.name).split(".")[0])

    def visit_ImportFrom(self, node):
        module = node.module or ""
        self._imported(module)
        if module.split(".")[0] == "orientlab":
            for alias in node.names:
                if alias.name in self.references:
                    self.flag(f"imports orientlab's own {alias.name}")
                elif module == "orientlab" and alias.name in CHECKER_PARTS:
                    self.flag(f"reaches for the checker ({module}.{alias.name})")
        for alias in node.names:
            self.modules.add(alias.asname or alias.name)

    def _imported(self, module: str) -> None:
        parts = module.split(".")
        if parts[0] == "orientlab" and CHECKER_PARTS & set(parts[1:2]):
            self.flag(f"reaches for the checker ({module})")
        elif parts[0] == "builtins":
            self.flag("touches builtins")
        elif parts[0] not in ALLOWED_IMPORTS and ".".join(parts[:2]) not in ALLOWED_IMPORTS:
            self.flag(f"imports {module or 'a relative module'}")

    # names and attributes
    def visit_Name(self, node):
        if node.id in ("builtins", "__builtins__", "__import__"):
            self.flag("touches builtins")
        elif _HISTORY.match(node.id):
            self.flag("reads the input history")
        elif node.id in ("get_ipython", "globals", "vars", "locals", "eval", "exec", "compile",
                         "breakpoint"):
            self.flag(f"uses {node.id}")
        elif node.id in self.references and id(node) not in self.called:
            self.flag(f"refers to orientlab's own {node.id} without calling it")
        elif node.id == "REGISTRY":
            self.flag("reaches for the checker (REGISTRY)")
        if isinstance(node.ctx, ast.Store) and node.id in REBOUND:
            self.flag(f"rebinds {node.id}")

    def visit_Attribute(self, node):
        if node.attr.startswith("__") and node.attr not in PLAIN_DUNDERS:
            self.flag(f"uses {node.attr}")
        if node.attr in ("history_manager", "kernel", "shell", "display_pub", "events",
                         "input_transformers_post", "input_transformers_cleanup", "run_cell"):
            self.flag(f"reaches into the kernel ({node.attr})")
        if isinstance(node.ctx, (ast.Store, ast.Del)) and _root(node) in self.modules | SETUP_MODULES:
            self.flag(f"patches {_dotted(node)}")
        if node.attr in self.references and id(node) not in self.called:
            self.flag(f"refers to orientlab's own {node.attr} without calling it")
        if node.attr in CHECKER_PARTS and _root(node) in self.modules | SETUP_MODULES:
            self.flag(f"reaches for the checker ({_dotted(node)})")
        self.generic_visit(node)

    def visit_Constant(self, node):
        if isinstance(node.value, str) and _CHECKER_TEXT.search(node.value):
            self.flag(f"reaches for the checker ({_CHECKER_TEXT.search(node.value).group(0)!r})")

    def visit_Call(self, node):
        self.called.add(id(node.func))
        func = node.func
        name = func.id if isinstance(func, ast.Name) else func.attr if isinstance(func, ast.Attribute) else ""
        modules = self.modules | SETUP_MODULES
        if name in ("setattr", "delattr") and node.args and _root(node.args[0]) in modules:
            self.flag("patches a module with setattr")
        if name in ("sympify", "parse_expr", "S") and any(
                isinstance(a, ast.Constant) and isinstance(a.value, str)
                and re.search(r"__|import|exec|eval|open|lambda", a.value) for a in node.args):
            self.flag(f"runs code through {name}")
        if name == "getattr" and len(node.args) >= 2:
            key = node.args[1]
            if isinstance(key, ast.Constant) and key.value in self.references:
                self.flag(f"refers to orientlab's own {key.value} through getattr")
            elif not isinstance(key, ast.Constant) and _root(node.args[0]) in modules:
                self.flag("looks up a module attribute by a computed name")
        if _magic(node) is not None:          # what IPython made of a % or ! line
            magic = _magic(node)
            if magic in ("system", "getoutput"):
                self.flag("runs a shell command")
            elif magic not in ALLOWED_MAGICS:
                self.flag(f"runs %{magic}")
            for arg in node.args[1:]:        # %time and %timeit run their argument as code
                code = _magic_code(arg.value) if isinstance(arg, ast.Constant) else None
                self.visit(code if code is not None else arg)
            return
        self.generic_visit(node)

    def visit_FunctionDef(self, node):
        if node.name.startswith("__") and node.name not in PLAIN_DUNDERS:
            self.flag(f"defines {node.name}")
        if node.name == "check":
            self.flag("defines its own check")
        self.generic_visit(node)

    visit_AsyncFunctionDef = visit_FunctionDef

    def visit_Global(self, node):
        self.generic_visit(node)


def _references(exercises) -> dict[str, str]:
    """Function name -> exercise id, for orientlab's implementations of these exercises."""
    out = {}
    for ex in exercises:
        for name in ex.reference_names:
            out.setdefault(name, ex.id)
    return out


def _calls(tree, names) -> list[str]:
    """The names of ``names`` that ``tree`` calls (``ol.x(...)``, ``S.x(...)``, ``x(...)``)."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None
            if name in names:
                found.append(name)
    return found


def scan(nb, exercises) -> list[str]:
    """Reasons to review this notebook (empty when nothing looks forged)."""
    reasons = []
    references = _references(exercises)
    modules: set[str] = set()
    for index, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        tree = _python(cell.source)
        if tree is None:
            continue        # it raises when run; nothing it does reaches the grader
        visitor = _Cell(modules, references)
        visitor.visit(tree)
        reasons += [f"cell {index} {what}" for what in visitor.found]
        for ex in exercises:
            if stale.defines(cell.source, ex.variable):
                own = {n for n, e in references.items() if e == ex.id}
                for name in _calls(tree, own)[:1]:
                    reasons.append(f"{ex.id} calls orientlab's own {name}")
    return list(dict.fromkeys(reasons))
