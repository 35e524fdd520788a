"""Griffe extension for the API reference: one row per parameter where a docstring documents
several on one line.

spinax's docstrings write ``t0, t1: start and end times`` under ``Args:``; griffe's Google parser
takes ``t0, t1`` for one parameter that is not in the signature, so the reference showed it
without its type and as "required". This rewrites such a line, before the docstring is parsed,
into one entry per name with the same description, so each row gets its own type and default
from the signature. The source's docstrings stay as they are (``help()`` reads them as written).
"""

import re

import griffe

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


class SplitParameters(griffe.Extension):
    """Rewrite each object's docstring with ``split_parameter_lines`` when it is loaded."""

    def on_instance(self, *, obj: griffe.Object, **kwargs) -> None:
        if obj.docstring is not None:
            obj.docstring.value = split_parameter_lines(obj.docstring.value)
