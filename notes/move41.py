"""Move the package's root modules into app/, core/, base/ and rewrite every reference (issue 41, the script of the
root-41 branch; run once from a recal-39 checkout at /tmp/root41: its ROOT)."""
import json, re, subprocess, sys
from pathlib import Path

ROOT = Path("/tmp/root41")
PKG = ROOT / "src" / "forceest"
GROUPS = {
    "app": "cli cliargs cluster commands manual pipeline repro runner calibrate".split(),
    "core": "estimation evaluation streaming forces filters metrics".split(),
    "base": "compute config errors io jsonio names numbers paper ranges study_params text trials world yamlio".split(),
}
WHERE = {m: g for g, ms in GROUPS.items() for m in ms}
NAMES = "|".join(sorted(WHERE, key=len, reverse=True))

DOC = {"app": "The applications: the command line, the pipeline's stages and their runner, the calibration's "
              "command, the parallel `make repro`, the cluster worker and the manual.",
       "core": "The method: estimating the tool-tip force from joint torques (estimation, forces, filters, metrics, "
               "scoring against the sensor, streaming).",
       "base": "The ground floor: configuration and its range table, closed sets of names, the paper's numbers, the "
               "world's parameters and the calibration record, atomic I/O, process pins and errors."}


def git(*a):
    subprocess.run(["git", *a], cwd=ROOT, check=True)


def move():
    for g, ms in GROUPS.items():
        (PKG / g).mkdir(exist_ok=True)
        (PKG / g / "__init__.py").write_text(f'"""{DOC[g]}"""\n')
        git("add", f"src/forceest/{g}/__init__.py")
        for m in ms:
            git("mv", f"src/forceest/{m}.py", f"src/forceest/{g}/{m}.py")
    git("mv", "src/forceest/calibration.json", "src/forceest/base/calibration.json")


dotted = re.compile(rf"(?<![\w.])forceest\.({NAMES})\b")
path_re = re.compile(rf"src/forceest/({NAMES})\.py\b")
from_import = re.compile(r"^(?P<ind>[ \t]*)from forceest import (?P<names>[^\n(]+?)(?P<tail>\s*(#.*)?)$", re.M)


def split_from_import(m):
    ind, names, tail = m.group("ind"), m.group("names"), m.group("tail") or ""
    parts = [p.strip() for p in names.split(",") if p.strip()]
    groups = {}
    for p in parts:
        base = p.split(" as ")[0].strip()
        groups.setdefault(WHERE.get(base), []).append(p)
    lines = []
    for g, ps in groups.items():
        mod = "forceest" if g is None else f"forceest.{g}"
        lines.append(f"{ind}from {mod} import {', '.join(ps)}")
    lines[0] += tail
    return "\n".join(lines)


def rewrite(text: str) -> str:
    text = from_import.sub(split_from_import, text)
    text = dotted.sub(lambda m: f"forceest.{WHERE[m.group(1)]}.{m.group(1)}", text)
    text = path_re.sub(lambda m: f"src/forceest/{WHERE[m.group(1)]}/{m.group(1)}.py", text)
    text = text.replace("src/forceest/calibration.json", "src/forceest/base/calibration.json")
    return text


def rewrite_notebook(text: str) -> str:
    nb = json.loads(text)
    for cell in nb["cells"]:
        src = cell["source"]
        joined = "".join(src) if isinstance(src, list) else src
        new = rewrite(joined)
        if isinstance(src, list):
            lines = new.split("\n")
            new = [ln + "\n" for ln in lines[:-1]] + ([lines[-1]] if lines[-1] else [])
        cell["source"] = new
    return json.dumps(nb, indent=1, ensure_ascii=False) + "\n"


def main():
    move()
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    changed = 0
    for rel in files:
        p = ROOT / rel
        if p.suffix not in (".py", ".ipynb", ".md", ".toml", ".yaml", ".yml", ".cfg", ".txt", ".j2", ".html", "") \
                and p.name not in ("Makefile", "run"):
            continue
        if rel.startswith(("notes/", "CHANGELOG")) or rel == "dvc.lock" or rel.endswith(".journal"):
            continue
        try:
            text = p.read_text()
        except (UnicodeDecodeError, IsADirectoryError):
            continue
        new = rewrite_notebook(text) if p.suffix == ".ipynb" else rewrite(text)
        if new != text:
            p.write_text(new)
            changed += 1
    print("files changed", changed)


main()
