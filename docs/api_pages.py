"""MkDocs hook: the API reference pages, one per module named under "API reference" in the nav.

A nav entry ``- spinax.quaternion: api/spinax.quaternion.md`` is all a new module needs: this
hook writes the page, ``::: spinax.quaternion``, which mkdocstrings renders from the module's
docstrings (griffe, static analysis of ``src/``; the members are the module's ``__all__``).
"""

from mkdocs.structure.files import File, Files

PREFIX = "api/"


def _pages(nav) -> list[str]:
    """Every page path under ``api/`` in the nav, depth first."""
    if isinstance(nav, str):
        return [nav] if nav.startswith(PREFIX) else []
    if isinstance(nav, dict):
        nav = list(nav.values())
    if isinstance(nav, list):
        return [page for item in nav for page in _pages(item)]
    return []


def on_files(files: Files, config) -> Files:
    for uri in _pages(config["nav"]):
        if files.get_file_from_path(uri) is None:
            module = uri.removeprefix(PREFIX).removesuffix(".md")
            content = f"# `{module}`\n\n::: {module}\n"
            files.append(File.generated(config, uri, content=content))
    return files
