"""End to end: the smoke variant with real `dvc repro` in a copy of the repo, then the book in Chromium."""

from __future__ import annotations

import difflib
import http.server
import json
import os
import re
import shutil
import socketserver
import subprocess
import sys
import threading
from pathlib import Path
from urllib.parse import unquote, urlparse

import pandas as pd
import pytest

from forceest.report.seeds import MIXED

REPO = Path(__file__).resolve().parents[1]
#: Chromium's own background services (component updater, clock, sign-in): they ignore the
#: --disable-* flags when a proxy is set, and no page of the book names them.
CHROMIUM_SERVICES = {"update.googleapis.com", "clients2.google.com", "accounts.google.com",
                     "redirector.gvt1.com", "clientservices.googleapis.com"}
pytestmark = pytest.mark.slow

TABLES = ("table1_filter", "table2_benchmark", "table3_pid_gains", "table2_extended_wide")
FIGURES = ("fig1_setup", "fig2_lstm", "fig3_filter", "fig4_methods", "fig5_transient",
           "fig6_pid_position", "fig7_pid_structure", "fig8_sensitivity", "fig9_filters", "fig10_transfer",
           "fig11_curve", "fig12_anatomy")
OUTPUTS = ("data", "models", "results", "book/_build", "book/generated", ".dvc/cache")


CHROMIUMS = ("chromium", "chromium-browser", "google-chrome")


def _env(path: str | None = None) -> dict:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{path or env.get('PATH', '')}"
    return env


def _path_without_chromium(tmp: Path) -> str:
    """PATH with each folder that holds a Chromium replaced by a folder of links to everything else in it."""
    dirs = []
    for i, d in enumerate(os.environ.get("PATH", "").split(os.pathsep)):
        folder = Path(d)
        if not any((folder / n).exists() for n in CHROMIUMS):
            dirs.append(d)
            continue
        shadow = tmp / f"path{i}"
        shadow.mkdir(parents=True)
        for f in folder.iterdir():
            if f.name not in CHROMIUMS:
                (shadow / f.name).symlink_to(f)
        dirs.append(str(shadow))
    return os.pathsep.join(dirs)


def _run(cmd: list[str], cwd: Path, timeout: int = 1800, path: str | None = None) -> str:
    r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env=_env(path), timeout=timeout)
    assert r.returncode == 0, f"{' '.join(cmd)} failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r.stdout + r.stderr


def _copy_tree(dest: Path, variant: str = "smoke") -> None:
    files = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=REPO,
                           capture_output=True, text=True, check=True).stdout.split()
    for f in files:
        src = REPO / f
        if src.is_file():
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / f)
    shutil.copy(dest / "params" / f"{variant}.yaml", dest / "params.yaml")
    git = ["git", "-c", "user.name=forceest-test", "-c", "user.email=test@localhost"]
    subprocess.run(["git", "init", "-q"], cwd=dest, check=True)
    subprocess.run(["git", "add", "-A"], cwd=dest, check=True)
    subprocess.run([*git, "commit", "-q", "-m", variant], cwd=dest, check=True)


@pytest.fixture(scope="module")
def smoke_repo(tmp_path_factory) -> Path:
    """A committed copy of the working tree running the smoke variant. It is reproduced from nothing in two
    different folders (different absolute paths) at the same time, each loading the machine for the other, the
    first by `dvc repro` without Chromium on PATH (so its book has no PDF), the second by the lanes of `make
    repro` (`forceest.app.repro`): both dvc.lock files must be the same bytes. The tests go on in the second copy."""
    from forceest.book import links

    first, second = tmp_path_factory.mktemp("repo_a"), tmp_path_factory.mktemp("repo_b")
    no_browser = _path_without_chromium(tmp_path_factory.mktemp("path"))
    for dest in (first, second):
        _copy_tree(dest)
    # both run at once, the first by one `dvc repro` (one stage at a time), the second as `make repro` runs it:
    # `python -m forceest.app.repro`, two stages at once; each loads the machine for the other
    runs = [(dest, subprocess.Popen(cmd, cwd=dest, env=_env(path), stdout=subprocess.PIPE,
                                    stderr=subprocess.STDOUT, text=True))
            for dest, path, cmd in ((first, no_browser, ["dvc", "repro"]),
                                    (second, None, [sys.executable, "-m", "forceest.app.repro", "-j", "2"]))]
    for dest, proc in runs:  # a guard against a hang, not a timing: on CI's AVX2-only machine these took > 1800 s
        out, _ = proc.communicate(timeout=3600)
        (dest / "repro.log").write_text(out)
        assert proc.returncode == 0, f"dvc repro in {dest.name} failed:\n{out[-4000:]}"
    html = first / "book" / "_build" / "html"
    problems, checked = links.check(html)
    (second / "first.book.json").write_text(json.dumps({
        "problems": [str(p) for p in problems], "checked": checked, "pdf": (html / "forceest-book.pdf").exists(),
        "intro": (html / "generated" / "intro.html").read_text()}))
    (second / "first.dvc.lock").write_bytes((first / "dvc.lock").read_bytes())
    (second / "second.dvc.lock").write_bytes((second / "dvc.lock").read_bytes())
    shutil.rmtree(first, ignore_errors=True)
    return second


def test_two_fresh_runs_give_the_same_dvc_lock(smoke_repo):
    first = (smoke_repo / "first.dvc.lock").read_text()
    second = (smoke_repo / "second.dvc.lock").read_text()
    assert first == second, "dvc.lock differs between two fresh runs:\n" + "\n".join(
        ln for ln in difflib.unified_diff(first.splitlines(), second.splitlines(), lineterm="", n=1))[:3000]
    assert "book/_build/manifest.json" in second and "models/si" in second


