"""Which ``forceest`` source files each DVC stage runs, found from the code itself.

A stage's entry point is its notebook (or the module its command runs). From there the import
graph is followed: inside ``forceest.app.pipeline`` at the granularity of functions (a stage calls a
few of its functions, which import lazily what they use), everywhere else whole modules with
every import they make, at the top or inside a function. A package's ``__init__`` counts, since
Python runs it on import. A figure stage (``notebooks/09_figure.ipynb -p name X``) runs one maker of
``forceest.report.makers``, the one ``MAKERS[X]`` names, so that module is followed at the granularity of functions
too, from that entry only. ``tests/test_stage_deps.py`` compares the result with ``dvc.yaml``.
"""

from __future__ import annotations

import ast
import json
import re
from functools import cache
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "src"
FUNCTION_GRANULAR = {"forceest.app.pipeline", "forceest.report.makers"}
MAKERS = "forceest.report.makers"
FIGURE_NOTEBOOK = "notebooks/09_figure.ipynb"
#: the names of a function-granular module a stage reaches it by, where the stage says which (a figure stage:
#: ``MAKERS[name]``); set by :func:`stage_entry_modules` for one stage's closure
_NARROWED: dict[str, frozenset[str]] = {}


def module_file(name: str) -> Path | None:
    base = SRC.joinpath(*name.split("."))
    for cand in (base.with_suffix(".py"), base / "__init__.py"):
        if cand.is_file():
            return cand
    return None


def _package_of(name: str) -> str:
    f = module_file(name)
    return name if f is not None and f.name == "__init__.py" else name.rpartition(".")[0]


def _resolve(node: ast.AST, current: str) -> dict[str, str]:
    """bound name → forceest module it brings in (one entry per alias; '' for ``import a.b``)."""
    out: dict[str, str] = {}
    if isinstance(node, ast.Import):
        for a in node.names:
            if a.name.split(".")[0] == "forceest":
                out[a.asname or a.name.split(".")[0]] = a.name
                out.setdefault(f"__import__{a.name}", a.name)
    elif isinstance(node, ast.ImportFrom):
        mod = node.module or ""
        if node.level:
            base = _package_of(current).split(".")
            base = base[: len(base) - node.level + 1]
            mod = ".".join(base + ([mod] if mod else []))
        if mod.split(".")[0] != "forceest":
            return out
        for a in node.names:
            sub = f"{mod}.{a.name}"
            out[a.asname or a.name] = sub if module_file(sub) is not None else mod
    return out


@cache
def _tree(name: str) -> ast.Module:
    return ast.parse(module_file(name).read_text())


def _with_parents(name: str) -> set[str]:
    parts = name.split(".")
    return {".".join(parts[:i]) for i in range(1, len(parts) + 1) if module_file(".".join(parts[:i]))}


def _uses(tree: ast.AST, bindings: dict[str, str]) -> tuple[set[str], dict[str, set[str]]]:
    """Split ``bindings`` (name → module) into plain modules and, for each function-granular module,
    the names used from it (``from pipeline import f`` → f; ``pipeline.f(...)`` → f). A granular module
    used in any other way (passed around, ``getattr``) is taken whole."""
    plain: set[str] = set()
    granular: dict[str, set[str]] = {}
    for alias, mod in bindings.items():
        if mod not in FUNCTION_GRANULAR:
            plain.add(mod)
            continue
        defs = _defs(mod)
        if alias in defs:  # from forceest.app.pipeline import train_robot
            granular.setdefault(mod, set()).add(alias)
            continue
        head = alias.removeprefix("__import__").split(".")[0]
        attrs, bare = set(), False
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute):
                chain, base = [node.attr], node.value
                while isinstance(base, ast.Attribute):
                    chain.append(base.attr)
                    base = base.value
                if isinstance(base, ast.Name) and base.id == head:
                    path = list(reversed(chain))  # pipeline.f → [f]; forceest.app.pipeline.f → [pipeline, f]
                    dotted = alias.startswith("__import__") or (alias == mod.split(".")[0] and "." in mod)
                    depth = len(mod.split(".")) - 1 if dotted else 0  # `import forceest.app.pipeline` form
                    if len(path) > depth:
                        attrs.add(path[depth])
            elif isinstance(node, ast.Name) and node.id == head and not alias.startswith("__import__"):
                bare = True
        used_as_value = bare and not attrs
        if used_as_value or not (attrs & set(defs)):
            plain.add(mod)  # used whole (or in a way the analysis cannot follow): take it whole
        else:
            granular.setdefault(mod, set()).update(attrs & set(defs))
    return plain, granular


