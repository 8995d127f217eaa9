"""The one reader of the YAML a user writes (params files, ``--mapping``, the book's tables of measurements): a small
regular file, no aliases, each key once, bounded nesting, exponent floats read as numbers (as YAML 1.2 and DVC read
them)."""

from __future__ import annotations

import os
import re
from pathlib import Path

from forceest.base.io import read_small, short

MAX_YAML_BYTES = 1_000_000  #: a params or mapping file larger than this is refused unread
MAX_YAML_DEPTH = 32  #: nesting deeper than this is refused (forceest's files nest four deep)


#: a float in exponent form without a dot (1e-3, -2E+5): YAML 1.2's, which PyYAML's 1.1 resolver leaves a string
_EXP_FLOAT = re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$")


def read_yaml(path: str | os.PathLike, error=ValueError, what: str = "a YAML file"):
    """The one reader of the YAML a user writes (params files, ``--mapping``): a small regular file, no aliases (nested
    ones expand to billions of nodes), each key of a mapping once (a duplicate would silently win), at most
    :data:`MAX_YAML_DEPTH` levels deep. Raises ``error(message)`` naming the file and the line."""
    import yaml

    class Strict(yaml.SafeLoader):
        depth = 0

        def compose_node(self, parent, index):
            mark = self.peek_event().start_mark
            if self.check_event(yaml.AliasEvent):
                raise error(f"{path}: line {mark.line + 1}: a YAML alias (*name); expected plain values "
                            "(aliases are not supported: write the value out)")
            self.depth += 1
            if self.depth > MAX_YAML_DEPTH:
                raise error(f"{path}: line {mark.line + 1}: nesting deeper than {MAX_YAML_DEPTH} levels; expected "
                            "the flat sections of forceest's files")
            try:
                return super().compose_node(parent, index)
            finally:
                self.depth -= 1

        def construct_mapping(self, node, deep=False):
            seen: dict = {}
            for key_node, _ in node.value if isinstance(node, yaml.MappingNode) else ():
                if key_node.tag == "tag:yaml.org,2002:merge":  # `<<:` merges (SafeLoader's own rule)
                    continue
                key, line = self.construct_object(key_node, deep=True), key_node.start_mark.line + 1
                try:
                    if key in seen:
                        raise error(f"{path}: line {line}: the key {short(key)} appears twice in one mapping (first "
                                    f"at line {seen[key]}); expected each key once")
                    seen[key] = line
                except TypeError:  # an unhashable key: SafeLoader refuses it, naming the line
                    continue
            return super().construct_mapping(node, deep)

    path = Path(path)
    data = read_small(path, MAX_YAML_BYTES, error, what, "a small YAML file")
    try:
        # `1e-3` is a number, as YAML 1.2 (and DVC's own reader) says: PyYAML's YAML 1.1 wants a dot (1.0e-3) and
        # read it as the string '1e-3', which the params checker then refused as "expected float"
        Strict.add_implicit_resolver("tag:yaml.org,2002:float", _EXP_FLOAT, list("-+0123456789"))
        return yaml.load(data.decode(), Loader=Strict)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as exc:
        raise error(f"{path}: not valid YAML ({short(str(exc), 300)})") from None
    except UnicodeDecodeError as exc:
        raise error(f"{path}: expected UTF-8 text ({exc.reason})") from None
