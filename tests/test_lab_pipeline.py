"""End to end on a lab's files without an F/T sensor: ``params/lab.yaml`` (header-less CSV fixtures of
``tests/fixtures/lab``: two free-space runs, a run under a known load and the unloaded run of its trajectory), with
a second unit of the same kind, through `dvc repro` in a copy of the repo, the book included. The fixtures are
simulated, so the stand-ins have known answers: the load is (0.8, −0.5, 2.0) N and the loaded run starts 37
samples into the unloaded one."""

from __future__ import annotations

import copy
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from helpers import lab_csv
from test_pipeline_e2e import REPO, _copy_tree, _env

pytestmark = pytest.mark.slow
LOAD = (0.8, -0.5, 2.0)
DROP = 37
#: the chapters whose content needs the sensor: each must say it was not made, and why
SENSOR_PAGES = ("results", "comparison", "beyond")


@pytest.fixture(scope="module")
def lab_repo(tmp_path_factory) -> Path:
    """``params/lab.yaml`` as committed (the Classic's fixture files) plus a second unit of the Classic,
    ``classic_b``: an arm whose link masses and joint friction are scaled by 1 ± 0.1 (the transfer study's unit B),
    recorded the same way (free space, a loaded and an unloaded run); no sensor on either. One `dvc repro` for
    every test of this file."""
    from forceest.analysis.transfer import unit

    dest = tmp_path_factory.mktemp("lab_repo")
    _copy_tree(dest, "lab")
    psm_b = unit("classic", 0.1, 0)[0]
    lab = dest / "tests" / "fixtures" / "lab"
    for name, kw in {"b_freespace": dict(seed=21, seconds=30.0), "b_unloaded": dict(seed=23, seconds=15.0),
                     "b_loaded": dict(seed=23, seconds=15.0, payload=LOAD, drop=DROP)}.items():
        lab_csv(lab / f"{name}.csv", robot="classic", fmt="%.7g", psm=psm_b, **kw)
    params = yaml.safe_load((dest / "params.yaml").read_text())
    d = params["data"]
    params["robots"] = ["classic", "classic_b"]
    # the smoke variant's network and study sizes: what is tested is the route of a lab's files, not the paper's
    # network (lab.yaml trains it for 100 epochs) nor the simulated studies' sizes
    smoke = _smoke()
    for key in ("lstm", "sim", "sensitivity", "transfer", "curve"):
        params[key] = smoke[key]
    d["window"] = smoke["data"]["window"]  # the network's window: the curve's smallest size (6 s) holds 12 of smoke's

    def spec(name: str) -> dict:  # unit A's entry (format, mapping…) for another file, no YAML alias shared
        return {**copy.deepcopy(d["contact"]["classic"]), "path": f"tests/fixtures/lab/{name}.csv"}

    d["freespace"]["classic_b"] = [spec("b_freespace")]
    d["contact"]["classic_b"] = spec("b_loaded")
    d["reference"]["classic_b"] = spec("b_unloaded")
    d["known_force"]["classic_b"] = list(LOAD)
    (dest / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    r = subprocess.run(["dvc", "repro"], cwd=dest, env=_env(), capture_output=True, text=True, timeout=3600)
    (dest / "repro.log").write_text(r.stdout + r.stderr)
    assert r.returncode == 0, f"dvc repro (two units) failed:\n{(r.stdout + r.stderr)[-4000:]}"
    return dest


def _smoke() -> dict:
    return yaml.safe_load((REPO / "params" / "smoke.yaml").read_text())


def _tab(repo: Path, name: str) -> pd.DataFrame:
    return pd.read_csv(repo / "results" / "tables" / f"{name}.csv")


def test_the_lab_params_name_the_committed_fixtures_and_no_sensor():
    params = yaml.safe_load((REPO / "params" / "lab.yaml").read_text())
    assert params["data"]["source"] == "files"
    for kind in ("freespace", "contact", "reference"):
        specs = params["data"][kind]["classic"]
        for spec in specs if isinstance(specs, list) else [specs]:
            assert (REPO / spec["path"]).is_file(), spec["path"]
    import gzip

    with gzip.open(REPO / "tests" / "fixtures" / "lab" / "loaded.csv.gz", "rt") as fh:
        assert len(fh.readline().split(",")) == 21  # q, qd, tau of six joints and the jaw: no sensor columns


def test_the_stand_ins_recover_the_known_answers(lab_repo):
    info = _tab(lab_repo, "stand_ins").set_index("robot")
    assert list(info.index) == ["classic", "classic_b"]
    for robot, row in info.iterrows():
        assert row["lag_s"] == pytest.approx(DROP / 200) and row["alignment_corr"] > 0.999, robot
        # the loaded run adds exactly Jᵀ·[F, 0] to the efforts: the reference is the load at every sample
        np.testing.assert_allclose([row[f"reference_mean_{a}"] for a in ("Fx", "Fy", "Fz")], LOAD, atol=1e-3)
        np.testing.assert_allclose([row[f"known_{a}"] for a in ("Fx", "Fy", "Fz")], LOAD)
    keys = ["robot", "method", "filtered"]
    ref, known = (_tab(lab_repo, n).set_index(keys)["ave"] for n in ("reference_run", "known_load"))
    assert set(ref.index) == set(known.index) and len(ref) >= 2 * 14  # 7 methods, unfiltered and after the SMA
    np.testing.assert_allclose(ref.loc[known.index], known, rtol=0.05)  # the same error over nearly every sample
    readings = _tab(lab_repo, "readings")
    assert {"reference_run_best", "known_load_best"} <= set(readings["reading"])


def test_the_torque_space_table_and_no_sensor_tables(lab_repo):
    torque = _tab(lab_repo, "torque_space")
    assert set(torque["method"]) >= {"measured_only", "bias", "vector_search", "lstm"}
    assert (torque.filter(like="joint") > 0).all().all()
    for name in ("table1_filter", "table2_benchmark", "table2_extended", "filters"):
        assert len(_tab(lab_repo, name)) == 0, name  # scored against the sensor: written empty
    claims = pd.read_csv(lab_repo / "results" / "claims.csv")
    assert not claims["id"].str.match(r"^[1-4]").any()  # claims 1–4 need the sensor
    assert pd.read_csv(lab_repo / "results" / "figures" / "fig4_methods.csv").columns.tolist() == ["why"]


def test_every_page_says_real_names_the_files_and_the_sensor_pages_say_why(lab_repo):
    html = lab_repo / "book" / "_build" / "html" / "generated"
    pages = sorted(p for p in html.glob("*.html") if p.stem not in ("search", "genindex"))
    assert len(pages) >= 10
    for page in pages:
        text = page.read_text()
        assert "REAL recordings" in text, page.name
        if page.stem != "provenance":
            assert "loaded.csv.gz" in text and "unloaded.csv.gz" in text, page.name
    for name in SENSOR_PAGES:
        text = (html / f"{name}.html").read_text()
        assert "Not made in this build: no F/T sensor" in text and "has no F/T sensor columns" in text, name
    results = (html / "results.html").read_text()
    for table in ("reference_run", "known_load", "torque_space"):
        assert f'id="{table.replace("_", "-")}"' in results, table  # Sphinx's ids: - for _


def test_two_units_of_one_kind_give_the_unit_to_unit_table(lab_repo):
    df = _tab(lab_repo, "recorded_units")
    pairs = set(zip(df["train_unit"], df["test_unit"], strict=True))
    assert pairs == {("classic", "classic"), ("classic", "classic_b"), ("classic_b", "classic"),
                     ("classic_b", "classic_b")}
    assert set(df["measure"]) == {"torque", "force"} and set(df.loc[df["measure"] == "force", "against"]) == {
        "reference"}
    matched = df[df["scenario"] == "matched"]
    np.testing.assert_allclose(matched["ratio_to_matched"], 1.0)
    tr = df[(df["scenario"] == "transfer") & (df["measure"] == "torque")].set_index(["test_unit", "method"])
    # measured only predicts τ̂ = 0 whoever fitted it: its error on a unit does not depend on the other
    np.testing.assert_allclose(tr.xs("measured_only", level="method")["ratio_to_matched"], 1.0)
    assert tr["ratio_to_matched"].notna().all() and len(tr) == 2 * 7  # both directions, every method
    # the matched rows are the units' own stages: the torque column is the manifest's held-out RMSE
    torque = _tab(lab_repo, "torque_space").set_index(["robot", "method"])
    own = matched[matched["measure"] == "torque"].set_index(["test_unit", "method"])
    np.testing.assert_allclose(own["joint1"], torque.loc[own.index, "joint1"], rtol=1e-9)
    html = (lab_repo / "book" / "_build" / "html" / "generated" / "beyond.html").read_text()
    assert 'id="recorded-units"' in html
    assert "b_loaded.csv" in (lab_repo / "book" / "_build" / "html" / "generated" / "results.html").read_text()