def test_a_book_built_without_chromium_has_no_dead_link(smoke_repo):
    """No Chromium on PATH: no PDF, and the intro says so instead of linking to a file that is not there."""
    first = json.loads((smoke_repo / "first.book.json").read_text())
    assert not first["pdf"]
    assert first["problems"] == [] and first["checked"] > 1000, first["problems"][:10]
    assert "No PDF in this build: Chromium was not installed" in first["intro"]
    assert "forceest-book.pdf" not in first["intro"]


def test_every_local_link_of_the_built_book_resolves_and_nothing_loads_from_the_network(smoke_repo):
    from forceest.book import links

    html = smoke_repo / "book" / "_build" / "html"
    problems, checked = links.check(html)
    assert problems == [] and checked > 1000, [str(p) for p in problems[:10]]
    assert 'href="../forceest-book.pdf"' in (html / "generated" / "intro.html").read_text()
    # the checker sees what it must: a dead link, a missing anchor and a script from another host
    page = html / "generated" / "robots.html"
    page.write_text(page.read_text().replace("</body>", '<a href="nowhere.html">x</a><a href="data.html#no-such-id">'
                                             'y</a><script src="https://cdn.example/x.js"></script></body>'))
    try:
        whys = sorted(p.why for p in links.check(html)[0])
    finally:
        page.write_text(page.read_text().replace('<a href="nowhere.html">x</a><a href="data.html#no-such-id">y</a>'
                                                 '<script src="https://cdn.example/x.js"></script>', ""))
    assert whys == ["loaded from the network", "no id 'no-such-id' in data.html", "no such file"], whys


def _text(html: str) -> str:
    from html import unescape

    return re.sub(r"\s+", " ", unescape(re.sub(r"<[^>]+>", " ", html)))


def _page_text(html: str) -> str:
    """What a reader reads on a built page: its text, outputs of the notebooks included, without scripts, styles
    and the notebooks' input code cells (code names columns as the recordings' schema does: ``truth_Fx`` is the
    F/T sensor's column there)."""
    from html.parser import HTMLParser

    void = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track", "wbr"}

    class Text(HTMLParser):
        def __init__(self):
            super().__init__(convert_charrefs=True)
            self.out, self.skip = [], 0

        def handle_starttag(self, tag, attrs):
            if tag in void:
                return
            classes = (dict(attrs).get("class") or "").split()
            if self.skip or tag in ("script", "style") or "cell_input" in classes:
                self.skip += 1

        def handle_endtag(self, tag):
            if self.skip and tag not in void:
                self.skip -= 1

        def handle_data(self, data):
            if not self.skip:
                self.out.append(data)

    parser = Text()
    parser.feed(html)
    return " ".join(parser.out)


def test_no_built_page_shows_template_syntax_nan_or_calls_the_sensor_truth(smoke_repo):
    html = smoke_repo / "book" / "_build" / "html"
    pages = [p for p in html.rglob("*.html") if "_static" not in p.parts and not p.name.startswith("search")]
    assert len(pages) >= 15
    bad = {}
    for page in pages:
        text = _page_text(page.read_text())
        for pattern in (r"\{\{", r"\{%", r"%\}", r"(?i)\bnan\b", r"(?i)\btruth"):
            for m in re.finditer(pattern, text):
                bad.setdefault(page.relative_to(html).as_posix(), []).append(text[max(0, m.start() - 60):m.end() + 40])
    assert not bad, "\n".join(f"{p}: {hits[:3]}" for p, hits in sorted(bad.items()))
    # every citation resolved: an unresolved one renders as an empty span (all of them did while the bibliography
    # was a bullet list, which sphinxcontrib-bibtex resolves no citation against)
    empty = {p.relative_to(html).as_posix() for p in pages if re.search(r'class="bibtex-citation"[^>]*></span>',
                                                                        p.read_text())}
    assert not empty, sorted(empty)
    assert "study of Yang et al." in _text((html / "generated" / "intro.html").read_text())


def test_the_readme_and_every_help_link_to_pages_and_anchors_of_the_built_book(smoke_repo):
    from forceest.app import cli
    from test_readme import BOOK_HTML, _links

    for link in _links():
        if link.startswith(BOOK_HTML):
            page, _, anchor = link.partition("#")
            target = smoke_repo / page
            assert target.is_file(), f"README links to {link}: not in the built book"
            assert not anchor or f'id="{anchor}"' in target.read_text(), f"README links to {link}: no such anchor"
    manual = (smoke_repo / cli.MANUAL).read_text()
    for command in ("simulate", "ingest", "train", "estimate", "evaluate"):
        assert f'id="forceest-{command}"' in manual, f"{cli.MANUAL}: no section for forceest {command}"


def test_the_intro_opens_with_the_headline_the_results_give(smoke_repo):
    """The first screen of the book: the claim score and Table II against the paper, recomputed here from
    claims.csv and table2_extended.csv (not from the report's own counts)."""
    import numpy as np

    from forceest.base import paper

    intro = (smoke_repo / "book" / "_build" / "html" / "generated" / "intro.html").read_text()
    head = _text(intro[:intro.index("What is re-run")])
    claims = pd.read_csv(smoke_repo / "results" / "claims.csv")
    oos = claims[claims["role"] == "out_of_sample"]
    hold = int((oos["verdict"] == "holds").sum())
    robust = int(((oos["verdict"] == "holds") & (oos["robust"] == "yes")).sum())
    seeds = int(oos["seeds"].min())
    assert seeds == 2 and (oos["seeds"] == seeds).all()  # smoke: the main run and one replicate
    assert (f"out of sample: {hold} of {len(oos)} hold on every one of {seeds} run seeds ({robust} of them "
            "robustly") in head, head
    ext = pd.read_csv(smoke_repo / "results" / "tables" / "table2_extended.csv")
    cells = ext[(ext["protocol"] == "paper") & ext["method"].isin(["measured_only", "bias", "vector_search", "lstm"])
                & ~ext["row"].str.startswith("Ave")]
    ratio = np.array([r.rmse / paper.TABLE2[r.row][paper.TABLE2_COLUMNS.index(r.method)] for r in cells.itertuples()])
    assert len(ratio) == 24
    within = int(((ratio >= 1 / 1.5) & (ratio <= 1.5)).sum())
    factor = float(np.exp(np.median(np.abs(np.log(ratio)))))
    assert (f"Table II (24 cells: six axis rows × four methods; the main run): {within} within a factor of 1.5 of "
            "the paper's value") in head, head
    assert f"the median cell is off by a factor of {factor:.2f}" in head, head
    assert "Averaged over the run seeds:" in head, head
    assert "Data: SIMULATED" in head and "Calibrated" in head


