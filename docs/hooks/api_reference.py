"""mkdocs hook: the API reference page, written at build time from ``flapcli.__all__``.

Each public name is documented where it is defined (its ``__module__``), so the page follows the
code when a module moves; mkdocstrings renders the numpydoc docstrings, and ``mkdocs build
--strict`` fails on a name that does not resolve or a docstring it cannot parse.
"""

from __future__ import annotations

import importlib
from collections import defaultdict

from mkdocs.structure.files import File

PAGE = "reference/api.md"

INTRO = """# Python API

Everything a command does is a library call that returns a result object; the commands only
add files and figures. These are the names `import flapcli` offers (`flapcli.__all__`), grouped
by the module that defines them. Quantities are SI unless a name spells its unit.
"""


def api_markdown() -> str:
    """The page: one section per defining module, one mkdocstrings block per public name."""
    flapcli = importlib.import_module("flapcli")
    by_module: dict[str, list[str]] = defaultdict(list)
    for name in flapcli.__all__:
        if name.startswith("__"):
            continue
        obj = getattr(flapcli, name)
        module, qualname = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
        if not (module or "").startswith("flapcli") or not qualname or "<" in qualname:
            # a constant or a type alias: documented where the lazy API says it lives
            module, qualname = f"flapcli.{getattr(flapcli, '_API', {}).get(name, '')}".rstrip("."), name
        by_module[module].append(f"{module}.{qualname}")
    out = [INTRO]
    for module in sorted(by_module):
        out += [f"## `{module}`", ""]
        for path in by_module[module]:
            out += [f"::: {path}", "    options:", "      heading_level: 3", ""]
    return "\n".join(out)


def on_config(config):
    """Guides not yet in the nav (a developer's new ``docs/guides/*.md``) join its Guides section,
    titled by their first heading, so that a new guide is never left out of the site."""
    from pathlib import Path

    guides = next((e for e in config["nav"] if isinstance(e, dict) and "Guides" in e), None)
    if guides is None:
        return config
    listed = {next(iter(item.values())) for item in guides["Guides"]}
    for path in sorted(Path(config["docs_dir"], "guides").glob("*.md")):
        rel = f"guides/{path.name}"
        if rel not in listed:
            first = next((ln for ln in path.read_text().splitlines() if ln.startswith("# ")), path.stem)
            guides["Guides"].append({first.removeprefix("# ").strip(): rel})
    return config


def on_files(files, config):
    files.append(File.generated(config, PAGE, content=api_markdown()))
    return files
