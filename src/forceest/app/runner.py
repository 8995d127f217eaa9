"""Run one pipeline stage's notebook with papermill, byte-stably: ``python -m forceest.app.runner``.

    python -m forceest.app.runner --stage train@si notebooks/03_train.ipynb results/notebooks/03_train_si.ipynb \
        -p robot si -p epochs 60

What it adds to ``papermill``:

- the executed notebook is written atomically (a partial one never takes the output's name; a
  failed run is kept as ``<name>.failed.ipynb`` for reading, and the stage fails);
- it is stripped of everything that changes from run to run — papermill's start/end times and
  durations, per-cell execution metadata, absolute paths in outputs — so a fresh ``dvc repro``
  reproduces ``dvc.lock`` byte for byte;
- a title cell names the stage and its parameters (the book shows one page per stage and robot);
- the wall time goes to ``results/timings/<name>.json``, which no stage declares (the book's
  provenance page reads it).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

from forceest.base.errors import visible
from forceest.base.names import VOLATILE

#: keys of papermill's notebook metadata that are the same on every run
KEEP_PAPERMILL = ("parameters", "input_path", "output_path", "version", "default_parameters")
#: the kernel gets these so that torch/BLAS use a fixed number of threads and Python hashes are fixed
KERNEL_ENV = {"OMP_DYNAMIC": "FALSE", "MKL_DYNAMIC": "FALSE", "PYTHONHASHSEED": "0"}


def resolve_type(text: str):
    """papermill's ``-p`` typing: True/False/None, int, float, else the string itself."""
    if text in ("True", "False"):
        return text == "True"
    if text == "None":
        return None
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def _scrub(text: str, replacements: list[tuple[str, str]]) -> str:
    for old, new in replacements:
        text = text.replace(old, new)
    return text


MODULES_TAG = "forceest-modules"  #: the cell the runner appends to record the forceest modules a stage loaded


def _coalesce(outputs: list) -> list:
    """Merge consecutive stream outputs of the same stream: how the kernel chunks them depends on timing."""
    merged: list = []
    for out in outputs:
        if (out.get("output_type") == "stream" and merged and merged[-1].get("output_type") == "stream"
                and merged[-1].get("name") == out.get("name")):
            prev = merged[-1]
            text = lambda o: "".join(o["text"]) if isinstance(o["text"], list) else o["text"]  # noqa: E731
            prev["text"] = text(prev) + text(out)
        else:
            merged.append(dict(out))
    return merged


def _drop_volatile(outputs: list) -> list:
    """Drop the stream lines a stage prints for the person watching (``names.VOLATILE``: a measured time, an
    estimate): the terminal showed them live; the kept notebook must be the same bytes on every run."""
    kept = []
    for out in outputs:
        if out.get("output_type") == "stream":
            text = "".join(out["text"]) if isinstance(out["text"], list) else out["text"]
            text = "".join(line for line in text.splitlines(keepends=True) if not line.startswith(VOLATILE))
            if not text:
                continue
            out = dict(out, text=text)
        kept.append(out)
    return kept


def modules_cell(path: Path) -> dict:
    """A last cell that writes the sorted forceest modules loaded by the stage to ``path`` and closes the stage's
    worker processes, waiting for them (:func:`forceest.base.compute.release`: Jupyter ends a kernel without Python's
    exit handlers, and a worker's CPU time counts in the stage's record only once it is waited for); then dropped."""
    code = ("import json as _json, sys as _sys\n"
            f"open({str(path)!r}, 'w').write(_json.dumps(sorted(m for m in _sys.modules "
            "if m == 'forceest' or m.startswith('forceest.'))))\n"
            "if 'forceest.base.compute' in _sys.modules:\n    _sys.modules['forceest.base.compute'].release()")
    return {"cell_type": "code", "metadata": {"tags": [MODULES_TAG]}, "id": MODULES_TAG, "execution_count": None,
            "outputs": [], "source": code}


