#!/usr/bin/python3
"""Prints the granite Python module's API reference (docs/python.md, "API reference") from its
docstrings, as Markdown; with --check FILE, exits 1 when FILE's reference differs from it.

    PYTHONPATH=build/python /usr/bin/python3 scripts/python_reference.py [--check docs/python.md]
"""
import inspect
import sys

import granite

BEGIN, END = "<!-- python-api:begin -->", "<!-- python-api:end -->"


def doc(obj, indent=""):
    """The docstring; continuation lines indented by `indent` (inside a list item)."""
    text = (inspect.getdoc(obj) or "").strip()
    return text.replace("\n", "\n" + indent) if indent else text


def signature(name, f):
    try:
        text = f"{name}{inspect.signature(f)}"
        for first in ("self", "cls"):
            text = text.replace(f"({first}, ", "(").replace(f"({first})", "()")
        return text
    except (TypeError, ValueError):
        return f"{name}(...)"


def members(cls):
    """Public methods and properties in the order the class defines them (its own, not object's)."""
    seen = []
    for klass in reversed(cls.__mro__[:-1]):
        if klass.__module__.startswith("granite") or klass is cls:
            for name, value in vars(klass).items():
                if name.startswith("_") or name in seen:
                    continue
                seen.append(name)
    return [(name, inspect.getattr_static(cls, name)) for name in seen]


def reference():
    out = []
    for name in granite.__all__:
        obj = getattr(granite, name)
        if inspect.ismodule(obj):
            out.append(f"### granite.{name}\n\n{doc(obj)}\n")
            for fname, f in inspect.getmembers(obj, inspect.isfunction):
                if f.__module__ == obj.__name__ and not fname.startswith("_"):
                    out.append(f"#### `granite.{name}.{signature(fname, f)}`\n\n{doc(f)}\n")
        elif inspect.isclass(obj) and issubclass(obj, BaseException):
            bases = ", ".join(b.__name__ for b in obj.__bases__)
            out.append(f"### `granite.{name}` ({bases})\n")
        elif inspect.isclass(obj):
            head = signature(name, obj.__init__).replace("__init__", name) if obj.__init__ is not object.__init__ else name
            out.append(f"### `granite.{head}`\n\n{doc(obj)}\n")
            for mname, member in members(obj):
                if isinstance(member, property):
                    out.append(f"- **`{mname}`** (property): {doc(member, '  ') or '—'}")
                elif isinstance(member, (classmethod, staticmethod)):
                    out.append(f"- **`{signature(mname, member.__func__)}`** ({type(member).__name__}): {doc(member.__func__, '  ') or '—'}")
                elif callable(member):
                    out.append(f"- **`{signature(mname, member)}`**: {doc(member, '  ') or '—'}")
            out.append("")
        elif callable(obj):
            out.append(f"### `granite.{signature(name, obj)}`\n\n{doc(obj)}\n")
        else:
            out.append(f"### `granite.{name}`\n\n`{obj!r}`\n")
    return "\n".join(out).replace("\n\n\n", "\n\n").strip() + "\n"


def main():
    text = reference()
    if len(sys.argv) == 3 and sys.argv[1] == "--check":
        page = open(sys.argv[2], encoding="utf-8").read()
        inside = page.split(BEGIN, 1)[1].split(END, 1)[0].strip() + "\n"
        if inside != text:
            sys.stderr.write(f"{sys.argv[2]}: the API reference is not the docstrings'; regenerate it with scripts/python_reference.py\n")
            return 1
        return 0
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