def test_each_stage_loaded_only_code_it_declares(smoke_repo):
    """Independent of the static analysis: the runner records the forceest modules each notebook really
    loaded (results/timings/*.modules.json); every one of their files must be a declared dependency."""
    from stage_deps import files
    from test_stage_deps import _covered, _deps, _stages

    checked = 0
    for name, st in _stages(smoke_repo).items():
        out = re.search(r"results/notebooks/([\w.-]+)\.ipynb", st["cmd"])
        if not out:
            continue
        loaded = json.loads((smoke_repo / "results" / "timings" / f"{out.group(1)}.modules.json").read_text())
        assert "forceest.app.pipeline" in loaded or "forceest.base.config" in loaded, (name, loaded)
        missing = sorted(f for f in files(loaded) if not _covered(f, _deps(st)))
        assert not missing, f"stage {name} loaded {missing} without declaring them in dvc.yaml"
        checked += 1
    assert checked >= 20


def test_the_learning_curve_has_every_point_a_law_and_its_section_in_the_book(smoke_repo):
    """Issue 22: every (robot, replicate, size, method) of the smoke variant's curve, the NN at every budget of
    its epoch axis, the main run's cell as a point of the same curve (equal to Table II's), a law per robot with
    its interval and the paper's cell beside it, and the comparison page's section with the figure, the tables
    and the statement of what this build did not run."""
    import yaml

    from forceest.base.names import TRANSFER_METHODS

    raw = yaml.safe_load((smoke_repo / "params.yaml").read_text())
    cp = raw["curve"]
    tab = smoke_repo / "results" / "tables"
    pts = pd.read_csv(tab / "curve_points.csv", dtype={"replicate": str})
    cur = pts[pts["replicate"] != "main"]
    per = cur[cur["data_axis"]].groupby(["robot", "method", "minutes"])["replicate"].nunique()
    assert len(per) == 2 * len(TRANSFER_METHODS) * len(cp["minutes"]) and (per == cp["replicates"]).all()
    ep = cur[cur["epoch_axis"]]
    assert set(ep["epochs"]) == set(cp["epochs"]) | {raw["lstm"]["epochs"]}
    assert set(ep["minutes"]) == {cp["epoch_minutes"]}
    t2 = pd.read_csv(tab / "table2_benchmark.csv").set_index("row")
    main = pts[(pts["replicate"] == "main") & (pts["method"] == "lstm")].set_index("robot")["rmse"]
    assert main["classic"] == pytest.approx(t2.loc["Ave Cls", "lstm"], abs=1e-12)
    assert main["si"] == pytest.approx(t2.loc["Ave Si", "lstm"], abs=1e-12)
    fits = pd.read_csv(tab / "curve_fit.csv")
    nn = fits[(fits["method"] == "lstm") & (fits["axis"] == "minutes")].set_index("robot")
    assert set(nn.index) == {"classic", "si"} and (nn["ci_low"] <= nn["ci_high"]).all()
    assert list(nn.loc[["classic", "si"], "paper"]) == [0.96, 2.16]
    page = _text((smoke_repo / "book" / "_build" / "html" / "generated" / "comparison.html").read_text())
    assert "the training budget (a learning curve)" in page and "fig11_curve" in page
    assert f"Not run here: sizes above {max(cp['minutes']):g} min" in page and "params/curve.yaml" in page
    for robot in ("Classic", "Si"):
        assert f"{robot}, NN, 50 min of free space" in page, robot