@cache
def _defs(module: str) -> dict[str, ast.AST]:
    defs: dict[str, ast.AST] = {}
    for node in _tree(module).body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            defs[node.name] = node
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            for t in node.targets if isinstance(node, ast.Assign) else [node.target]:
                for n in _names(t):
                    defs[n] = node
    return defs


def _top_level_imports(module: str) -> dict[str, str]:
    """Imports that run when the module is imported: everything outside a def or class body."""
    out: dict[str, str] = {}
    todo = list(_tree(module).body)
    while todo:
        node = todo.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            continue
        out.update(_resolve(node, module))
        todo += list(ast.iter_child_nodes(node))
    return out


@cache
def module_closure(name: str) -> frozenset[str]:
    """Every forceest module that importing ``name`` and calling anything in it can load."""
    if name in FUNCTION_GRANULAR:
        return function_closure(name, _NARROWED.get(name, frozenset(_defs(name))))
    seen: set[str] = set()
    out: set[str] = set()
    todo = [name]
    while todo:
        m = todo.pop()
        for p in _with_parents(m):
            if p in seen:
                continue
            seen.add(p)
            if p in FUNCTION_GRANULAR:  # reached as a whole module: every function of it (or the stage's own)
                out |= function_closure(p, _NARROWED.get(p, frozenset(_defs(p))))
                continue
            bindings: dict[str, str] = {}
            for node in ast.walk(_tree(p)):
                bindings.update(_resolve(node, p))
            plain, granular = _uses(_tree(p), bindings)
            todo += [t for t in plain if t not in seen]
            for g, names in granular.items():
                out |= function_closure(g, frozenset(names))
    return frozenset(out | seen)


