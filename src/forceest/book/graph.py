"""The stages of ``dvc.yaml``, to say in each reproduce box what made a figure or table and from what."""

from __future__ import annotations

import json
from pathlib import Path


class StageGraph:
    """The stages of ``dvc.yaml`` (``foreach`` expanded over the robots), to say what made a figure.

    Read from ``results/pipeline.yaml``, the copy the ``params`` stage makes of ``dvc.yaml`` on every run:
    DVC refuses ``dvc.yaml`` itself as a dependency, and the copy is one, so the boxes cannot go stale."""

    def __init__(self, pipeline: Path, raw_params: dict):
        import yaml

        self.raw = raw_params
        spec = yaml.safe_load(Path(pipeline).read_text())["stages"]
        self.stages: dict[str, dict] = {}
        for name, st in spec.items():
            if "foreach" in st:
                for item in raw_params.get("robots", []):
                    body = json.loads(json.dumps(st["do"]).replace("${item}", item))
                    self.stages[f"{name}@{item}"] = body
            else:
                self.stages[name] = st

    @staticmethod
    def _paths(entries) -> list[str]:
        return [next(iter(e)) if isinstance(e, dict) else e for e in entries or []]

    def _outs(self, st: dict) -> list[str]:
        return self._paths(st.get("outs")) + self._paths(st.get("metrics")) + self._paths(st.get("plots"))

    def _value(self, key: str):
        node = self.raw
        for part in key.split("."):
            node = node[part]
        return node

    def notebooks(self) -> list[str]:
        """Every executed notebook a stage declares as an output."""
        from forceest.report.fmt import natural

        return sorted((o for st in self.stages.values() for o in self._outs(st) if o.endswith(".ipynb")), key=natural)

    def upstream(self, stage: str) -> dict:
        """Parameters (key, value) of ``stage`` and of every stage it depends on, and its data inputs."""
        def under(a: str, b: str) -> bool:
            return a == b or a.startswith(b.rstrip("/") + "/")

        seen, todo, keys = set(), [stage], []
        while todo:
            name = todo.pop()
            if name in seen:
                continue
            seen.add(name)
            st = self.stages[name]
            for k in st.get("params", []) or []:
                keys.append(k)
            for dep in self._paths(st.get("deps")):
                for other, ost in self.stages.items():
                    if other not in seen and any(under(o, dep) or under(dep, o) for o in self._outs(ost)):
                        todo.append(other)
        flat: dict[str, object] = {}
        for k in keys:
            v = self._value(k)
            if isinstance(v, dict) and v:
                flat.update({f"{k}.{sub}": x for sub, x in v.items()})
            else:
                flat[k] = v
        inputs = [d for d in self._paths(self.stages[stage].get("deps")) if not d.startswith(("src/", "notebooks/"))]
        return {"params": sorted(flat.items()), "inputs": inputs}
