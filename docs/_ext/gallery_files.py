"""The gallery's image scraper: the files an example writes become its page's figures.

ffdock draws its figures with matplotlib's object API (no pyplot state) and writes them as
PNG files, and its replay as a self-contained HTML page, so sphinx-gallery's matplotlib
scraper sees none of them. This one does: after every code block of an example it takes
each file that the block wrote (or rewrote) under the example's working directory, which
sphinx-gallery sets to ``examples/``:

- a ``.png`` is shown on the page (its file name is its alt text), and a copy is kept as
  ``docs/_generated/gallery/<example>/<name>.png`` so that other pages can show it by name;
- an ``.html`` page is copied to ``replays/<example>-<name>.html`` of the built site and
  embedded in an ``<iframe>``, with a link to open it on its own.

Other files are left where the example wrote them (under ``results/``, which git ignores).
"""

from __future__ import annotations

import html
import os
import shutil
from pathlib import Path

from sphinx_gallery.scrapers import figure_rst

DOCS = Path(__file__).resolve().parents[1]
#: Copies of the figures, by example, for other pages (``.. image:: /_generated/...``).
FIGURES = DOCS / "_generated" / "gallery"
#: Copied into the root of the built site (``html_extra_path``).
EXTRA = DOCS / "_generated" / "extra"
REPLAYS = "replays"

_seen: dict[Path, int] = {}


def _files(root: Path) -> dict[Path, int]:
    """Every file under ``root`` with its modification time, ns (``__pycache__`` aside)."""
    out = {}
    for path in root.rglob("*"):
        if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".py":
            out[path] = path.stat().st_mtime_ns
    return out


def reset(gallery_conf, fname, when):
    """Before each example: note what is already on disk, so that only new files show."""
    if when == "before" and fname is not None:
        _seen.clear()
        _seen.update(_files(Path(fname).resolve().parent))


def scraper(block, block_vars, gallery_conf):
    """The reST for the files that this block wrote (module docstring)."""
    src = Path(block_vars["src_file"]).resolve()
    now = _files(src.parent)
    new = sorted(p for p, mtime in now.items() if _seen.get(p) != mtime)
    _seen.update(now)
    rst = []
    iterator = block_vars["image_path_iterator"]
    for path in (p for p in new if p.suffix == ".png"):
        target = Path(next(iterator))
        shutil.copyfile(path, target)
        keep = FIGURES / src.stem / path.name
        keep.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, keep)
        rst.append(figure_rst([str(target)], gallery_conf["src_dir"], fig_titles=path.stem))
    for path in (p for p in new if p.suffix == ".html"):
        name = f"{src.stem}-{path.name}"
        (EXTRA / REPLAYS).mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, EXTRA / REPLAYS / name)
        page = Path(block_vars["target_file"]).resolve().parent
        up = os.path.relpath(DOCS, page).replace(os.sep, "/")
        src_url = html.escape(f"{up}/{REPLAYS}/{name}")
        rst.append(
            "\n.. raw:: html\n\n"
            f'    <iframe class="ffdock-replay" src="{src_url}" title="{html.escape(path.stem)}"'
            ' loading="lazy"></iframe>\n'
            f'    <p><a href="{src_url}">Open the replay on its own page</a>'
            f" (a self-contained file: it fetches nothing).</p>\n"
        )
    return "\n".join(rst)
