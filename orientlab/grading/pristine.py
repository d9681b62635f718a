"""Whether what the reading code relies on in a grading kernel is still what Python shipped.

Self-contained (the standard library only): its source runs in the kernel, loaded fresh for each
answer, and in the grader, which sends the fingerprints of its own, pristine objects.  A kernel
whose ``json.dumps``, ``print`` or ``numpy.asarray`` was replaced (by a thread, through an alias,
by any route the source scan did not see) gets its answers read as usual and flagged for review
with the names of what changed.
"""

#: ``module:attribute.path`` of every object the reading code and the printing of its result use.
WATCHED = (
    "json:dumps", "json:JSONEncoder.encode", "json:JSONEncoder.iterencode", "json:JSONEncoder.default",
    "json.encoder:c_make_encoder", "json.encoder:encode_basestring_ascii",
    "json.encoder:encode_basestring", "json.encoder:_make_iterencode",
    "builtins:print", "builtins:repr", "builtins:float", "builtins:isinstance", "builtins:type",
    "builtins:len", "builtins:str", "builtins:exec", "builtins:getattr", "builtins:callable",
    "builtins:list", "builtins:dict", "builtins:tuple", "builtins:__import__", "builtins:range",
    "os:fork", "os:write", "os:read", "os:pipe", "os:waitpid", "os:kill", "os:_exit",
    "numpy:asarray", "numpy:array", "numpy:isfinite", "numpy:ndarray.tolist",
    "traceback:extract_tb", "signal:setitimer", "signal:signal",
)


def _code_print(code) -> str:
    consts = [(_code_print(c) if hasattr(c, "co_code") else repr(c)) for c in code.co_consts]
    return f"{code.co_code.hex()}|{consts}|{code.co_names}"


def fingerprint(obj) -> str:
    """What identifies ``obj`` across processes of the same Python: a Python function by its
    code, anything else by its type and qualified name."""
    code = getattr(obj, "__code__", None)
    if code is not None:
        return "code:" + _code_print(code)
    kind = type(obj)
    return f"{kind.__module__}.{kind.__qualname__}:{getattr(obj, '__module__', '')}." \
           f"{getattr(obj, '__qualname__', '')}"


def _lookup(name: str):
    import sys

    module, _, path = name.partition(":")
    obj = sys.modules.get(module)
    if obj is None:
        return None
    for part in path.split("."):
        obj = obj.__dict__.get(part) if hasattr(obj, "__dict__") else None
        if obj is None:
            return None
    return obj


def fingerprints() -> dict:
    """name -> fingerprint of every :data:`WATCHED` object that is loaded here."""
    out = {}
    for name in WATCHED:
        obj = _lookup(name)
        if obj is not None:
            out[name] = fingerprint(obj)
    return out


def changed(expected: dict) -> list[str]:
    """The watched objects that differ from ``expected`` (the grader's fingerprints), and the
    modules whose ``sys.modules`` entry is no longer a module."""
    import sys

    here = fingerprints()
    out = [name for name, fp in expected.items() if name in here and here[name] != fp]
    for module in {name.partition(":")[0] for name in WATCHED}:
        if module in sys.modules and type(sys.modules[module]) is not type(sys):
            out.append(f"sys.modules[{module!r}]")
    return sorted(out)
