"""Issue 40, family 3: what a recording's schema allows but no arm records, planted in every route a recording takes
into the estimators (the CLI's ingest, train and estimate; the pipeline's data stage for a lab's files): each
refused in one line naming the file and field, or, where the data are only implausible, a named warning."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml

from forceest.app.cli import main
from forceest.base.config import params_from_dict
from forceest.base.errors import RecordingError
from forceest.data import plausible, schema
from forceest.data.ingest import read_entry

TINY = {"data": {"window": 100}, "lstm": {"hidden": 8, "head": 4, "epochs": 1, "threads": 1}}


@pytest.fixture(scope="module")
def base(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("plausible")
    (root / "tiny.yaml").write_text(yaml.safe_dump(TINY))
    for kind, seconds in (("freespace", 12), ("contact", 6)):
        assert main(["simulate", "--robot", "si", "--kind", kind, "--duration", str(seconds), "--seed", "3",
                     "--out", str(root / f"{kind}.parquet")]) == 0
    assert main(["train", "--robot", "si", "--freespace", str(root / "freespace.parquet"), "--out", str(root / "model"),
                 "--params", str(root / "tiny.yaml"), "--quiet"]) == 0
    return root


@pytest.fixture
def work(base, tmp_path) -> Path:
    shutil.copytree(base, tmp_path / "w")
    (tmp_path / "w" / "out").mkdir()
    return tmp_path / "w"


def _rewrite(path: Path, edit) -> None:
    """``edit(frame)`` applied to a recording, written back without validation (as a foreign tool would)."""
    table = pq.read_table(path)
    frame, meta = table.to_pandas(), json.loads(table.schema.metadata[b"forceest"])
    frame = edit(frame)
    out = pa.Table.from_pandas(frame, preserve_index=False)
    pq.write_table(out.replace_schema_metadata({b"forceest": json.dumps(meta).encode()}), path)


def _qd_zero(f):
    f[schema.QD] = 0.0
    return f


def _qd_flipped(f):
    f[schema.QD] = -f[schema.QD]
    return f


def _qd_swapped(f):  # another joint's velocity
    f[["qd1", "qd2"]] = f[["qd2", "qd1"]].to_numpy()
    return f


def _qd_swapped_coupled(f):  # q2 moving with q1 (as in teleoperation), then qd1 and qd2 swapped: slopes alone pass
    f["q2"], f["qd2"] = f["q2"] + 0.7 * (f["q1"] - f["q1"].iat[0]), f["qd2"] + 0.7 * f["qd1"]
    f[["qd1", "qd2"]] = f[["qd2", "qd1"]].to_numpy()
    return f


def _positions_reversed(f):  # q played backwards, q̇ forwards
    f[schema.Q] = f[schema.Q].to_numpy()[::-1]
    return f


def _two_rates(f):  # 1 kHz for its first half, then every tenth sample (100 Hz) on the same clock
    half = len(f) // 2
    return f.iloc[np.r_[np.arange(half), np.arange(half, len(f), 10)]].reset_index(drop=True)


def _mn_m(f):  # efforts in mN·m read as N·m ÷ 1000
    f[schema.TAU] = f[schema.TAU] / 1000.0
    return f


REFUSED = [  # (edit, the free-space file's field named, words of the line)
    (_qd_zero, "qd1", "joint velocities whose integral over 1 s blocks matches the change of q1 (it is 0 ×"),
    (_qd_flipped, "qd1", "(it is -1 ×"),
    (_qd_swapped, "qd1", "the velocity of q1 (over 1 s blocks its integral follows the change of q2"),
    (_qd_swapped_coupled, "qd1", "the velocity of q1 (over 1 s blocks its integral follows the change of q2"),
    (_positions_reversed, "qd1", "(it is -"),
    (_two_rates, "t", "one sampling rate inside an episode (the median step is 0.001 s, but 0.01 s for 5.5 s "
                      "from about row"),
]


def _routes(w: Path, name: str = "freespace.parquet") -> dict[str, list[str]]:
    rec = str(w / name)
    return {"ingest": ["ingest", "--format", "parquet", "--robot", "si", "--in", rec, "--out",
                       str(w / "out/i.parquet")],
            "train": ["train", "--robot", "si", "--freespace", rec, "--out", str(w / "out/m"), "--params",
                      str(w / "tiny.yaml"), "--quiet"],
            "estimate": ["estimate", "--model", str(w / "model"), "--recording", rec, "--out",
                         str(w / "out/e.parquet")]}


def _pipeline(w: Path, name: str = "freespace.parquet", kind: str = "freespace"):
    entries = {"freespace": {"si": str(w / "freespace.parquet")}, "contact": {"si": str(w / "contact.parquet")}}
    entries[kind] = {"si": str(w / name)}
    return read_entry(params_from_dict({"robots": ["si"], "data": {"source": "files", **entries}}), kind, "si")


@pytest.mark.parametrize("route", ["ingest", "train", "estimate", "pipeline"])
@pytest.mark.parametrize(("edit", "field", "words"), REFUSED, ids=[r[0].__name__ for r in REFUSED])
def test_what_no_arm_records_is_refused_on_every_route(work, capsys, route, edit, field, words):
    _rewrite(work / "freespace.parquet", edit)
    if route == "pipeline":
        with pytest.raises(RecordingError) as exc:
            _pipeline(work)
        err = str(exc.value)
    else:
        assert main(_routes(work)[route]) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and err.startswith(f"forceest {route}: error: "), err
    assert f"freespace.parquet: field '{field}': " in err and words in err, err
    assert sorted(p.name for p in (work / "out").iterdir()) == []


@pytest.mark.parametrize("route", ["ingest", "train", "pipeline"])
def test_a_contact_recording_given_as_free_space_is_refused(work, capsys, route):
    """By its simulated tip force, and, without it, by its F/T sensor (3.4 N RMS about its median here, above
    3 N)."""
    for drop, field in (((), "gt_Fx"), (schema.GT_F, "Fx")):
        _rewrite(work / "contact.parquet", lambda f, drop=drop: f.drop(columns=list(drop)))
        if route == "pipeline":
            with pytest.raises(RecordingError, match=f"field '{field}': a free-space recording"):
                _pipeline(work, "contact.parquet")
            continue
        argv = _routes(work, "contact.parquet")[route] + (["--kind", "freespace"] if route == "ingest" else [])
        assert main(argv) == 2
        err = capsys.readouterr().err
        if route == "train":  # train reads the file's own kind first
            field = "meta.kind"
        assert f"contact.parquet: field '{field}': a free-space recording" in err, err
    rec = schema.read_parquet(work / "contact.parquet")  # as contact, the same file is what it is
    assert plausible.check(rec, "contact.parquet", "contact") == []


@pytest.mark.parametrize("route", ["ingest", "train", "estimate"])
def test_efforts_a_thousand_times_too_small_are_a_named_warning(work, capsys, route):
    _rewrite(work / "freespace.parquet", _mn_m)
    assert main(_routes(work)[route]) == 0
    err = capsys.readouterr().err
    assert f"forceest {route}: warning: " in err and "field 'tau1': efforts a moving PSM exerts" in err, err
    assert "in mN·m, or scaled?" in err


def test_a_joint_that_never_moves_in_free_space_is_a_named_warning(work, capsys):
    def frozen(f):
        f["q5"], f["qd5"] = 0.1, 0.0
        return f

    _rewrite(work / "freespace.parquet", frozen)
    assert main(_routes(work)["ingest"]) == 0
    err = capsys.readouterr().err
    assert "forceest ingest: warning: " in err and "field 'q5': a joint that moves (it is 0.1 in every row" in err


def test_the_simulators_recordings_pass_untouched(base):
    """Every check passes the recordings it is meant to pass: the Si's free space and contact, at 1 kHz and
    resampled (the Classic's: tests/test_lab_files.py's fixtures, through ingest)."""
    from forceest.data import preprocess

    for kind in ("freespace", "contact"):
        rec = schema.read_parquet(base / f"{kind}.parquet")
        moves, slope = plausible._velocity_slopes(*plausible._blocks(rec))
        assert np.allclose(slope[moves > plausible.MOVES], 1.0, atol=0.02), slope
        assert plausible.check(rec, kind, kind) == []
        assert plausible.check(preprocess.resample(rec, 200.0), kind, kind) == []
