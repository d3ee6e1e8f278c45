"""In-process xacro expansion with a package map (`$(find pkg)` never needs ROS), safe by default.

xacro itself evaluates `${…}` and `$(eval …)` with Python's `eval`, so a hand file could run any code.
By default eegrasp keeps xacro's macro engine but replaces both evaluators with the whitelist
interpreter of `eegrasp.hand.xacro_eval`, refuses `$(env …)`/`$(optenv …)`, reads every included
file through the bounded text reader, and bounds macro calls, elements and text produced. Only
`trust=True` (the CLI's `--trust-xacro`) runs xacro unchanged — and with it the file's own code.
"""

from __future__ import annotations

import contextlib
import io
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from eegrasp.errors import InputError

MAX_MACRO_CALLS = 5_000
MAX_ELEMENTS = 1_000_000
MAX_INCLUDES = 500
MAX_TEXT_PRODUCED = 64 * 1024 * 1024
TRUST_FIX = "remove the expression, or pass --trust-xacro to run the file's code if you trust it"


class _Budget:
    """Counters shared by the patched xacro functions during one expansion."""

    def __init__(self) -> None:
        self.macros = 0
        self.elements = 0
        self.includes = 0
        self.chars = 0

    def spend(self, what: str, n: int = 1) -> None:
        from eegrasp.hand.xacro_eval import UnsafeExpressionError

        limits = {"macros": MAX_MACRO_CALLS, "elements": MAX_ELEMENTS, "includes": MAX_INCLUDES,
                  "chars": MAX_TEXT_PRODUCED}
        value = getattr(self, what) + n
        setattr(self, what, value)
        if value > limits[what]:
            names = {"macros": "macro calls", "elements": "XML elements", "includes": "included files",
                     "chars": "characters of expanded text"}
            raise UnsafeExpressionError(f"expansion exceeds {limits[what]} {names[what]} (a macro or property bomb?)")


def _root_cause(exc: BaseException) -> BaseException:
    """Follow XacroException.exc and the cause chain to the original error."""
    seen = 0
    while seen < 50:
        seen += 1
        inner = getattr(exc, "exc", None) or exc.__cause__
        if not isinstance(inner, BaseException):
            return exc
        exc = inner
    return exc


@contextlib.contextmanager
def _safe_xacro(path: Path) -> Iterator[None]:
    """Patch xacro's evaluators, file reading and recursion points for one untrusted expansion."""
    import xacro
    from xacro import substitution_args as sa

    from eegrasp.hand.xacro_eval import UnsafeExpressionError, check_size, evaluate
    from eegrasp.textfile import read_text

    budget = _Budget()
    saved = {name: getattr(xacro, name) for name in ("safe_eval", "parse", "handle_macro_call", "eval_all",
                                                     "eval_text")}
    saved_sa = {name: getattr(sa, name) for name in ("_eval", "_eval_env", "_eval_optenv")}

    def safe_eval(expr: str, symbols: Any, _locals: Any = None) -> Any:
        return evaluate(expr, symbols, namespace_types=(xacro.NameSpace,))

    def parse(inp: Any, filename: str | None = None) -> Any:
        if inp is None and filename is not None:
            budget.spend("includes")
            inp = read_text(os.path.join(xacro.root_dir, filename), "xacro include")
        return saved["parse"](inp, filename)

    def handle_macro_call(node: Any, macros: Any, symbols: Any) -> Any:
        budget.spend("macros")
        return saved["handle_macro_call"](node, macros, symbols)

    def eval_all(node: Any, macros: Any, symbols: Any) -> Any:
        budget.spend("elements")
        return saved["eval_all"](node, macros, symbols)

    def eval_text(text: Any, symbols: Any) -> Any:
        value = saved["eval_text"](text, symbols)
        check_size(value, str(text)[:80])
        if isinstance(value, str):
            budget.spend("chars", len(value))
        return value

    def eval_subst(s: str, context: dict[str, Any]) -> str:
        args = context.setdefault("arg", {})

        def arg(name: str) -> Any:
            return sa.convert_value(sa._eval_arg(name, args=args), "auto")

        def dirname() -> str:
            return str(sa._eval_dirname(context.get("filename")))

        names: dict[str, Any] = {"true": True, "false": False, "arg": arg, "dirname": dirname,
                                 "find": sa._eval_find}
        names.update({k: v for k, v in vars(__import__("math")).items() if not k.startswith("_")})

        def lookup(name: str) -> Any:
            if name in names:
                return names[name]
            if name in args:
                return sa.convert_value(args[name], "auto")
            if name in ("env", "optenv"):
                raise UnsafeExpressionError(f"$(eval {s}) reads environment variables")
            raise NameError(f"name {name!r} is not defined")

        return str(evaluate(s, lookup, extra_functions=frozenset({arg, dirname, sa._eval_find})))

    def refuse_env(name: str, default: str = "") -> str:
        raise UnsafeExpressionError(f"$(env {name}) / $(optenv {name}) reads an environment variable")

    try:
        for name, fn in (("safe_eval", safe_eval), ("parse", parse), ("handle_macro_call", handle_macro_call),
                         ("eval_all", eval_all), ("eval_text", eval_text)):
            setattr(xacro, name, fn)
        sa._eval = eval_subst
        sa._eval_env = refuse_env
        sa._eval_optenv = refuse_env
        yield
    finally:
        for name, fn in saved.items():
            setattr(xacro, name, fn)
        for name, fn in saved_sa.items():
            setattr(sa, name, fn)


