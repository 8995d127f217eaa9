"""The provenance page: commit, dvc.lock, versions, hardware, each stage's wall time."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pandas as pd

from forceest.report.fmt import _md, natural

#: the distributions whose versions the page lists
DISTRIBUTIONS = ("forceest", "torch", "faiss-cpu", "pin", "numpy", "pandas", "dvc", "papermill", "jupyter-book",
                 "sphinx", "sphinxcontrib-bibtex", "matplotlib")


def _without_book(lock_text: str) -> str:
    """dvc.lock without the book stage's entry (the only entry not yet written when the book is built)."""
    import yaml

    lock = yaml.safe_load(lock_text) or {}
    lock.get("stages", {}).pop("book", None)
    return json.dumps(lock, sort_keys=True)


def git_state(root: Path) -> dict:
    """The commit, whether the tree has uncommitted changes, and dvc.lock's hash and state against the commit."""
    import hashlib

    def git(*args) -> str:
        r = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True)
        return r.stdout.strip() if r.returncode == 0 else ""

    lock = root / "dvc.lock"
    committed = git("show", "HEAD:dvc.lock")
    if not committed:
        lock_state = "no dvc.lock committed"
    else:
        upstream_same = _without_book(committed) == _without_book(lock.read_text()) if lock.is_file() else False
        lock_state = ("every stage before the book matches the committed dvc.lock" if upstream_same
                      else "differs from the committed dvc.lock (this run changed something)")
    return {"commit": git("rev-parse", "HEAD") or "(not a git checkout)",
            "dirty": bool(git("status", "--porcelain", "--untracked-files=no", "--", ".", ":(exclude)dvc.lock")),
            "lock_sha": hashlib.sha256(lock.read_bytes()).hexdigest() if lock.is_file() else "(no dvc.lock yet)",
            "lock_state": lock_state}


def _version() -> str:
    from importlib import metadata

    try:
        return metadata.version("forceest")
    except metadata.PackageNotFoundError:
        return "(not installed)"


def versions() -> list[tuple[str, str]]:
    from importlib import metadata

    out = []
    for dist in DISTRIBUTIONS:
        try:
            out.append((dist, metadata.version(dist)))
        except metadata.PackageNotFoundError:
            out.append((dist, "not installed"))
    return out


def hardware() -> tuple[str, str]:
    """(the CPU's model name, the GPU's or why there is none)."""
    import platform

    cpu = platform.processor() or platform.machine()
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        names = [ln.split(":", 1)[1].strip() for ln in cpuinfo.read_text().splitlines() if ln.startswith("model name")]
        cpu = names[0] if names else cpu
    try:
        import torch

        gpu = torch.cuda.get_device_name(0) if torch.cuda.is_available() else "none (CPU only)"
    except Exception:  # noqa: BLE001 — provenance must not fail on a broken CUDA
        gpu = "unknown"
    return cpu, gpu


def timings(root: Path) -> list[dict]:
    """Each stage's wall time, as ``python -m forceest.app.runner`` last recorded it (``results/timings``)."""
    out = []
    for f in sorted((root / "results" / "timings").glob("*.json")):
        t = json.loads(f.read_text())
        if "stage" in t:
            out.append({"stage": t["stage"], "wall time [s]": t["seconds"], "finished (UTC)": t["finished_utc"]})
    return sorted(out, key=lambda t: natural(t["stage"]))


def page(root: Path, data_line: str = "") -> str:
    """The provenance page (Markdown); ``data_line``: the data's source, as every chapter opens with it."""
    import os
    import platform
    from datetime import UTC, datetime

    root = Path(root)
    g, (cpu, gpu), times = git_state(root), hardware(), timings(root)
    total = sum(t["wall time [s]"] for t in times)
    lines = [
        "# Provenance of this build", "", data_line, "",
        "Generated when the book was built; this page is the only one that changes from build to build (besides the",
        "intro's line on whether this build printed a PDF), and it is left out of the book's manifest",
        "(`book/_build/manifest.json`, the output DVC tracks). No page carries a build date but this one.", "",
        f"Cite this build as: the forceest contributors, *forceest* {_version()}, commit `{g['commit'][:12]}` "
        "(the repository's `CITATION.cff` gives the rest).", "",
        "| what | this build |", "|---|---|",
        f"| git commit | `{g['commit']}`{' (with uncommitted changes)' if g['dirty'] else ''} |",
        f"| `dvc.lock` sha256, as the book stage started (DVC adds the book's own entry after) | `{g['lock_sha']}` |",
        f"| `dvc.lock` against the commit | {g['lock_state']} |",
        f"| built (UTC) | {datetime.now(UTC).strftime('%Y-%m-%d %H:%M')} |",
        f"| Python | {platform.python_version()} ({platform.python_implementation()}) |",
        f"| OS | {platform.system()} {platform.release()} {platform.machine()} |",
        f"| CPU | {cpu}, {os.cpu_count()} logical cores |",
        f"| GPU | {gpu} |", "",
        "## Package versions", "",
        _md(pd.DataFrame(versions(), columns=["package", "version"])), "",
        "## Wall time of each stage, as last run", "",
        "Measured by `python -m forceest.app.runner` around each notebook (kept out of every cached output).", "",
        _md(pd.DataFrame(times)) if times else "No stage timings were found (`results/timings/`).", "",
        (f"Sum: {total:.0f} s ({total / 60:.1f} min): this build's stages as last run, without the install and "
         "the time between stages, and more than the run's wall time where `make repro` ran stages side by side "
         "(it writes that to `results/timings/run.json` when it ends); the page {doc}`variants` gives each "
         "variant's fresh-clone figure, measured end to end, install included.") if times else "",
    ]
    return "\n".join(lines) + "\n"