def test_repro_makes_every_declared_output(smoke_repo):
    res = smoke_repo / "results"
    for t in TABLES:
        for ext in (".csv", ".md", ".tex"):
            assert (res / "tables" / f"{t}{ext}").stat().st_size > 0
    for f in FIGURES:
        for ext in (".png", ".svg", ".csv"):
            assert (res / "figures" / f"{f}{ext}").stat().st_size > 0
    t2 = pd.read_csv(res / "tables" / "table2_benchmark.csv")
    assert list(t2.columns) == ["row", "measured_only", "bias", "vector_search", "lstm", "range", "pct_of_range"]
    assert list(t2["row"]) == ["Fx Cls", "Fy Cls", "Fz Cls", "Ave Cls", "Fx Si", "Fy Si", "Fz Si", "Ave Si"]
    assert t2.drop(columns="row").notna().all().all()
    comp = pd.read_csv(res / "paper_comparison.csv")
    # every number of the paper we measure: Table II (48), Table I (6), claims 4–6 (9); Table III is an input
    assert (comp["paper"].notna() & comp["ours"].notna()).sum() == 63
    assert not comp["item"].str.startswith("Table III").any()
    claims = pd.read_csv(res / "claims.csv")
    assert set(claims["verdict"]) <= {"holds", "does not hold", MIXED} and len(claims) >= 20  # mixed: across seeds
    assert set(claims["role"]) == {"calibration", "out_of_sample"}
    assert claims["reason"].str.len().min() > 10 and claims["tolerance"].notna().all()
    rmse_claims = claims[claims["id"].str.match(r"^[1-4]")]
    assert rmse_claims.drop(index=rmse_claims.index[rmse_claims["id"] == "3b"])["ci_low"].notna().all()
    # Table II is the paper's protocol: the Classic NN cell is the unfiltered NN of the extended table
    ext = pd.read_csv(res / "tables" / "table2_extended.csv")
    cell = ext[(ext["row"] == "Ave Cls") & (ext["method"] == "lstm") & ~ext["filtered"]]
    assert cell["protocol"].item() == "paper"
    assert abs(cell["rmse"].item() - t2.loc[t2["row"] == "Ave Cls", "lstm"].item()) < 1e-9
    si_cell = ext[(ext["row"] == "Ave Si") & (ext["method"] == "lstm") & ext["filtered"]]
    assert abs(si_cell["rmse"].item() - t2.loc[t2["row"] == "Ave Si", "lstm"].item()) < 1e-9
    assert {"oracle", "vector_search_scaled", "model_based", "hybrid"} <= set(ext["method"])
    # beyond the paper: the filter study, unit-to-unit transfer, the identified parameters
    filters = pd.read_csv(res / "tables" / "filters.csv")
    assert {"sma", "ema", "one_euro", "kalman"} == set(filters["family"]) and filters["rmse_ave"].notna().all()
    assert set(filters["robot"]) == {"classic", "si"} and filters["pareto"].any()
    transfer = pd.read_csv(res / "tables" / "unit_transfer.csv")
    assert {"matched", "transfer", "fine-tuned"} == set(transfer["scenario"])
    assert {"lstm", "hybrid", "model_based", "bias", "vector_search"} <= set(transfer["method"])
    ident = pd.read_csv(res / "tables" / "identified_parameters.csv")
    assert len(ident) == 2 * 84 and ident["true"].notna().all()
    from forceest.app.pipeline import (
        DIAGNOSTICS,  # computed by the diagnostics stage, copied (not recomputed) by report
    )

    for name in DIAGNOSTICS:
        assert (res / "tables" / f"{name}.csv").read_bytes() == (res / "diagnostics" / f"{name}.csv").read_bytes()
    sens = pd.read_csv(res / "tables" / "sensitivity.csv")
    assert {"si_friction", "sense_noise", "contact_speed", "ft_calibration_deg"} == set(sens["factor"])
    assert sens["rmse"].notna().all() and set(sens["robot"]) == {"classic", "si"}
    # the sweep's base is the main run: every factor's base level has Table II's Ave cells
    from forceest.studies.sensitivity.design import FACTORS

    t2 = t2.set_index("row")
    for factor, (_, robots, base) in FACTORS.items():
        for robot in robots:
            cells = sens[(sens["factor"] == factor) & (sens["level"] == base) & (sens["robot"] == robot)
                         & (sens["axis"] == "Ave")].set_index("method")["rmse"]
            row = f"Ave {'Cls' if robot == 'classic' else 'Si'}"
            for m in ("measured_only", "bias", "vector_search", "lstm"):
                assert abs(cells[m] - t2.loc[row, m]) < 1e-9, (factor, robot, m)
    for name in ("reference_run", "known_load", "stand_ins", "recorded_units"):  # a lab's tables: none in sim
        assert len(pd.read_csv(res / "tables" / f"{name}.csv")) == 0, name
    metrics = json.loads((res / "metrics.json").read_text())
    assert "Ave_Si" in metrics["table2"] and metrics["claims"]
    assert (smoke_repo / "book" / "_build" / "html" / "index.html").is_file()
    # the calibration stage re-measured every calibration target on the smoke variant's fresh seeds
    from forceest.base import paper

    targets = pd.read_csv(res / "tables" / "calibration_targets.csv")
    assert set(targets["target"]) == set(paper.CALIBRATION_TARGETS) and targets["ours"].notna().all()
    assert (targets["ci_low"] <= targets["ours"]).all() and (targets["ours"] <= targets["ci_high"]).all()
    assert len(pd.read_csv(res / "tables" / "calibration.csv")) == 12


def test_a_stale_calibration_stops_the_pipeline(smoke_repo, tmp_path):
    """Change a declared world parameter: the calibration stage stops, naming it and `make calibrate`."""
    repo = tmp_path / "stale"
    shutil.copytree(smoke_repo, repo, ignore=shutil.ignore_patterns(".dvc", "data", "models", "results", "book"))
    text = (repo / "params.yaml").read_text()
    assert "    rest_fraction: 0.3\n" in text
    (repo / "params.yaml").write_text(text.replace("    rest_fraction: 0.3\n", "    rest_fraction: 0.5\n"))
    r = subprocess.run([sys.executable, "-m", "forceest.app.calibrate", "check", "--params", "params.yaml",
                        "--out", "cal"], cwd=repo, capture_output=True, text=True, env=_env())
    assert r.returncode == 2 and "teleop.rest_fraction" in r.stderr and "make calibrate" in r.stderr, r.stderr
    assert not (repo / "cal").exists()


def test_second_repro_runs_only_the_params_check_and_dvc_reads_metrics(smoke_repo):
    out = _run(["dvc", "repro"], smoke_repo)
    assert set(re.findall(r"Running stage '([^']+)'", out)) == {"params"}, out[-2000:]
    shown = _run(["dvc", "metrics", "show"], smoke_repo)
    assert "results/metrics.json" in shown and "Ave_Si" in shown


def _stages_listed(status: str) -> set[str]:
    return {ln[:-1] for ln in status.splitlines() if ln.endswith(":") and not ln.startswith((" ", "\t"))}


def test_a_reviewer_pulls_the_outputs_instead_of_recomputing(smoke_repo, tmp_path):
    """`dvc push` to a local-folder remote, then in a fresh clone `dvc pull` restores every output: `dvc status`
    lists nothing but the always-run params check, and `dvc repro` verifies it by running only that."""
    remote = tmp_path / "remote"
    _run(["dvc", "remote", "add", "--local", "-f", "-d", "reference", str(remote)], smoke_repo)
    _run(["dvc", "push"], smoke_repo)
    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "-q", str(smoke_repo), str(clone)], check=True)
    shutil.copy(smoke_repo / "dvc.lock", clone / "dvc.lock")  # the reference run's lock, as a commit would hold it
    _run(["dvc", "remote", "add", "--local", "-f", "-d", "reference", str(remote)], clone)
    _run(["dvc", "pull"], clone)
    for out in ("results/tables/table2_benchmark.csv", "results/claims.csv", "models/si/manifest.json",
                "results/figures/fig3_filter.svg", "book/_build/manifest.json"):
        assert (clone / out).read_bytes() == (smoke_repo / out).read_bytes(), out
    assert _stages_listed(_run(["dvc", "status"], clone)) <= {"params"}
    out = _run(["dvc", "repro"], clone)
    assert set(re.findall(r"Running stage '([^']+)'", out)) == {"params"}, out[-2000:]