def clean(nb: dict, output: str, stage: str, parameters: dict) -> dict:
    """Drop run-dependent metadata, redact absolute paths, put a title cell first."""
    meta = nb.setdefault("metadata", {})
    pm = meta.get("papermill", {})
    meta["papermill"] = {k: pm[k] for k in KEEP_PAPERMILL if k in pm}
    meta["papermill"]["output_path"] = output
    import tempfile

    roots = sorted({str(Path.cwd().resolve()), str(Path.cwd())}, key=len, reverse=True)
    replacements = [(r + os.sep, "") for r in roots if len(r) > 1] + [(r, ".") for r in roots if len(r) > 1]
    others = [(sys.prefix, "<python prefix>"), (sys.base_prefix, "<python base prefix>"),
              (tempfile.gettempdir(), "<tmp>"), (str(Path.home()), "~")]
    replacements += sorted(((str(Path(a)), b) for a, b in others if len(str(Path(a))) > 1),
                           key=lambda r: len(r[0]), reverse=True)
    nb["cells"] = [c for c in nb["cells"] if MODULES_TAG not in c.get("metadata", {}).get("tags", [])]
    for cell in nb["cells"]:
        md = cell.get("metadata", {})
        for key in ("papermill", "execution", "ExecuteTime"):
            md.pop(key, None)
        if "injected-parameters" in md.get("tags", []):
            cell["id"] = "injected-parameters"  # papermill gives it a random id on every run
        cell["outputs"] = _drop_volatile(_coalesce(cell.get("outputs", []))) if cell["cell_type"] == "code" else []
        if cell["cell_type"] != "code":
            cell.pop("outputs", None)
        for out in cell.get("outputs", []):
            if "text" in out:
                out["text"] = _scrub("".join(out["text"]) if isinstance(out["text"], list) else out["text"],
                                     replacements)
            for mime in ("text/plain", "text/html", "text/markdown", "image/svg+xml"):
                data = out.get("data", {})
                if mime in data:
                    value = "".join(data[mime]) if isinstance(data[mime], list) else data[mime]
                    data[mime] = _scrub(value, replacements)
    injected = any("injected-parameters" in c.get("metadata", {}).get("tags", []) for c in nb["cells"])
    note = (f"*Stage `{stage}`: `{pm.get('input_path', '')}` as executed by `dvc repro` through papermill; "
            + ("its values are in the cell after the defaults (tagged `injected-parameters`).*" if injected else
               "its command passes no values: the defaults below, and the params file they name, are what ran.*"))
    for cell in nb["cells"]:  # the notebook's own title, made unique per stage (one page per robot)
        src = "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]
        if cell["cell_type"] == "markdown" and src.startswith("# "):
            head, _, rest = src.partition("\n")
            cell["source"] = f"{head} — `{stage}`\n\n{note}\n{rest}"
            break
    else:
        nb["cells"].insert(0, {"cell_type": "markdown", "metadata": {}, "id": "forceest-title",
                               "source": f"# `{stage}`\n\n{note}"})
    return nb


class LoopbackError(OSError):
    """The kernel cannot be reached: Jupyter talks to it over TCP on 127.0.0.1."""


def check_loopback(timeout: float = 2.0) -> None:
    """Open and connect a TCP socket on 127.0.0.1, as Jupyter will; a clear LoopbackError if that fails
    (instead of papermill's "Kernel didn't respond in 60 seconds")."""
    import socket

    try:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as server:
            server.bind(("127.0.0.1", 0))
            server.listen(1)
            with socket.create_connection(server.getsockname(), timeout=timeout):
                pass
    except OSError as exc:
        raise LoopbackError(f"Jupyter kernels need the loopback interface (127.0.0.1), and a TCP connection "
                            f"to it failed ({exc.strerror or exc}); bring it up, e.g. `ip link set lo up`") from None


#: what the kernel imports as it starts, while this process imports papermill: what every stage's notebook imports
#: first (the package before numpy: its CPU pins, ``forceest.base.compute``), so nothing a stage would not load
KERNEL_PRELOAD = ("import forceest", "import pandas")


def start_kernel():
    """The stage's kernel, started before papermill is imported: its start (~1 s) and its first imports run on the
    other core while this process imports papermill and nbformat (~1 s), instead of one after the other. papermill
    runs the notebook in it (``km=``); :func:`run` shuts it down. Launched as nbclient launches its own (no IPython
    history file), with the asynchronous client nbclient polls, so a kernel that dies mid-cell fails the stage at
    once (``DeadKernelError``) instead of leaving it waiting for a reply."""
    from jupyter_client.manager import KernelManager

    km = KernelManager(kernel_name="python3", client_class="jupyter_client.asynchronous.AsyncKernelClient")
    try:
        km.start_kernel(extra_arguments=["--HistoryManager.hist_file=:memory:",
                                         *(f"--IPKernelApp.exec_lines={line}" for line in KERNEL_PRELOAD)])
    except BaseException:
        _stop(km)
        raise
    return km


