"""mkdocs hook: the docs show the committed results' figures from ``results/`` itself,
not from copies that would drift. A page links them as ``../results/...`` (which also
resolves on a clone's file tree); the hook adds each linked file to the site under
``results/`` and points the link there."""

from __future__ import annotations

import re
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[1]
LINK = re.compile(r"\]\(\.\./(results/[^)\s]+)\)")


def on_files(files, config):
    """Add every ``results/`` file a page links to the site's files."""
    docs = Path(config["docs_dir"])
    for page in sorted(docs.glob("*.md")):
        for target in sorted(set(LINK.findall(page.read_text(encoding="utf-8")))):
            if files.get_file_from_path(target) is None:
                files.append(File.generated(config, target,
                                            abs_src_path=str(ROOT / target)))
    return files


def on_page_markdown(markdown, page, config, files):
    """``../results/X`` → ``results/X``: the file's place in the site."""
    return LINK.sub(r"](\1)", markdown)