@pytest.mark.parametrize("module", ["src/forceest/core/metrics.py", "src/forceest/data/preprocess.py",
                                    "src/forceest/sim/plant.py"])
def test_editing_a_module_makes_dvc_status_list_exactly_the_stages_that_run_it(smoke_repo, module):
    from test_stage_deps import stages_running

    path = smoke_repo / module
    text = path.read_text()
    path.write_text(text + "\n# an edit\n")
    try:
        listed = _stages_listed(_run(["dvc", "status"], smoke_repo))
    finally:
        path.write_text(text)
    expected = stages_running(module, smoke_repo)
    assert expected, f"no stage runs {module}?"
    assert listed - {"params"} == expected, (listed, expected)
    assert _stages_listed(_run(["dvc", "status"], smoke_repo)) <= {"params"}


def test_an_unknown_params_key_stops_dvc_repro_naming_it(smoke_repo):
    params = smoke_repo / "params.yaml"
    text = params.read_text()
    for bad, key in ((text.replace("filter: {k: 30}", "filter: {k: 30, kk: 3}"), "filter.kk"),
                     (text + "lsmt: {hidden: 8}\n", "lsmt")):
        assert bad != text
        params.write_text(bad)
        try:
            r = subprocess.run(["dvc", "repro"], cwd=smoke_repo, capture_output=True, text=True, env=_env())
        finally:
            params.write_text(text)
        assert r.returncode != 0 and f"{key}: unknown key" in r.stdout + r.stderr, r.stdout[-1500:] + r.stderr[-1500:]
        assert "Running stage 'data" not in r.stdout
        _run(["dvc", "repro", "params"], smoke_repo)  # DVC removed the stamp before the failed check
    assert _stages_listed(_run(["dvc", "status"], smoke_repo)) <= {"params"}


def test_a_figure_is_remade_alone_by_its_reproduce_command(smoke_repo):
    png = smoke_repo / "results" / "figures" / "fig3_filter.png"
    before, mtime = png.read_bytes(), png.stat().st_mtime_ns
    page = (smoke_repo / "book" / "generated" / "results.md").read_text()
    cmd = "dvc repro --force --single-item fig3_filter"
    assert cmd in page  # the command the book prints under the figure
    out = _run(cmd.split(), smoke_repo)
    assert set(re.findall(r"Running stage '([^']+)'", out)) == {"fig3_filter"}
    assert png.stat().st_mtime_ns != mtime and png.read_bytes() == before
    assert _stages_listed(_run(["dvc", "status"], smoke_repo)) <= {"params"}


def test_changing_filter_k_reruns_only_filter_and_what_follows(smoke_repo, tmp_path):
    params = smoke_repo / "params.yaml"
    table2 = smoke_repo / "results" / "tables" / "table2_benchmark.csv"
    before, lock = table2.read_text(), (smoke_repo / "dvc.lock").read_bytes()
    html, kept = smoke_repo / "book" / "_build" / "html", tmp_path / "html"
    shutil.copytree(html, kept, symlinks=True)  # the k = 30 book's HTML, which DVC does not keep (not an output)
    text = params.read_text()
    params.write_text(re.sub(r"filter: \{k: 30\}", "filter: {k: 10}", text))
    try:  # as `make repro` runs it: the stages DVC lists and what their changed outputs reach, two at once
        out = _run([sys.executable, "-m", "forceest.app.repro", "-j", "2"], smoke_repo)
    finally:
        params.write_text(text)
    try:
        ran = set(re.findall(r"Running stage '([^']+)'", out))
        # the sensitivity sweep scores the Si NN and vector search after the same SMA, so it depends on filter.k too
        # so does the transfer study (its scores after the SMA); the filter study keeps the paper's k = 30
        # and the learning curve (Table II's protocol: the Si NN and vector search after the SMA), and the
        # factorial design (each corner's RMSE after the SMA)
        assert ran == {"params", "filter@classic", "filter@si", "sensitivity@classic", "sensitivity@si", "transfer",
                       "curve@classic", "curve@si", "factorial@classic", "factorial@si", "diagnostics", "report",
                       "fig3_filter",
                       "fig4_methods", "fig8_sensitivity", "fig10_transfer", "fig11_curve", "fig12_anatomy",
                       "book"}, ran
        assert table2.read_text() != before  # k changed the NN column
    finally:  # back to k = 30 whatever failed (the later tests read this workspace): the k = 30 lock and its
        # outputs from the cache, and the HTML built from them, not a second run of the same stages (the fixture's
        # two runs show they repeat)
        (smoke_repo / "dvc.lock").write_bytes(lock)
        _run(["dvc", "checkout", "--force"], smoke_repo)
        shutil.rmtree(html)
        shutil.copytree(kept, html, symlinks=True)
    assert table2.read_text() == before
    assert _stages_listed(_run(["dvc", "status"], smoke_repo)) <= {"params"}  # every output is k = 30's again


