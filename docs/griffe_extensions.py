"""Griffe extensions for the API pages: the docstrings as wba-rules writes them, rendered by mkdocstrings.

* ``SphinxRoles``: the docstrings write references the Sphinx way (:func:`check_writable`,
  :class:`~a.b.C`), which mkdocstrings does not read. Each role becomes an optional autorefs
  link: a link where the object has a page (``docs/api/``), plain code where it is private. A
  name that does not resolve at all is a griffe warning, so ``mkdocs build --strict`` fails on
  a misspelt or stale reference.
* ``AttributeDocs``: a dataclass documents its fields in an ``Attributes`` section, while the
  fields themselves carry no docstring, so the page would list every field twice, once without
  its meaning. Each field gets its entry of the section as its own docstring instead (and
  ``show_docstring_attributes: false`` in mkdocs.yml drops the section).
"""

from __future__ import annotations

import re
from html import escape

import griffe

ROLE = re.compile(r":(?:func|meth|class|mod|attr|data|exc|obj):`(~?)([A-Za-z_][\w.]*)`")
_log = griffe.get_logger(__name__)


def _objects(obj: griffe.Object):
    yield obj
    for member in obj.members.values():
        # Aliases share their target's docstring, which is handled where it is defined.
        if not member.is_alias:
            yield from _objects(member)


class SphinxRoles(griffe.Extension):
    def on_package(self, *, pkg: griffe.Module, **kwargs) -> None:
        for obj in _objects(pkg):
            if obj.docstring and ":" in obj.docstring.value:
                obj.docstring.value = ROLE.sub(lambda m: _reference(obj, m), obj.docstring.value)


def _reference(obj: griffe.Object, match: re.Match) -> str:
    short, name = match.groups()
    path = _resolve(obj, name)
    if path is None:
        _log.warning("%s: %s does not name an object of the package", obj.path, match.group(0))
        return f"`{name}`"
    text = name.rsplit(".", 1)[-1] if short else name
    return f'<autoref identifier="{escape(path)}" optional><code>{escape(text)}</code></autoref>'


def _resolve(obj: griffe.Object, name: str) -> str | None:
    """The canonical path of ``name`` as written in ``obj``'s docstring: absolute, or in its scope."""
    head, _, rest = name.partition(".")
    candidates = [name]
    try:
        candidates.append(".".join(filter(None, (obj.resolve(head), rest))))
    except griffe.NameResolutionError:
        pass
    for candidate in candidates:
        try:
            target = obj.modules_collection[candidate]
            return target.final_target.path if target.is_alias else target.path
        except (KeyError, griffe.AliasResolutionError, griffe.CyclicAliasError):
            continue
    return None


class AttributeDocs(griffe.Extension):
    def on_package(self, *, pkg: griffe.Module, **kwargs) -> None:
        for obj in _objects(pkg):
            if not obj.is_class or not obj.docstring or "Attributes" not in obj.docstring.value:
                continue
            for section in obj.docstring.parse(griffe.Parser.numpy):
                if section.kind is not griffe.DocstringSectionKind.attributes:
                    continue
                for item in section.value:
                    text = ": ".join(filter(None, (str(item.annotation or ""), item.description)))
                    for name in (n.strip() for n in item.name.split(",")):
                        field = obj.members.get(name)
                        if field is None:
                            _log.warning("%s: the Attributes section names %r, which the class lacks",
                                         obj.path, name)
                        elif not field.is_alias and not field.docstring:
                            field.docstring = griffe.Docstring(text, parent=field)