def _names(node: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


@cache
def function_closure(module: str, functions: frozenset[str]) -> frozenset[str]:
    """The modules that importing ``module`` and calling each of ``functions`` in it can load."""
    defs = _defs(module)
    top = _top_level_imports(module)
    mods: set[str] = set(_with_parents(module)) | set(top.values())  # importing runs the top level
    seen: set[str] = set()
    todo = list(functions)
    while todo:
        f = todo.pop()
        if f in seen or f not in defs:
            continue
        seen.add(f)
        body = defs[f]
        for node in ast.walk(body):
            mods.update(_resolve(node, module).values())
        used = _names(body)
        todo += [n for n in used if n in defs and n not in seen]
    out: set[str] = set()
    for m in mods:
        out |= _with_parents(m) if m == module else module_closure(m)
    return frozenset(out)


def notebook_closure(path: Path) -> frozenset[str]:
    cells = json.loads(Path(path).read_text())["cells"]
    code = "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "code")
    tree = ast.parse(code)
    bound: dict[str, str] = {}
    for node in ast.walk(tree):
        bound.update(_resolve(node, "__main__"))
    plain, granular = _uses(tree, bound)
    out: set[str] = set()
    for mod in plain:
        out |= module_closure(mod)
    for mod, names in granular.items():
        out |= function_closure(mod, frozenset(names))
    return frozenset(out)


def maker_names(figure: str) -> frozenset[str]:
    """The names ``MAKERS[figure]`` uses in :mod:`forceest.report.makers` (its maker function, or the factory
    that builds it); every maker when ``figure`` is not a key of it."""
    for node in _tree(MAKERS).body:
        if isinstance(node, ast.Assign) and any(isinstance(x, ast.Name) and x.id == "MAKERS" for x in node.targets):
            for key, value in zip(node.value.keys, node.value.values, strict=True):
                if isinstance(key, ast.Constant) and key.value == figure:
                    return frozenset(_names(value))
    return frozenset(_defs(MAKERS))


def _narrow(cmd: str) -> dict[str, frozenset[str]]:
    m = re.search(r"(?<![\w/])" + re.escape(FIGURE_NOTEBOOK) + r"\b.*?-p name (\w+)", cmd)
    return {MAKERS: maker_names(m.group(1))} if m else {}


def _clear_caches() -> None:
    for fn in (module_closure, function_closure):
        fn.cache_clear()


def stage_entry_modules(cmd: str) -> frozenset[str]:
    """The forceest modules a stage's command runs: ``python -m X`` and the notebook it executes."""
    narrow = _narrow(cmd)
    if narrow != _NARROWED:
        _NARROWED.clear()
        _NARROWED.update(narrow)
        _clear_caches()
    out: set[str] = set()
    for mod in re.findall(r"python -m (forceest[\w.]*)", cmd):
        out |= module_closure(mod)
    for nb in re.findall(r"(?<![\w/])(notebooks/[\w.-]+\.ipynb)", cmd):
        out |= notebook_closure(REPO / nb)
    return frozenset(out)


#: data files a module reads at import (its defaults) or names for the stage running it (a study's section template):
#: a stage running the module depends on them too
MODULE_DATA = {"forceest.base.world": "src/forceest/base/calibration.json",
               "forceest.studies.factorial.chapter": "src/forceest/studies/factorial/chapter.md",
               "forceest.studies.sensitivity.chapter": "src/forceest/studies/sensitivity/chapter.md"}


def files(modules) -> set[str]:
    """Source files of ``modules`` (a namespace package such as ``forceest.report`` has none), and their data."""
    out = {f.relative_to(REPO).as_posix() for f in map(module_file, modules) if f is not None}
    return out | {MODULE_DATA[m] for m in modules if m in MODULE_DATA}


def compress(paths: set[str]) -> list[str]:
    """Paths as dvc.yaml lists them: a folder when every source file under it is needed, else the files."""
    out, left = [], set(paths)
    for folder in sorted({str(Path(p).parent) for p in paths}, key=lambda d: d.count("/")):
        if folder in ("src", "src/forceest") or any(folder.startswith(o + "/") for o in out):
            continue
        every = {p.relative_to(REPO).as_posix() for p in (REPO / folder).rglob("*.py")}
        if every and every <= paths:
            out.append(folder)
            left -= every
    return sorted(out + sorted(p for p in left if not any(p.startswith(o + "/") for o in out)))


def rewrite_dvc_yaml(path: Path = REPO / "dvc.yaml") -> str:
    """dvc.yaml with each stage's forceest source deps replaced by exactly what its code runs."""
    import yaml

    spec = yaml.safe_load(path.read_text())["stages"]
    lines = path.read_text().splitlines()
    out, stage, body = [], None, None
    for line in lines:
        m = re.match(r"^  (\w+):\s*$", line)
        if m and m.group(1) in spec:
            stage = m.group(1)
            body = spec[stage].get("do", spec[stage])
            needed = compress(files(stage_entry_modules(body["cmd"])))
            done = False
        if stage and re.match(r"^\s+- src/forceest", line):
            if not done:
                indent = line[: line.index("-")]
                out += [f"{indent}- {p}" for p in needed]
                done = True
            continue
        out.append(line)
    return "\n".join(out) + "\n"


if __name__ == "__main__":  # python tests/stage_deps.py > dvc.yaml.new
    print(rewrite_dvc_yaml(), end="")
