"""Griffe extension for the API reference: docstrings as the site needs them, the source as is.

Two rewrites, made when griffe loads each object and before its docstring is parsed:

- **Sphinx roles.** A few docstrings write ``:func:`x```, ``:attr:`x``` or ``:mod:`x```
  (read as such by ``help()`` and IDEs), which Markdown shows as raw text. A role naming a
  public path (``spinax.euler.to_matrix``) becomes a link to its entry; any other (a relative
  name, a private helper) becomes plain code.
- **Several parameters on one line.** spinax's docstrings write ``t0, t1: start and end
  times`` under ``Args:``; griffe's Google parser takes ``t0, t1`` for one parameter that is
  not in the signature, so the reference showed it without its type and as "required". Such a
  line becomes one entry per name with the same description, so each row gets its own type
  and default from the signature.

- **Formulas.** A code span holding a formula with TeX-style sub- or superscripts
  (``ω_{n+½} = ω_{n−½} + h ω̇_n``, ``e^{−γt}``) becomes inline maths for MathJax, with the
  function names upright (``Exp``, ``normalize``) and combining dots and tildes as ``\\dot`` and
  ``\\tilde``. Spans that look like code (quotes, dots between names, format fields) stay code.

The source's docstrings stay as they are (``help()`` reads them as written).
"""

import re

import griffe

_ROLE = re.compile(r":(?:func|attr|meth|class|mod|obj|data|exc):`~?([^`]+)`")
_FORMULA = re.compile(r"``([^`]*(?:_\{|\^\{)[^`]*)``")
_CODE_LIKE = re.compile(r"\"|==|[A-Za-z]\.[A-Za-z]|:\d|(?<![_^])\{")
_FUNCTIONS = re.compile(
    r"(?<![A-Za-z])(normalize|SSPRK3|Exp|exp|expm1|log|arctan|arcsin|sin|cos|dexp)(?![A-Za-z])"
)
_SECTION = re.compile(r"^(Args|Arguments|Parameters):\s*$")
_ITEM = re.compile(r"^(?P<indent> +)(?P<names>[\w*]+(?:, *[\w*]+)+):(?P<rest>.*)$")


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def split_parameter_lines(text: str) -> str:
    """``text`` with each ``a, b: description`` item of an Args section written once per name."""
    lines, out, in_args, i = text.splitlines(), [], False, 0
    while i < len(lines):
        line = lines[i]
        if _SECTION.match(line):
            in_args = True
        elif line and not line.startswith(" "):
            in_args = False  # the next section (or prose) starts at column 0
        item = _ITEM.match(line) if in_args else None
        if item is None:
            out.append(line)
            i += 1
            continue
        indent = len(item["indent"])
        body = [item["rest"]]
        i += 1
        while i < len(lines) and (not lines[i].strip() or _indent(lines[i]) > indent):
            body.append(lines[i])
            i += 1
        while body and not body[-1].strip():  # blank lines belong after the last copy only
            body.pop()
            i -= 1
        for name in re.split(r", *", item["names"]):
            out.append(f"{item['indent']}{name}:{body[0]}")
            out.extend(body[1:])
    return "\n".join(out)


def _role(match: re.Match) -> str:
    path = match[1]
    public = path.startswith("spinax.") and "._" not in path and not path.startswith("spinax._")
    return f"[`{path}`][{path}]" if public else f"`{path}`"


def without_roles(text: str) -> str:
    """``text`` with each Sphinx role as a Markdown link (public paths) or code."""
    return _ROLE.sub(_role, text)


def _formula(match: re.Match) -> str:
    text = match[1]
    if _CODE_LIKE.search(text):
        return match[0]
    text = re.sub(r"\s*\n\s*", " ", text)  # a formula broken over two lines: one inline span
    text = _FUNCTIONS.sub(r"\\operatorname{\1}", text)
    text = re.sub(r"_([A-Za-z]{2,})", r"_{\\mathrm{\1}}", text)  # q_half: one subscript
    text = re.sub("(\\S)\u0307", r"\\dot{\1}", text)
    text = re.sub("(\\S)\u0303", r"\\tilde{\1}", text)
    return f"${text}$"


def with_formulas(text: str) -> str:
    """``text`` with each formula in a code span as inline maths (``$...$``)."""
    return _FORMULA.sub(_formula, text)


class SiteDocstrings(griffe.Extension):
    """Rewrite each object's docstring for the site when griffe loads it."""

    def on_instance(self, *, obj: griffe.Object, **kwargs) -> None:
        if obj.docstring is not None:
            text = with_formulas(without_roles(obj.docstring.value))
            obj.docstring.value = split_parameter_lines(text)
