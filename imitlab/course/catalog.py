"""Every exercise of the course, found where it is written: the ``nbNN`` modules of this package.

A notebook added later with a module of its own (``nb11`` …) is picked up without a list to edit.
Nothing is kept between calls: Python imports each module once, and the tables are rebuilt from
the modules on each call.
"""

from __future__ import annotations

import importlib
import pkgutil
import re

from .exercise import Exercise

__all__ = ["course_modules", "function_exercises", "checks", "check_module"]


def course_modules() -> tuple:
    """The notebook modules ``imitlab.course.nbNN``, in the course's order."""
    from .. import course

    names = sorted(m.name for m in pkgutil.iter_modules(course.__path__) if re.fullmatch(r"nb\d\d", m.name))
    return tuple(importlib.import_module(f"{course.__name__}.{n}") for n in names)


def checks() -> dict:
    """``check_…`` name → the check function, for every exercise a notebook can call."""
    out = {}
    for mod in course_modules():
        for name in getattr(mod, "__all__", ()):
            if name.startswith("check_"):
                out.setdefault(name, getattr(mod, name))
    return out


def check_module(check_name: str) -> str:
    """The first course module that offers a check (where a grader imports it from, whatever a
    notebook did)."""
    for mod in course_modules():
        if check_name in getattr(mod, "__all__", ()):
            return mod.__name__
    raise KeyError(f"no course module offers {check_name}")


def function_exercises() -> dict:
    """Exercise name → :class:`Exercise`, for the exercises whose answer is a function."""
    out = {}
    for check in checks().values():
        spec = getattr(check, "exercise", None)
        if isinstance(spec, Exercise):
            out.setdefault(spec.name, spec)
    return out
