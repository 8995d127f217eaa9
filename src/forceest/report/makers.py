"""The figure stages' makers: each reads the inputs its registry entry (:mod:`forceest.report.registry`) declares
and calls one plotting function with the figure's stem (``results/figures/{id}``); ``dvc.yaml`` declares the same
inputs per stage. :func:`forceest.app.pipeline.figure_stage` runs one (a stage each, so a reviewer can remake one
alone).
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from forceest.base import io
from forceest.base.config import Params
from forceest.base.names import SIM, raw_path, source_label
from forceest.base.names import kind as arm_kind
from forceest.data import schema


def _frames(root: Path, robots: list[str], folder: str = "filtered") -> dict:
    return {r: io.read_frame(root / "results" / folder / f"{r}.parquet") for r in robots}


def _analysis(root: Path) -> dict:
    return json.loads((root / "results" / "analysis.json").read_text())


def _fig_setup(params: Params, root: Path, stem: Path) -> list[Path]:
    from forceest.report import figures
    from forceest.robots import PSM

    contact_q, anchors, sources = {}, {}, []
    for r in params.robots:
        path = raw_path(root, r, "contact")
        meta = schema.read_meta(path)
        sources.append(meta.get("source"))
        contact_q[r] = io.read_frame(path, columns=schema.Q)[0].iloc[0].to_numpy()  # only the pose
        if "anchor" in meta:
            anchors[r] = meta["anchor"]
    return figures.fig_setup({r: PSM.from_name(arm_kind(r)) for r in params.robots}, contact_q, anchors,
                             source_label(sources), stem)


def _fig_lstm(params: Params, root: Path, stem: Path) -> list[Path]:
    from forceest.report import figures

    configs = {r: json.loads((root / "models" / r / "lstm" / "config.json").read_text()) for r in params.robots}
    source = source_label(schema.read_meta(raw_path(root, r, "freespace")).get("source") for r in params.robots)
    return figures.fig_lstm({r: c["logs"] for r, c in configs.items()}, source, stem, configs[params.robots[0]]["hp"])


def _fig_filter(params: Params, root: Path, stem: Path) -> list[Path]:
    from forceest.core.metrics import has_sensor
    from forceest.report import figures

    main = "si" if "si" in params.robots else params.robots[0]
    frame, meta = io.read_frame(root / "results" / "filtered" / f"{main}.parquet")
    if not has_sensor(frame):
        return figures.not_made(stem, "The SMA on the NN (paper Fig. 3)")
    return figures.fig_filter(frame, meta, stem)


def _fig_methods(params: Params, root: Path, stem: Path) -> list[Path]:
    from forceest.core.metrics import has_sensor
    from forceest.report import figures

    frames = _frames(root, params.robots)
    if not all(has_sensor(f) for f, _ in frames.values()):
        return figures.not_made(stem, "The methods against the sensor (paper Fig. 4)")
    return figures.fig_methods(frames, stem)


def _fig_step(kind: str, key: str):
    def make(params: Params, root: Path, stem: Path) -> list[Path]:
        from forceest.report import figures

        recs = {arm_kind(r): schema.read_parquet(raw_path(root, r, kind)) for r in params.robots}  # simulated: per kind
        maker = figures.fig_transient if kind == "transient" else figures.fig_pid_position
        return maker(recs, _analysis(root)[key], stem)
    return make


def _fig_pid_structure(params: Params, root: Path, stem: Path) -> list[Path]:
    from forceest.report import figures, tables

    return figures.fig_pid_structure(tables.table3(), _analysis(root)["ablation"], stem)


def _fig_sensitivity(params: Params, root: Path, stem: Path) -> list[Path]:
    from forceest.report.studies import concat_csv, per_kind
    from forceest.studies.sensitivity import tables as sens

    return sens.fig_sensitivity(concat_csv(root, "sensitivity", per_kind(params.robots)), SIM, stem)


def _fig_filters(params: Params, root: Path, stem: Path) -> list[Path]:
    from forceest.report import beyond, figures
    from forceest.report.studies import concat_csv

    source = source_label(m.get("source") for _, m in _frames(root, params.robots, "estimates").values())
    study = concat_csv(root, "tradeoff", params.robots)
    return beyond.fig_filters(study, source, stem) if len(study) else figures.not_made(stem, "The filter study")


def _fig_transfer(params: Params, root: Path, stem: Path) -> list[Path]:
    from forceest.report import beyond

    return beyond.fig_transfer(pd.read_csv(root / "results" / "transfer" / "unit_transfer.csv"), stem)


def _fig_curve(params: Params, root: Path, stem: Path) -> list[Path]:
    from forceest.report import curve

    tab = root / "results" / "tables"
    pts = pd.read_csv(tab / "curve_points.csv", dtype={"replicate": str})
    return curve.fig_curve(pts, pd.read_csv(tab / "curve_fit.csv"), SIM, stem)


def _fig_anatomy(params: Params, root: Path, stem: Path) -> list[Path]:
    from forceest.report import anatomy

    tab = root / "results" / "tables"
    return anatomy.fig_anatomy(pd.read_csv(tab / "anatomy.csv"), pd.read_csv(tab / "sma_split.csv"), stem)


MAKERS = {
    "fig1_setup": _fig_setup, "fig2_lstm": _fig_lstm, "fig3_filter": _fig_filter, "fig4_methods": _fig_methods,
    "fig5_transient": _fig_step("transient", "transient"), "fig6_pid_position": _fig_step("pid_step", "homing"),
    "fig7_pid_structure": _fig_pid_structure, "fig8_sensitivity": _fig_sensitivity, "fig9_filters": _fig_filters,
    "fig10_transfer": _fig_transfer, "fig11_curve": _fig_curve, "fig12_anatomy": _fig_anatomy,
}