def test_queued_experiments_run_on_two_workers_each_with_its_own_parameter_and_result(smoke_repo):
    """Sweeps and variants with DVC's own machinery (README, Variants): two experiments queued with other
    ``filter.k`` values, run by two queue workers at once, each recorded with its parameter and its own output;
    the workspace and its dvc.lock are left as they were."""
    import time

    import yaml

    lock = (smoke_repo / "dvc.lock").read_bytes()
    ws = next(o["md5"] for o in yaml.safe_load(lock)["stages"]["filter@classic"]["outs"]
              if o["path"] == "results/filtered/classic.parquet")
    for k in (5, 10):
        _run(["dvc", "exp", "run", "--queue", "-S", f"filter.k={k}", "filter@classic"], smoke_repo)
    _run(["dvc", "queue", "start", "-j", "2"], smoke_repo)
    deadline, status = time.monotonic() + 600, ""
    try:
        while time.monotonic() < deadline:
            status = _run(["dvc", "queue", "status"], smoke_repo)
            if "Queued" not in status and "Running" not in status:
                break
            time.sleep(3)
    finally:
        _run(["dvc", "queue", "stop"], smoke_repo)
    assert status.count("Success") == 2, status
    shown = subprocess.run(["dvc", "exp", "show", "--json"], cwd=smoke_repo, capture_output=True, text=True,
                           env=_env(), check=True).stdout
    results = {}
    for base in json.loads(shown):
        for exp in base.get("experiments") or []:
            for rev in exp["revs"]:
                data = rev["data"]
                k = data["params"]["params.yaml"]["data"]["filter"]["k"]
                results[k] = data["outs"]["results/filtered/classic.parquet"]["hash"]
    assert set(results) == {5, 10}, results
    assert len({results[5], results[10], ws}) == 3  # each k its own filtered forces, neither the workspace's
    assert (smoke_repo / "dvc.lock").read_bytes() == lock


# --- the book in a real browser -------------------------------------------------------------------

class _Log(http.server.SimpleHTTPRequestHandler):
    requests: list = []

    def log_message(self, *args):  # quiet
        pass

    def send_response(self, code, message=None):
        type(self).requests.append((unquote(urlparse(self.path).path), code))
        super().send_response(code, message)


class _Proxy(http.server.BaseHTTPRequestHandler):
    """Anything Chromium tries to fetch from outside localhost arrives here, is logged and refused."""

    seen: list = []

    def log_message(self, *args):
        pass

    def _refuse(self):
        type(self).seen.append(self.path)
        self.send_response(403)
        self.end_headers()

    do_GET = do_POST = do_HEAD = do_CONNECT = _refuse


def _serve(handler, directory: Path | None = None):
    h = handler if directory is None else (lambda *a, **k: handler(*a, directory=str(directory), **k))
    srv = socketserver.ThreadingTCPServer(("127.0.0.1", 0), h)
    srv.daemon_threads = True
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    return srv


def test_book_renders_in_headless_chromium(smoke_repo, tmp_path):
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        if os.environ.get("CI") or os.environ.get("FORCEEST_REQUIRE_BROWSER"):
            pytest.fail("Chromium is required here (CI): the book must be checked in a real browser")
        pytest.skip("Debian's chromium is not installed (.ci/run installs it)")
    html = smoke_repo / "book" / "_build" / "html"
    _Log.requests, _Proxy.seen = [], []
    site, proxy = _serve(_Log, html), _serve(_Proxy)
    base = f"http://127.0.0.1:{site.server_address[1]}"
    pages = sorted(p.relative_to(html).as_posix() for p in html.rglob("*.html")
                   if not p.name.startswith(("genindex", "search")) and "_static" not in p.parts)
    assert len(pages) >= 15
    math_pages, doms = 0, {}

    def load(url: str) -> str:
        r = subprocess.run(
            [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={tmp_path / 'profile'}", f"--proxy-server=http://127.0.0.1:{proxy.server_address[1]}",
             "--virtual-time-budget=15000", "--dump-dom", url],
            capture_output=True, text=True, timeout=120)
        assert "</html>" in r.stdout, f"{url}: no DOM ({r.stderr[-500:]})"
        return r.stdout

    try:
        for page in pages:
            dom = doms[page] = load(f"{base}/{page}")
            source = (html / page).read_text()
            if re.search(r'class="math', source):
                math_pages += 1
                assert "<mjx-container" in dom, f"{page}: math was not rendered by MathJax"
            for src in re.findall(r'<img[^>]+src="([^"]+)"', source):
                if src.startswith("data:"):
                    continue
                target = (html / page).parent / unquote(src.split("#")[0].split("?")[0])
                assert target.resolve().is_file(), f"{page}: figure {src} is missing"
            for href in re.findall(r'href="([^"#?]+)(?:[#?][^"]*)?"', source):
                if re.match(r"^[a-z]+:", href):
                    continue
                target = ((html / page).parent / unquote(href)).resolve()
                assert target.exists(), f"{page}: broken local link {href}"
        # follow the link under Fig. 3 to its executed notebook, as a reader clicking it would
        results = doms["generated/results.html"]
        hrefs = re.findall(r'<a[^>]+href="([^"]*09_figure_fig3_filter[^"]*)"', results)
        assert hrefs, "results page: no link from Fig. 3 to its executed notebook"
        from urllib.parse import urljoin

        target = load(urljoin(f"{base}/generated/results.html", hrefs[0]))
        title = re.search(r"<title>(.*?)</title>", target, re.S).group(1)
        assert "fig3_filter" in title and "<img" in target, title
    finally:
        site.shutdown()
        proxy.shutdown()
    assert math_pages >= 2
    # the provenance page names the commit the book was built from; the bibliography cites the paper
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=smoke_repo, capture_output=True, text=True).stdout.strip()
    assert head and head in doms["generated/provenance.html"]
    bib = doms["bibliography.html"]
    assert "Effectiveness Study" in bib and "2405.07453" in bib and "Pinocchio" in bib
    assert 'href="../forceest-book.pdf"' in doms["generated/intro.html"]
    pdf = html / "forceest-book.pdf"
    assert pdf.read_bytes()[:5] == b"%PDF-" and pdf.stat().st_size > 100_000
    # the executed notebooks show no warning and no absolute path of the machine that ran them
    for page, dom in doms.items():
        if page.startswith("generated/notebooks/"):
            text = re.sub(r"<[^>]+>", " ", dom)
            assert "Warning" not in text and "warnings.warn" not in text, f"{page} shows a warning"
            assert str(smoke_repo) not in dom and "/site-packages/" not in dom, f"{page} shows an absolute path"
    # Chromium asks for /favicon.ico on its own; every other request comes from the pages
    failed = [(p, c) for p, c in _Log.requests if c >= 400 and p != "/favicon.ico"]
    assert not failed, f"requests that failed: {failed[:10]}"
    svgs = [p for p, c in _Log.requests if p.endswith(".svg") and c == 200]
    assert any("fig4_methods" in p for p in svgs) and any("fig5_transient" in p for p in svgs), svgs
    hosts = {urlparse(u if "://" in u else f"https://{u}").hostname for u in _Proxy.seen}
    assert hosts <= CHROMIUM_SERVICES, f"requests left localhost: {sorted(hosts - CHROMIUM_SERVICES)}"
    # and no page asks for anything outside: no absolute URL in a loading attribute or CSS url()
    for f in html.rglob("*"):
        if f.suffix in (".html", ".css"):
            text = f.read_text(errors="ignore")
            loads = re.findall(r'<(?:script|img|link|iframe|source)[^>]+(?:src|href)="(https?://[^"]+)"', text)
            loads += re.findall(r"url\(['\"]?(https?://[^)'\"]+)", text)
            assert not loads, f"{f.relative_to(html)} loads {loads[:3]}"


