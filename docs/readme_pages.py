"""MkDocs hook: site pages cut from the README, so that each text has one home.

``PAGES`` maps a page to the README sections it shows, by their ``##`` headings; the first
heading becomes the page title. Links into ``docs/`` are rewritten for the page's place
(``docs/x.md`` → ``x.md``); ``mkdocs build --strict`` reports any other broken link.
"""

import re
from pathlib import Path

from mkdocs.structure.files import File, Files

PAGES = {"solvers.md": ("Which solver for which scene", "Solvers", "Speed")}
_SECTION = re.compile(r"^## (.+)$", re.MULTILINE)


def sections(readme: str) -> dict[str, str]:
    """``{heading: text}`` for each ``##`` section of ``readme``."""
    parts = _SECTION.split(readme)
    return dict(zip(parts[1::2], parts[2::2], strict=True))


def page(readme: str, headings: tuple[str, ...]) -> str:
    """The page made of ``headings``' sections of ``readme``."""
    found = sections(readme)
    missing = [h for h in headings if h not in found]
    if missing:
        raise ValueError(f"README.md has no section {missing}")
    title, *rest = headings
    text = f"# {title}\n{found[title]}" + "".join(f"## {h}\n{found[h]}" for h in rest)
    return text.replace("](docs/", "](")


def on_files(files: Files, config) -> Files:
    readme = (Path(config["config_file_path"]).parent / "README.md").read_text()
    for uri, headings in PAGES.items():
        files.append(File.generated(config, uri, content=page(readme, headings)))
    return files
