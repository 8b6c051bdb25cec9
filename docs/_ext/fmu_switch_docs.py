"""Sphinx extension of the fmu_switch site: where the reproduction writes, and
a check of every link inside the built HTML.

* ``builder-inited``: sets ``FMU_SWITCH_DOCS_OUT`` to ``<outdir>/reproduction``
  for the kernels that myst-nb starts, so the reproduction page writes its
  CSVs and figures into the build folder (next to the HTML) and nowhere else.
* ``missing-reference``: a Python cross-reference to a name the package
  re-exports (``fmu_switch.simulate``, ``fmu_switch.stability.analyze``, a
  class imported into the module that names it) resolves to the page where
  the object is documented, the module that defines it; a name that exists
  nowhere stays a warning.
* ``build-finished``: every ``href``/``src`` of every HTML page that is not an
  external URL must name a file of the build, and its ``#fragment`` an ``id``
  in that file; each broken one is a warning (an error under ``-W``). This is
  Sphinx's ``linkcheck`` for the links inside the site, without the network.
"""

from __future__ import annotations

import inspect
import os
import posixpath
import re
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

from sphinx.util import logging
from sphinx.util.nodes import make_refnode

logger = logging.getLogger(__name__)

#: schemes and prefixes that leave the site
EXTERNAL = re.compile(r"^(?:[a-z][a-z0-9+.-]*:|//)", re.IGNORECASE)


class _Links(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.ids: set[str] = set()
        self.links: list[tuple[str, str]] = []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        for key in ("id", "name"):
            if attrs.get(key):
                self.ids.add(attrs[key])
        for key in ("href", "src"):
            value = attrs.get(key)
            if value and not (tag == "link" and key == "href" and attrs.get("rel") == "canonical"):
                self.links.append((tag, value))


def _parse(path: Path) -> _Links:
    parser = _Links()
    parser.feed(path.read_text(encoding="utf-8", errors="replace"))
    return parser


def check_internal_links(outdir: Path) -> list[str]:
    """Every broken link inside an HTML build, as ``page: link (reason)`` lines.

    Parameters
    ----------
    outdir : Path
        The HTML output folder.

    Returns
    -------
    list of str
        One line per broken link; empty when every link resolves.
    """
    outdir = Path(outdir)
    pages = {p: None for p in sorted(outdir.rglob("*.html"))}
    problems = []

    def ids_of(path: Path) -> set[str]:
        if pages.get(path) is None:
            pages[path] = _parse(path).ids
        return pages[path]

    for page in list(pages):
        parsed = _parse(page)
        pages[page] = parsed.ids
        rel = page.relative_to(outdir).as_posix()
        if rel.startswith(("_static/", "_sources/")):
            continue
        for tag, link in parsed.links:
            if EXTERNAL.match(link) or link.startswith("mailto:"):
                continue
            parts = urlsplit(link)
            target = page if not parts.path else (page.parent / unquote(parts.path))
            target = Path(posixpath.normpath(target.as_posix()))
            if target.is_dir():
                target = target / "index.html"
            if not target.exists():
                problems.append(f"{rel}: <{tag}> {link} (no such file in the build)")
                continue
            if parts.fragment and target.suffix == ".html":
                if unquote(parts.fragment) not in ids_of(target):
                    problems.append(f"{rel}: <{tag}> {link} (no anchor #{parts.fragment})")
    return problems


def _import(dotted: str):
    """The object named ``dotted`` (a module and attributes), or None."""
    import importlib
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except Exception:
            continue
        try:
            for attr in parts[i:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return None
        return obj
    return None


def _canonical(obj) -> str | None:
    if inspect.ismodule(obj):
        return obj.__name__
    module, qualname = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    if module and qualname and module.split(".")[0] == "fmu_switch":
        return f"{module}.{qualname}"
    return None


def _missing_reference(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"].lstrip(".~")
    module, cls = node.get("py:module"), node.get("py:class")
    candidates = [target]
    if module:
        candidates.insert(0, f"{module}.{target}")
        if cls:
            candidates.insert(0, f"{module}.{cls}.{target}")
    domain = env.get_domain("py")
    for name in candidates:
        canonical = _canonical(_import(name)) if name.startswith("fmu_switch") else None
        if canonical is None or canonical == name:
            continue
        found = domain.find_obj(env, None, None, canonical, None, 0)
        if found:
            fullname, entry = found[0]
            return make_refnode(app.builder, node["refdoc"], entry.docname, entry.node_id, contnode, fullname)
    # a short name of another module of the package (``numerical_lambda`` in
    # the theorem's docstring): the one documented object of that name
    if "." not in target:
        objtypes = domain.objtypes_for_role(node["reftype"])
        found = [(n, e) for n, e in domain.objects.items()
                 if n.rpartition(".")[2] == target and e.objtype in objtypes and not e.aliased]
        if len(found) == 1:
            fullname, entry = found[0]
            return make_refnode(app.builder, node["refdoc"], entry.docname, entry.node_id, contnode, fullname)
    return None


def _builder_inited(app):
    out = Path(app.outdir) / "reproduction"
    os.environ["FMU_SWITCH_DOCS_OUT"] = str(out)


def _build_finished(app, exception):
    if exception is not None or app.builder.format != "html":
        return
    problems = check_internal_links(Path(app.outdir))
    for line in problems:
        logger.warning("broken internal link: %s", line, type="fmu_switch", subtype="link")
    if not problems:
        logger.info("internal links: all resolve")


def setup(app):
    """Register the extension's event handlers.

    Parameters
    ----------
    app : sphinx.application.Sphinx
        The Sphinx application.

    Returns
    -------
    dict
        Extension metadata.
    """
    app.connect("builder-inited", _builder_inited)
    app.connect("missing-reference", _missing_reference)
    app.connect("build-finished", _build_finished)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