def test_the_sweeps_levels_are_the_main_run_but_for_their_factor(smoke_repo):
    """What the sweep's levels rest on, at the main run's level of each factor: an arm level's arm, recordings and
    fits (built by the sweep's own functions) give the main run's forces exactly, on both arms; the contact set the
    contact levels record is the main run's; and the main run's estimators read back re-estimate its forces."""
    from forceest.base import compute, io
    from forceest.base.config import load_params
    from forceest.data import schema
    from forceest.studies.sensitivity import analysis as sensitivity

    params = load_params(smoke_repo / "params.yaml")
    # the contact set in a pinned worker, as the stage's units record it (and the data stage its recordings): this
    # process has this CPU's own numpy kernels, whose last bits may differ
    keep = ("truth", "measured_only", "bias", "vector_search_F", "lstm", "oracle")
    for robot, factor in (("si", "si_friction"), ("classic", "sense_noise")):
        main, _ = io.read_frame(smoke_repo / "results" / "estimates" / f"{robot}.parquet")
        cols = [c for c in main.columns if c.startswith(keep)]
        assert len(cols) == 18, cols
        ests, ct = sensitivity._fitted(params, robot, sensitivity._arm(params, robot, factor, 1.0))
        pd.testing.assert_frame_equal(sensitivity._estimated(params, ct, ests)[0][cols], main[cols], check_exact=True)
        prepared = schema.read_parquet(smoke_repo / "data" / "prepared" / robot / "contact.parquet")
        recorded = compute.process_map(sensitivity._contact, *[[v] * 2 for v in (params, robot, 1.0, 0.25)], workers=2)
        pd.testing.assert_frame_equal(recorded[0].frame, prepared.frame, check_exact=True)
        ests, ct, _ = sensitivity._main(params, robot, str(smoke_repo))
        pd.testing.assert_frame_equal(sensitivity._estimated(params, ct, ests)[0][cols], main[cols], check_exact=True)


def test_a_replicate_at_the_main_seed_is_the_main_run_and_the_claims_rest_on_every_seed(smoke_repo):
    """A replicate is the main pipeline under another seed: at the main run's seed it gives the main run's estimates
    exactly. The claims read the replicate as scored by the same functions (seed 1000 of the smoke run)."""
    import numpy as np

    from forceest.analysis import replicates
    from forceest.base import io, paper
    from forceest.base.config import load_params
    from forceest.core.estimation import filter_frame
    from forceest.report import claims as report_claims

    params = load_params(smoke_repo / "params.yaml")
    frame, meta, summary = replicates.run_seed(params, "classic", params.seed)
    main, main_meta = io.read_frame(smoke_repo / "results" / "estimates" / "classic.parquet")
    pd.testing.assert_frame_equal(frame, main, check_exact=True)
    assert meta == main_meta and len(summary["lstm"]) == 6
    analysis = json.loads((smoke_repo / "results" / "analysis.json").read_text())
    si = replicates.run_seed(params, "si", params.seed)[2]["analysis"]  # the Si: with the ablation of claim 7
    assert si["transient"]["si"] == analysis["transient"]["si"] and si["homing"]["si"] == analysis["homing"]["si"]
    assert si["ablation_effects"] == analysis["ablation_effects"]
    frames = {r: replicates.read(smoke_repo, r)[0] for r in params.robots}
    assert all(list(f) == [1000] for f in frames.values())
    filtered = {r: filter_frame(*f[1000], params.filter.k)[0] for r, f in frames.items()}
    rep = {c.id: c for c in report_claims.rmse_claims(filtered, 1000)}
    table = pd.read_csv(smoke_repo / "results" / "claims.csv").set_index("id")
    for cid in ("1a_classic", "1b_si", "2a", "3b", "4_Fx"):
        row = table.loc[cid]
        values = dict(part.split(": ") for part in row["seed_values"].split("; "))
        assert set(values) == {"0", "1000"} and row["seeds"] == 2
        assert float(values["1000"]) == pytest.approx(rep[cid].ours, rel=1e-3)
        assert row["ours"] == pytest.approx(np.mean([float(v) for v in values.values()]), rel=1e-3)
        assert row["ci_low"] <= row["ours"] <= row["ci_high"]
        assert np.isnan(row["boot_low"]) == (cid == "3b")  # a largest error has no bootstrap interval
    seeds = pd.read_csv(smoke_repo / "results" / "tables" / "table2_seeds.csv")
    assert len(seeds) == 2 * 4 * 4 and {"seed0", "seed1000"} <= set(seeds.columns)  # robots × rows × methods
    t2 = pd.read_csv(smoke_repo / "results" / "tables" / "table2_benchmark.csv").set_index("row")
    for r in seeds.itertuples():  # the main run's column is Table II's cell; the mean is the seeds' mean
        assert r.main == pytest.approx(t2.loc[r.row, r.method], rel=1e-9) and r.main == r.seed0
        assert r.mean == pytest.approx((r.seed0 + r.seed1000) / 2) and r.ci_low <= r.mean <= r.ci_high
        assert r.paper == paper.TABLE2[r.row][paper.TABLE2_COLUMNS.index(r.method)]
        assert r.within_1_5x == (1 / 1.5 <= r.mean / r.paper <= 1.5)
    assert set(seeds.loc[seeds["robot"] == "si", "column"]) == {"measured_only", "bias", "vector_search_sma",
                                                                   "lstm_sma"}  # the paper's protocol (FACTS §2c)
    unrot = pd.read_csv(smoke_repo / "results" / "tables" / "unrotated.csv")
    assert list(unrot["robot"]) == ["si", "si"] and unrot["Ave"].iloc[1] != pytest.approx(unrot["Ave"].iloc[0])


