"""YAML read safely, with the line and column of every value kept for error messages.

The file is *composed* by PyYAML's SafeLoader (a tree of nodes; no object construction, no
custom tags) and turned into plain dicts, lists and scalars here, so every value has a
location. Aliases are followed, but the number of nodes visited is bounded, so a "billion
laughs" document is refused instead of expanded.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

__all__ = ["Located", "Where", "load_located", "RulesetSyntaxError", "MAX_NODES"]

MAX_NODES = 20_000  # far above any real ruleset; bounds alias expansion


@dataclass(frozen=True)
class Where:
    """A place in a ruleset file: 1-based line and column, and the key path (``rules.grasp.shape``)."""

    file: str
    line: int
    column: int
    path: str = ""

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"


class RulesetSyntaxError(ValueError):
    def __init__(self, where: Where, message: str) -> None:
        super().__init__(f"{where}: {message}")
        self.where, self.message = where, message


@dataclass
class Located:
    """A mapping or list from the file, whose items remember where they were written."""

    value: Any  # dict[str, Located] | list[Located] | scalar
    where: Where
    key_where: Where | None = None  # for a mapping value: where its key was written

    def plain(self) -> Any:
        """The value without locations (dicts, lists and scalars)."""
        if isinstance(self.value, dict):
            return {k: v.plain() for k, v in self.value.items()}
        if isinstance(self.value, list):
            return [v.plain() for v in self.value]
        return self.value


def _where(file: str, mark, path: str) -> Where:
    return Where(file, mark.line + 1, mark.column + 1, path)


class _Builder:
    def __init__(self, file: str) -> None:
        self.file = file
        self.visited = 0

    def build(self, node: yaml.Node, path: str) -> Located:
        self.visited += 1
        where = _where(self.file, node.start_mark, path)
        if self.visited > MAX_NODES:
            raise RulesetSyntaxError(where, f"more than {MAX_NODES} values (alias expansion is bounded)")
        if isinstance(node, (yaml.MappingNode, yaml.SequenceNode)) and node.tag not in _COLLECTION_TAGS:
            raise RulesetSyntaxError(where, f"tag {_tag_name(node.tag)} is not allowed (plain YAML values only)")
        if isinstance(node, yaml.MappingNode):
            out: dict[str, Located] = {}
            for key_node, value_node in node.value:
                if not isinstance(key_node, yaml.ScalarNode):
                    raise RulesetSyntaxError(_where(self.file, key_node.start_mark, path), "a key must be a plain name")
                key = str(key_node.value)
                child_path = f"{path}.{key}" if path else key
                key_where = _where(self.file, key_node.start_mark, child_path)
                if key == "<<":
                    raise RulesetSyntaxError(key_where, "merge keys (<<) are not supported; use extends:")
                if key in out:
                    raise RulesetSyntaxError(key_where, f"duplicate key {key!r}")
                item = self.build(value_node, child_path)
                item.key_where = key_where
                out[key] = item
            return Located(out, where)
        if isinstance(node, yaml.SequenceNode):
            return Located([self.build(v, f"{path}[{i}]") for i, v in enumerate(node.value)], where)
        return Located(self._scalar(node, where), where)

    def _scalar(self, node: yaml.ScalarNode, where: Where) -> Any:
        if node.tag not in _SCALAR_TAGS:
            raise RulesetSyntaxError(where, f"tag {_tag_name(node.tag)} is not allowed (plain YAML values only)")
        try:
            return yaml.SafeLoader.construct_scalar(_LOADER, node) if node.tag == _STR else \
                _LOADER.construct_object(node, deep=False)
        except ValueError as exc:  # an integer of more digits than Python converts
            raise RulesetSyntaxError(where, f"not a usable value: {str(exc).splitlines()[0]}") from None


_STR = "tag:yaml.org,2002:str"
_SCALAR_TAGS = {_STR, "tag:yaml.org,2002:int", "tag:yaml.org,2002:float", "tag:yaml.org,2002:bool",
                "tag:yaml.org,2002:null"}
_COLLECTION_TAGS = {"tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"}
_LOADER = yaml.SafeLoader("")


def _tag_name(tag: str) -> str:
    """The tag as it is written in the file (``!!python/object/apply:os.system``)."""
    return "!!" + tag[len("tag:yaml.org,2002:"):] if tag.startswith("tag:yaml.org,2002:") else tag


def load_located(path: str | Path, text: str | None = None) -> Located:
    """The document in ``path`` (or ``text``, reported as ``path``) as a :class:`Located` tree."""
    file = str(path)
    if text is None:
        try:
            text = Path(path).read_text(encoding="utf-8")
        except FileNotFoundError:
            raise RulesetSyntaxError(Where(file, 1, 1), "no such file") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise RulesetSyntaxError(Where(file, 1, 1), f"cannot read: {exc}") from None
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = Where(file, mark.line + 1, mark.column + 1) if mark else Where(file, 1, 1)
        raise RulesetSyntaxError(where, f"YAML syntax error: {exc.problem or exc.context}") from None
    except yaml.YAMLError as exc:
        raise RulesetSyntaxError(Where(file, 1, 1), f"YAML error: {str(exc).splitlines()[0]}") from None
    except RecursionError:
        raise RulesetSyntaxError(Where(file, 1, 1), "nested too deeply") from None
    if node is None:
        raise RulesetSyntaxError(Where(file, 1, 1), "the file is empty")
    try:
        return _Builder(file).build(node, "")
    except RecursionError:
        raise RulesetSyntaxError(Where(file, 1, 1), "nested too deeply") from None
