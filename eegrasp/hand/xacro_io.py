"""In-process xacro expansion with a package map: `$(find pkg)` never needs ROS.

xacro evaluates `${…}` with Python's eval in a reduced namespace. On top of its own check
(names starting with `__`), every expression is parsed with `ast` first and refused when it
touches private attributes, introspection builtins or file access, so a profile can never
reach Python builtins.
"""

from __future__ import annotations

import ast
import contextlib
import io
from pathlib import Path

from eegrasp.errors import InputError

_DENIED_NAMES = {
    "type", "vars", "eval", "exec", "compile", "open", "getattr", "setattr", "delattr", "globals", "locals",
    "input", "breakpoint", "help", "dir", "load_yaml", "abs_filename", "dotify", "env", "optenv",
}


def _check_expression(expr: str) -> None:
    """Refuse expressions that could escape xacro's sandbox."""
    try:
        tree = ast.parse(expr.strip(), mode="eval")
    except SyntaxError as exc:
        raise ValueError(f"invalid expression {expr!r}: {exc.msg}") from None
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and (node.attr.startswith("_") or node.attr in _DENIED_NAMES):
            raise ValueError(f"expression {expr!r} uses the forbidden attribute {node.attr!r}")
        if isinstance(node, ast.Name) and (node.id.startswith("_") or node.id in _DENIED_NAMES):
            raise ValueError(f"expression {expr!r} uses the forbidden name {node.id!r}")
        if isinstance(node, (ast.Lambda, ast.GeneratorExp, ast.ListComp, ast.DictComp, ast.SetComp)):
            raise ValueError(f"expression {expr!r} uses a construct xacro files do not need")


def expand_xacro(path: Path, packages: dict[str, Path], args: dict[str, str] | None = None) -> str:
    """Expand a xacro file to URDF text; errors become one-line InputErrors naming the file."""
    import xacro
    from xacro import substitution_args

    def find(pkg: str) -> str:
        if pkg not in packages:
            known = ", ".join(packages) or "none"
            raise InputError.at(path, f"$(find {pkg})", f"package {pkg!r} is not in the package map ({known})",
                                f"pass --package {pkg}=DIR or add it to the profile's packages:")
        return str(Path(packages[pkg]).resolve())

    original_safe_eval = xacro.safe_eval
    original_find = substitution_args._eval_find

    def guarded_safe_eval(expr: str, globals_: dict, locals_: dict | None = None):
        _check_expression(expr)
        return original_safe_eval(expr, globals_, locals_)

    xacro.safe_eval = guarded_safe_eval
    substitution_args._eval_find = find
    substitution_args._eval_dict["find"] = find
    err = io.StringIO()
    try:
        with contextlib.redirect_stdout(err), contextlib.redirect_stderr(err):
            doc = xacro.process_file(str(path), mappings={str(k): str(v) for k, v in (args or {}).items()})
        return doc.toxml()
    except InputError:
        raise
    except Exception as exc:  # xacro raises XacroException, NameError, ExpatError, ...
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise InputError.at(path, "xacro", f"xacro expansion failed: {msg}",
                            "define the property/argument or fix the expression") from None
    finally:
        xacro.safe_eval = original_safe_eval
        substitution_args._eval_find = original_find
        substitution_args._eval_dict["find"] = original_find
        xacro.init_stacks(None)