def test_the_factorial_base_corner_is_the_main_run_and_its_claims_are_rmse_claims(smoke_repo):
    """Corner 0 of replicate 0 (every factor at the main run's level, the run seed) gives the main run's Table II Ave
    cells, and the claims computed from its cells are those rmse_claims computes from the main run's contact sets.
    The smoke run has no factorial replicate: its stage wrote the design with no row, the report empty tables."""
    from forceest.base import io
    from forceest.base.config import load_params
    from forceest.report import claims as report_claims
    from forceest.studies.factorial import analysis as factorial
    from forceest.studies.factorial import tables as report_factorial

    params = load_params(smoke_repo / "params.yaml")
    cells = {r: pd.DataFrame(factorial.run_corner(params, r, 0, 0)) for r in params.robots}
    table2 = pd.read_csv(smoke_repo / "results" / "tables" / "table2_benchmark.csv")
    base = report_factorial.base_check(report_factorial.table2_cells(cells), table2)
    assert len(base) == 8 and (base["difference"].abs() <= 1e-12).all(), base
    frames = {r: io.read_frame(smoke_repo / "results" / "filtered" / f"{r}.parquet")[0] for r in params.robots}
    ours = {c.id: c.ours for c in report_claims.rmse_claims(frames, params.seed)}
    values = report_factorial.claim_values(cells)
    assert set(values) == set(report_factorial.RULES) and set(values) <= set(ours)
    for cid, v in values.items():
        assert v == pytest.approx(ours[cid], rel=1e-12, abs=1e-12), cid
    for r in params.robots:
        written, about = factorial.read(smoke_repo, r)
        assert len(written) == 0 and about["replicates"] == 0 and about["generator"].startswith("F = ABCDE")
    assert pd.read_csv(smoke_repo / "results" / "tables" / "factorial_effects.csv").empty


#: planted in every route from outside into the book: a file name, the recordings' metadata, params.yaml's variant
HOSTILE = "x`<img src=x onerror=alert(1)>`<script>alert(2)</script>\x1b]0;owned\x07[l](javascript:alert(3)){{ 50%}"


def test_hostile_text_from_params_metadata_and_file_names_reaches_the_book_as_text(smoke_repo, tmp_path):
    """Issue 40, family 1: a lab's file names (the recordings' ``origin`` metadata, shown once the data are not
    simulated) and ``variant:`` carrying a backtick, tags, an ESC sequence and a link render as their characters:
    no tag, no link, no control character in any rendered page, and the text itself on the pages that name it."""
    import pyarrow.parquet as pq
    import yaml
    from markdown_it.renderer import RendererHTML
    from myst_parser.config.main import MdParserConfig
    from myst_parser.parsers.mdit import create_md_parser

    from forceest.base.io import META_KEY
    from forceest.base.text import visible
    from forceest.book.builder import render

    root = tmp_path / "root"
    (root / "data" / "raw").mkdir(parents=True)
    for d in ("results", "models"):
        (root / d).symlink_to(smoke_repo / d)
    shutil.copytree(smoke_repo / "book", root / "book", ignore=shutil.ignore_patterns("_build", "generated"))
    shutil.copytree(smoke_repo / "params", root / "params")  # the variants page reads each variant's sizes
    for src in (smoke_repo / "data" / "raw").glob("*.parquet"):
        table = pq.read_table(src)
        meta = json.loads(table.schema.metadata[META_KEY])
        if src.stem.endswith(("_freespace", "_contact")):
            meta.update(source="real", origin=[f"lab/{HOSTILE}.csv", "lab/plain.csv"])
        md = {**table.schema.metadata, META_KEY: json.dumps(meta).encode()}
        pq.write_table(table.replace_schema_metadata(md), root / "data" / "raw" / src.name, write_page_checksum=True)
    params = yaml.safe_load((smoke_repo / "params.yaml").read_text())
    (root / "params.yaml").write_text(yaml.safe_dump({**params, "variant": HOSTILE}, allow_unicode=False))
    shutil.copy(smoke_repo / "dvc.yaml", root / "dvc.yaml")
    gen = render(root, root / "params.yaml")
    myst = create_md_parser(MdParserConfig(enable_extensions={"dollarmath", "amsmath", "colon_fence", "deflist"}),
                            RendererHTML)
    named = 0
    for page in sorted(gen.rglob("*.md")):
        source = page.read_text()
        raw = [t.content for b in myst.parse(source) for t in [b, *(b.children or [])]
               if t.type in ("html_inline", "html_block")]
        assert not [r for r in raw if re.search(r"onerror|<script|<img", r)], (page.name, raw)
        out = myst.render(source)
        assert "javascript:" not in re.sub(r">[^<]*<", "><", out), page.name  # in no attribute
        assert "\x1b" not in source and "\x07" not in source, page.name
        named += visible(HOSTILE) in _text(out)
    assert named >= 3, named  # the data line of each chapter, the lab's file table, the reproduced page
