"""The Python API reference (the Doxygen counterpart): help() on every class says what it is, what each
method does, what each of its arguments is, and what each attribute holds."""
import inspect
import re

import mcts_gait as mg

SIGNATURE = re.compile(r"^(\d+\. )?\w+\(.*\)( -> .*)?$")


def public_classes():
    return [(n, getattr(mg, n)) for n in mg.__all__ if inspect.isclass(getattr(mg, n))]


def argument_names(inner):
    """The names in a pybind11 signature's argument list ("a: int, b: List[Tuple[int, float]] = ..."): each
    top-level comma-separated part up to its colon."""
    parts, depth, current = [], 0, ""
    for ch in inner:
        depth += ch in "[(" and 1 or 0
        depth -= ch in "])" and 1 or 0
        if ch == "," and depth == 0:
            parts.append(current)
            current = ""
        else:
            current += ch
    parts.append(current)
    return [p.strip().lstrip("*").split(":")[0].strip() for p in parts if p.strip()]


def undocumented_arguments(qualname, fn):
    """What pybind11's docstring leaves unsaid: no text beyond the signatures, or an argument never named."""
    lines = (fn.__doc__ or "").strip().splitlines()
    signatures = [l.strip() for l in lines if SIGNATURE.match(l.strip())]
    text = "\n".join(l for l in lines if l.strip() not in signatures)
    problems = [] if text.strip() else [f"{qualname}: no description"]
    for sig in signatures:
        for arg in argument_names(sig[sig.index("(") + 1: sig.rindex(")")]):
            if arg not in ("self", "args", "kwargs") and not re.search(rf"\b{re.escape(arg)}\b", text):
                problems.append(f"{qualname}: argument '{arg}' is not described")
    return problems


def test_every_class_says_what_it_is():
    assert not [n for n, c in public_classes() if not (c.__doc__ or "").strip()]


def test_every_method_and_function_describes_its_arguments():
    problems = []
    for name, cls in public_classes():
        if issubclass(cls, BaseException) or hasattr(cls, "__members__"):  # exceptions, enums: pybind11's own
            continue
        for attr, value in vars(cls).items():
            if attr.startswith("_") and attr != "__init__":
                continue
            if type(value).__name__ not in ("instancemethod", "builtin_function_or_method", "staticmethod"):
                continue
            fn = getattr(cls, attr)
            if attr == "__init__" and "No constructor defined" in (fn.__doc__ or ""):
                continue  # made by the library, not by the caller
            problems += undocumented_arguments(f"{name}.{attr}", fn)
    for name in mg.__all__:
        obj = getattr(mg, name)
        if inspect.isbuiltin(obj):
            problems += undocumented_arguments(name, obj)
    assert not problems, "\n".join(problems)


def test_every_attribute_says_what_it_holds():
    missing = []
    for name, cls in public_classes():
        if hasattr(cls, "__members__"):
            continue
        for attr, value in vars(cls).items():
            if isinstance(value, property) and not attr.startswith("_") and not (value.__doc__ or "").strip():
                missing.append(f"{name}.{attr}")
    assert not missing, missing


def test_enum_members_are_described():
    for name, cls in public_classes():
        if hasattr(cls, "__members__"):
            doc = cls.__doc__ or ""
            for member in cls.__members__:
                assert re.search(rf"{member} :\s*\S", doc), f"{name}.{member} has no description"


def test_help_on_the_controller_names_its_arguments():
    text = mg.Controller.__init__.__doc__ + mg.Controller.update.__doc__
    for word in ("robot", "settings", "gait", "measurement", "GaitSource", "shape (legs, 3)"):
        assert word in text