def expand_xacro(path: Path, packages: dict[str, Path], args: dict[str, str] | None = None,
                 trust: bool = False) -> str:
    """Expand a xacro file to URDF text; errors become one-line InputErrors naming the file.

    Untrusted (the default): expressions go through the safe evaluator and expansion is bounded;
    `trust=True` runs xacro unchanged, including any Python the file's expressions contain.
    """
    import xacro
    from xacro import substitution_args

    from eegrasp.hand.xacro_eval import UnsafeExpressionError
    from eegrasp.textfile import read_text

    read_text(path, "xacro file")  # regular, bounded, UTF-8 before xacro opens it

    def find(pkg: str) -> str:
        if pkg not in packages:
            known = ", ".join(packages) or "none"
            raise InputError.at(path, f"$(find {pkg})", f"package {pkg!r} is not in the package map ({known})",
                                f"pass --package {pkg}=DIR or add it to the profile's packages:")
        return str(Path(packages[pkg]).resolve())

    original_find = substitution_args._eval_find
    substitution_args._eval_find = find
    substitution_args._eval_dict["find"] = find
    err = io.StringIO()
    guard = contextlib.nullcontext() if trust else _safe_xacro(path)
    try:
        with guard, contextlib.redirect_stdout(err), contextlib.redirect_stderr(err):
            doc = xacro.process_file(str(path), mappings={str(k): str(v) for k, v in (args or {}).items()})
            text: str = doc.toxml()
        return text
    except InputError:
        raise
    except Exception as exc:  # xacro raises XacroException, NameError, ExpatError, RecursionError, ...
        cause = _root_cause(exc)
        if isinstance(cause, InputError):
            raise cause from None
        if isinstance(cause, UnsafeExpressionError):
            raise InputError.at(path, "xacro", f"refused: {cause}", TRUST_FIX) from None
        if isinstance(cause, RecursionError):
            raise InputError.at(path, "xacro", "expansion nests too deeply (recursive macro or include?)",
                                "remove the recursion") from None
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise InputError.at(path, "xacro", f"xacro expansion failed: {msg[:300]}",
                            "define the property/argument or fix the expression") from None
    except MemoryError:
        raise InputError.at(path, "xacro", "expansion ran out of memory", "simplify the file") from None
    finally:
        substitution_args._eval_find = original_find
        substitution_args._eval_dict["find"] = original_find
        xacro.init_stacks(None)
