"""Names said once: force axes, robots, method sets, data sources and their labels, and the seed streams.

A bottom-layer module (it imports nothing of forceest): every other module takes these from here
instead of writing ``("Fx", "Fy", "Fz")``, a method list or a seed formula of its own.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Literal, get_args

#: tip-force axes, in the order of every (n, 3) force array [N]
AXES = ("Fx", "Fy", "Fz")
#: the two arms of the paper
Robot = Literal["classic", "si"]
ROBOTS: tuple[str, ...] = get_args(Robot)
#: a unit: one arm of a kind among several of that kind in one run (a lab's files), named ``{kind}_{label}``
UNIT_LABEL_CHARS = "abcdefghijklmnopqrstuvwxyz0123456789"


def kind(robot: str) -> str:
    """The arm kind (``classic`` / ``si``) of a robot name: the name itself, or a unit's (``si_b`` → ``si``)."""
    return robot.split("_", 1)[0]


def stands_for(robots, robot: str) -> str:
    """The unit whose simulated studies (the sweep, the learning curve) stand for ``robot``'s: the first unit of its
    kind in ``robots`` (a simulated study of a unit is its kind's, the same for every unit of that kind)."""
    return next((r for r in robots if kind(r) == kind(robot)), robot)


def is_robot_name(robot) -> bool:
    """``classic``, ``si``, or a unit of one: ``{kind}_{label}``, the label lower-case letters and digits."""
    if not isinstance(robot, str):
        return False
    head, _, label = robot.partition("_")
    return head in ROBOTS and (robot == head or (bool(label) and set(label) <= set(UNIT_LABEL_CHARS)))


#: the paper's three baselines, in its column order
Baseline = Literal["measured_only", "bias", "vector_search"]
BASELINES: tuple[str, ...] = get_args(Baseline)
#: the paper's four methods (Table II's columns)
PAPER_METHODS = (*BASELINES, "lstm")
#: every column of the extended Table II: the paper's four, then ours (a variant, identified dynamics, the
#: hybrid) and the simulator's noise floor (sim recordings only)
EXTENDED_METHODS = (*PAPER_METHODS, "vector_search_scaled", "model_based", "hybrid", "oracle")
#: any method a model folder, an estimates file or a table names (the extended Table II's columns)
Method = Literal["measured_only", "bias", "vector_search", "lstm", "vector_search_scaled", "model_based", "hybrid",
                 "oracle"]
#: the methods of the unit-to-unit study: the paper's four and the two that identify dynamics
TRANSFER_METHODS = (*PAPER_METHODS, "model_based", "hybrid")


#: the prefix of a line a stage prints for the person watching, never for the record (a measured time, an
#: estimate): the runner drops such lines from the executed notebook it keeps
VOLATILE = "[forceest, not kept] "


#: where params.yaml's recordings come from (``data.source``): the simulator, or the lab's files it lists
DataSource = Literal["sim", "files"]
#: where one recording came from (its metadata's ``source``), and the label of a set of them (:func:`source_label`)
Source = Literal["sim", "real"]
SourceLabel = Literal["sim", "real", "mixed"]
SIM, FILES, REAL, MIXED = "sim", "files", "real", "mixed"
DATA_SOURCES: tuple[str, ...] = get_args(DataSource)
SOURCES: tuple[str, ...] = get_args(Source)


def source_label(sources: Iterable[str | None]) -> SourceLabel:
    """``"sim"`` when every recording is simulated, ``"real"`` when none is, ``"mixed"`` otherwise."""
    kinds = {SIM if s == SIM else REAL for s in sources}
    return SIM if kinds == {SIM} else REAL if kinds == {REAL} else MIXED


#: named seed streams: the simulation seed of a recording is ``10 · seed + offset``, so two recordings of
#: one run never share a noise draw and a new run seed moves all of them
SEED_STREAMS = {
    # the pipeline's four recordings per robot
    "freespace": 0, "contact": 1, "transient": 2, "pid_step": 3,
    # the unit-to-unit study (both units get the same draws)
    "transfer_freespace": 200, "transfer_contact": 201,
    # the learning curve's free-space recordings, one per replicate
    "curve_freespace": 300,
}
#: replicate r of a stream is offset by r × this (far above any run seed's 10 · seed + offset)
REPLICATE_STRIDE = 1_000_000


def stream_seed(seed: int, stream: str, replicate: int = 0) -> int:
    """The seed of one named stream of the run seed ``seed`` (see :data:`SEED_STREAMS`); ``replicate``: the
    r-th independent draw of that stream (a study's replicates; 0 is the stream itself)."""
    if stream not in SEED_STREAMS:
        raise KeyError(f"seed stream: expected one of {sorted(SEED_STREAMS)}, got {stream!r}")
    return 10 * int(seed) + SEED_STREAMS[stream] + REPLICATE_STRIDE * int(replicate)


def raw_path(root, robot: str, kind: str):
    """``data/raw/{robot}_{kind}.parquet`` under ``root``: a recording as the data stage writes it."""
    from pathlib import Path

    return Path(root) / "data" / "raw" / f"{robot}_{kind}.parquet"
