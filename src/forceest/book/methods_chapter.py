"""The pages on the methods' parameters: the arms' kinematic and dynamic parameters with their sources, every key
of ``params.yaml`` with its meaning and allowed values, and the canonical names a lab's files are mapped onto."""

from __future__ import annotations

import dataclasses

import pandas as pd

from forceest.base.config import Params, field_docs
from forceest.base.text import md_text
from forceest.book.results import Chapter
from forceest.report.fmt import _md, _short


def param_sections() -> list[tuple[str, type]]:
    """The sections of ``params.yaml`` in the order :class:`~forceest.base.config.Params` declares them ("": its
    top-level keys; ``world``: the world chapter's own table)."""
    import typing

    hints = typing.get_type_hints(Params)
    return [("", Params)] + [(f.name, hints[f.name]) for f in dataclasses.fields(Params)
                             if dataclasses.is_dataclass(hints[f.name]) and f.name != "world"]


#: the robot parameters printed as their own tables (one row per joint or body), not as one cell
PER_LINK = ("mdh", "bodies", "counter_bodies")


class MethodsChapter(Chapter):
    """The parameters of the arms, of the pipeline and of a lab's files, as tables."""

    @staticmethod
    def robot_params() -> str:
        from forceest.robots import calibrated_spec
        from forceest.robots.sources import SOURCES

        cl, si = calibrated_spec("classic"), calibrated_spec("si")
        rows = [{"parameter": f"`{f.name}`", "Classic": _short(getattr(cl, f.name)), "Si": _short(getattr(si, f.name)),
                 "source": SOURCES.get(f.name, "")} for f in dataclasses.fields(cl)
                if f.name not in ("params", "name", *PER_LINK)]
        return _md(pd.DataFrame(rows))

    @staticmethod
    def per_link_md(field: str) -> str:
        """A per-joint (or per-body) field of both arms' parameters as a table: one row per entry and arm."""
        from forceest.robots import calibrated_spec

        rows = []
        for robot in ("classic", "si"):
            value = getattr(calibrated_spec(robot), field)
            items = value.items() if isinstance(value, dict) else enumerate(value, start=1)
            for i, entry in items:  # a dict is keyed by the joint its counter-mass moves with
                rows.append({"arm": robot.capitalize(), "joint" if isinstance(value, dict) else "#": i,
                             **{f.name: _short(getattr(entry, f.name)) for f in dataclasses.fields(entry)}})
        return _md(pd.DataFrame(rows), floatfmt=".4g")

    def config_docs(self) -> str:
        from forceest.base.ranges import RULES

        def value(prefix: str, key: str):
            return getattr(getattr(self.r.params, prefix) if prefix else self.r.params, key)

        rows = [{"key": name, "value": _short(value(prefix, key), md_text), "meaning": doc,  # variant, files: inert
                 "allowed": RULES[name].expected() if name in RULES else
                 "true or false" if isinstance(value(prefix, key), bool) else ""}
                for prefix, cls in param_sections() for key, _default, doc in field_docs(cls)
                for name in [f"{prefix}.{key}".lstrip(".")]
                if not dataclasses.is_dataclass(value(prefix, key))]  # a section: its own rows
        return _md(pd.DataFrame(rows))

    @staticmethod
    def canonical_md() -> str:
        """The canonical column names a lab's files are mapped onto, with their units (from the reader)."""
        from forceest.data.readers import CANONICAL

        rows = [(f"`{n}`", u.replace("--rate HZ", "`--rate HZ`"), "required" if req else "optional")
                for n, u, req in CANONICAL if not n.startswith("J")]
        rows.append(("`J11` … `J66`", "spatial Jacobian entry, row-major (else computed from q)", "optional"))
        return _md(pd.DataFrame(rows, columns=["name", "unit", "needed"]))