def _stop(km) -> None:
    """Kill the kernel if it still has a process (alive or dead) and remove its connection file."""
    if km.has_kernel:
        km.shutdown_kernel(now=True)


def run(notebook: Path, output: Path, parameters: dict, stage: str, timings: Path | None = None) -> Path:
    """Execute ``notebook`` into ``output`` (atomically, byte-stably); the stage's wall and CPU seconds, from the
    kernel's start to its exit, go to ``timings``."""
    check_loopback()
    for key, value in KERNEL_ENV.items():
        os.environ.setdefault(key, value)
    t0, cpu0 = time.perf_counter(), _children_cpu()
    km = start_kernel()
    try:
        return _run(km, notebook, output, parameters, stage, timings, t0, cpu0)
    finally:
        _stop(km)  # a failed run: the kernel was not shut down (a finished one has no process left)


def _run(km, notebook: Path, output: Path, parameters: dict, stage: str, timings: Path | None, t0: float,
         cpu0: float) -> Path:
    import nbformat
    import papermill

    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    partial = output.with_name(f".{output.stem}.partial.ipynb")
    failed = output.with_name(f"{output.stem}.failed.ipynb")
    for stale in (partial, failed, output):
        stale.unlink(missing_ok=True)
    timings = Path("results") / "timings" if timings is None else timings
    timings.mkdir(parents=True, exist_ok=True)
    source = json.loads(Path(notebook).read_text())
    source["cells"].append(modules_cell((timings / f"{output.stem}.modules.json").resolve()))
    staged = output.with_name(f".{output.stem}.input.ipynb")
    staged.write_text(json.dumps(source))
    try:
        papermill.execute_notebook(str(staged), str(partial), parameters=parameters, kernel_name="python3",
                                   progress_bar=False, km=km)
    except BaseException:
        staged.unlink(missing_ok=True)
        if partial.exists():
            os.replace(partial, failed)
            print(f"runner: {stage}: the notebook failed; the partial run is {failed}", file=sys.stderr)
        raise
    km.shutdown_kernel()  # before the clock stops: its CPU seconds are counted once it has exited
    seconds, cpu = time.perf_counter() - t0, _children_cpu() - cpu0
    staged.unlink(missing_ok=True)
    executed = json.loads(partial.read_text())
    executed["metadata"].setdefault("papermill", {})["input_path"] = str(notebook)
    nb = clean(executed, output.as_posix(), stage, parameters)
    node = nbformat.from_dict(nb)
    partial.write_text(nbformat.writes(node) + "\n")
    os.replace(partial, output)
    from forceest.base import io

    io.write_json(timings / f"{output.stem}.json",
                  {"stage": stage, "notebook": str(notebook), "seconds": round(seconds, 2),
                   "cpu_seconds": round(cpu, 2), "cores_busy": round(cpu / seconds, 2) if seconds > 0 else None,
                   "finished_utc": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")})
    return output


def _children_cpu() -> float:
    """CPU seconds (user + system) of this process's finished children: the kernel, and the worker processes it
    waited for (a stage's ``cpu_seconds`` / ``seconds`` is how many cores it kept busy)."""
    import resource

    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m forceest.app.runner", description=__doc__.split("\n")[0])
    ap.add_argument("notebook", type=Path)
    ap.add_argument("output", type=Path)
    ap.add_argument("--stage", required=True, help="the DVC stage name, for the title and the timings")
    ap.add_argument("-p", "--parameter", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"))
    ap.add_argument("-y", "--yaml", action="append", default=[], help="parameters as a YAML mapping")
    args = ap.parse_args(argv)
    import yaml

    params: dict = {}
    for text in args.yaml:
        extra = yaml.safe_load(text)
        if not isinstance(extra, dict):
            ap.error(f"-y: expected a YAML mapping, got {text!r}")
        params.update(extra)
    for name, value in args.parameter:
        params[name] = resolve_type(value)
    try:
        run(args.notebook, args.output, params, args.stage)
    except LoopbackError as exc:
        print(f"runner: {args.stage}: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # papermill has printed the cell's traceback already
        lines = str(exc).strip().splitlines() or [""]
        print(visible(f"runner: {args.stage}: {type(exc).__name__}: {lines[-1][:300]}"), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
