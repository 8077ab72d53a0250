"""``.. automodule-all:: NAME``: ``automodule`` that also documents the data it cannot see.

autodoc documents a module-level constant only where the module's own source holds a doc
comment for it (``#: ...`` above the assignment), so a constant that a package re-exports
(``ffdock.viz.MAX_HTML_BYTES``, ``ffdock.sweep.BAND``), or one defined without such a
comment, would be missing from its page though it is in ``__all__``. This directive writes
``.. automodule:: NAME`` and then an ``autodata`` for each such name of ``__all__``, with the
doc comment of the module of the same package that defines it, if one has. The API pages
use it, so every name of every ``__all__`` appears on its module's page.
"""

from __future__ import annotations

import importlib
import inspect
import sys

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.pycode import ModuleAnalyzer, PycodeError
from sphinx.util.docutils import SphinxDirective


def _attr_docs(modname: str) -> dict:
    try:
        return ModuleAnalyzer.for_module(modname).find_attr_docs()
    except PycodeError:
        return {}


def hidden_data(modname: str) -> list[tuple[str, list[str]]]:
    """The data names of ``modname.__all__`` autodoc skips, each with its doc comment lines."""
    module = importlib.import_module(modname)
    own = _attr_docs(modname)
    out = []
    for name in getattr(module, "__all__", ()):
        value = getattr(module, name)
        if inspect.isclass(value) or inspect.isroutine(value) or inspect.ismodule(value):
            continue
        if ("", name) in own:
            continue
        doc: list[str] = []
        package = modname.split(".")[0] + "."
        for other, mod in sorted(sys.modules.items()):
            if other != modname and other.startswith(package) and getattr(mod, name, None) is value:
                doc = list(_attr_docs(other).get(("", name), ()))
                if doc:
                    break
        out.append((name, doc))
    return out


class AutomoduleAll(SphinxDirective):
    """``automodule`` with its options, then ``autodata`` for :func:`hidden_data`."""

    required_arguments = 1
    has_content = False
    option_spec = {"members": lambda arg: arg, "no-members": lambda arg: arg}

    def run(self):
        modname = self.arguments[0]
        lines = [f".. automodule:: {modname}"]
        lines += [f"   :{key}: {value or ''}".rstrip() for key, value in self.options.items()]
        if "no-members" not in self.options and "members" not in self.options:
            for name, doc in hidden_data(modname):
                lines += ["", f".. autodata:: {modname}.{name}", ""]
                lines += [f"   {line}" for line in doc]
        container = nodes.container()
        source = StringList(lines, source=f"<automodule-all {modname}>")
        self.state.nested_parse(source, self.content_offset, container)
        return container.children


def setup(app):
    app.add_directive("automodule-all", AutomoduleAll)
    return {"parallel_read_safe": True}
