"""forceest benchmarks: a table of figures, medians over repeats, ratios against a baseline run in
the same process. `python benchmarks/run.py [--quick]` (or `make bench`).

1. simulator speed: batched episodes vs one episode at a time, × real time on one core, and the cost of the
   world's effects (bristle friction, drift, play, …) against the bare plant; its period arithmetic compiled
   (numba) against the numpy it replaced, the recordings compared bit for bit (``--only kernels``);
2. LSTM training per joint (default network) and the validation RMSE it reaches;
3. streaming step latency for all six joints: the fast step vs the first implementation vs six torch calls;
4. vector search: FAISS exact and IVF against NumPy brute force, 600k × 12 table, 30k queries;
7. the six-joint LSTM fit of one robot: worker processes against the first implementation, idle and loaded;
6. bf16 autocast against fp32 LSTM training (throughput, validation RMSE), and the paper variant's
   time per joint-epoch; the train stage's CPU projection against the fit it projects (``--only proj``);
8. the stages' single-core parts (``--only stages``, benchmarks/stages.py): the report's learning-curve bootstrap,
   the data stage's four recordings and the calibration check's two seeds, each against its first implementation;
9. what each process of a run pays before it works (``--only startup``, benchmarks/startup.py): imports read from
   the bytecode the install compiled against compiled from source;
10. one trivial stage forced, split into DVC, the runner and the kernel, with what DVC pays to read and rewrite
   ``dvc.lock`` on each stage (``--only fixed``), and a finished run's
   CPU-seconds per stage and cores busy (``--only run``; benchmarks/fixed.py; ``--root`` names the checkout), with
   the whole ``make repro``'s wall time and cores busy (``results/timings/run.json``, from ``forceest.app.repro``) and
   a lower bound of its stages' wall on 2, 4 and 8 cores;
11. what a pool of worker processes costs before its first result (``--only workers``, benchmarks/workers.py):
   spawned against forked from the pinned forkserver, and a study's unit with its fit in a pool of its own against
   in its own process;
12. a smoke study's units on a local Dask cluster (a scheduler, two ``forceest worker`` processes) against this
   machine's forked workers, and what a map of trivial units costs on each (``--only cluster``, benchmarks/cluster.py);
5. the cost of integrity: Parquet write/read with page checksums (verified) against without,
   loading a model folder with its manifest's sha256 checks against loading the same files unchecked, and a
   recording's plausibility checks against the schema's own.
"""

from __future__ import annotations

import argparse
import importlib
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core, as the issue asks
os.environ.setdefault("MKL_NUM_THREADS", "1")

importlib.import_module("forceest")  # before numpy: its CPU pins (forceest.base.compute), as in every stage

import numpy as np  # noqa: E402
from cluster import bench_cluster  # noqa: E402
from fixed import bench_fixed_cost, bench_lock, bench_run  # noqa: E402
from kernels import bench_kernels  # noqa: E402
from stages import bench_stages  # noqa: E402
from startup import bench_startup  # noqa: E402
from workers import bench_workers  # noqa: E402


def _median_time(fn, repeats: int) -> tuple[float, list[float]]:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times


def bench_simulator(quick: bool) -> list[tuple]:
    from forceest.robots import PSM
    from forceest.sim import SimConfig, simulate

    si = PSM.from_name("si")
    dur = 120.0 if quick else 480.0
    batched, _ = _median_time(lambda: simulate(si, "freespace", dur, 0, config=SimConfig(episode_s=30.0, batch=16)),
                              1 if quick else 3)
    single, _ = _median_time(lambda: simulate(si, "freespace", 30.0, 0, config=SimConfig(episode_s=30.0, batch=1)),
                             1 if quick else 3)
    rt_batched, rt_single = dur / batched, 30.0 / single
    bare, _ = _median_time(lambda: simulate(si, "freespace", dur, 0, options=_bare_world(),
                                            config=SimConfig(episode_s=30.0, batch=16)), 1 if quick else 3)
    return [("simulator, 1 kHz free space, 16 episodes batched", f"{rt_batched:.0f}× real time",
             f"50 min of data in {3000 / rt_batched:.0f} s"),
            ("simulator, one episode at a time (baseline)", f"{rt_single:.1f}× real time",
             f"batched / single = {rt_batched / rt_single:.1f}×"),
            ("simulator, batched, every world effect off (rigid body + tanh friction)", f"{dur / bare:.0f}× real time",
             f"the world's effects cost {batched / bare:.2f}× the bare plant")]


def _bare_world():
    """Simulator options with every effect of ``forceest.base.world`` switched off."""
    import dataclasses

    from forceest.base.world import WorldParams
    from forceest.sim import SimOptions

    w = WorldParams()
    w = dataclasses.replace(w, teleop=dataclasses.replace(w.teleop, rest=False, contact_hold=False),
                            friction=dataclasses.replace(w.friction, lugre=False, position=False, drift=False),
                            drive=dataclasses.replace(w.drive, noise_in_loop=False), backlash=False)
    return SimOptions(world=w)


def bench_training(quick: bool) -> list[tuple]:
    import torch

    from forceest.base.config import Params
    from forceest.data import schema
    from forceest.data.preprocess import max_torque, resample, split, windows
    from forceest.estimators.lstm import LSTMEstimator
    from forceest.sim import simulate

    torch.set_num_threads(2)
    p = Params()
    rec = resample(simulate("si", "freespace", 120.0 if quick else p.sim.freespace_s, 0), p.data.rate_hz)
    parts = split(rec, (0.8, 0.1, 0.1), p.data.window)
    est = LSTMEstimator(hidden=p.lstm.hidden, head=p.lstm.head, epochs=10 if quick else p.lstm.epochs,
                        batch=p.lstm.batch, lr=p.lstm.lr, val_every=p.lstm.val_every, patience=p.lstm.patience,
                        plateau_patience=p.lstm.plateau_patience, window=p.data.window, progress=False)
    X, Y = windows(parts.train, p.data.window)
    x_all = parts.train.array(schema.Q + schema.QD)
    est.max_torque_ = max_torque(parts.train)
    rows = []
    for j in range(6):
        _, log = est._fit_joint(j, X, Y[:, :, j], parts.val, x_all.mean(0), x_all.std(0) + 1e-6)
        unit = "N" if j == 2 else "N·m"
        rows.append((f"LSTM training, Si joint {j + 1} ({len(X)} windows × {p.data.window}, 2 threads)",
                     f"{log.seconds:.1f} s / {log.epochs_run} epochs",
                     f"best val RMSE {log.best_val_rmse:.3f} {unit} (epoch {log.best_epoch})"))
    return rows


def bench_streaming(quick: bool) -> list[tuple]:
    import torch

    from forceest.core.streaming import ForceEstimator, ReferenceForceEstimator
    from forceest.estimators.lstm import JointLSTM, LSTMEstimator
    from forceest.robots import PSM

    torch.set_num_threads(1)
    si = PSM.from_name("si")
    est = LSTMEstimator.from_networks([JointLSTM().eval() for _ in range(6)], progress=False)
    rng = np.random.default_rng(0)
    n = 2000 if quick else 10000
    # a smooth trajectory near home (the Jacobian changes every step, as on the arm)
    q = si.home + 0.05 * np.sin(np.arange(n)[:, None] / 200.0 + np.arange(6))
    qd, tau = rng.normal(0, 0.2, (n, 6)), rng.normal(0, 1, (n, 6))
    Js = [si.spatial_jacobian(x) for x in q]

    def run(cls) -> tuple[np.ndarray, object]:
        online, lat = cls(est, robot=si, sma_k=30), np.empty(n)
        for i in range(n):
            t0 = time.perf_counter()
            online.step(q[i], qd[i], tau[i], Js[i])
            lat[i] = time.perf_counter() - t0
        return lat, online

    lats = {}
    for _ in range(3):  # interleaved, so both see the same machine noise
        for cls in (ReferenceForceEstimator, ForceEstimator):
            lat, online = run(cls)
            lats.setdefault(cls.__name__, []).append(lat)
    svd = online.svd_count
    med = {k: float(np.median(np.concatenate(v))) * 1e3 for k, v in lats.items()}
    p99 = {k: float(np.percentile(np.concatenate(v), 99)) * 1e3 for k, v in lats.items()}
    new, old = "ForceEstimator", "ReferenceForceEstimator"
    lat_t = []
    states = [None] * 6
    with torch.no_grad():
        for i in range(n // 4):
            x = torch.as_tensor(np.concatenate([q[i], qd[i]]), dtype=torch.float32)[None, None]
            t0 = time.perf_counter()
            for j, net in enumerate(est.nets_):
                _, states[j] = net(x, states[j])
            lat_t.append(time.perf_counter() - t0)
    med_t = np.median(lat_t) * 1e3
    return [("streaming step, 6 joints + J⁻ᵀ + SMA: fast (float32 fused cells, SVD on demand), 1 thread",
             f"median {med[new]:.3f} ms", f"p99 {p99[new]:.3f} ms; {svd} SVDs in {n} steps; "
             f"{med[old] / med[new]:.1f}× faster than the first implementation"),
            ("streaming step, the first implementation (float64 einsum, SVD every step)",
             f"median {med[old]:.3f} ms", f"p99 {p99[old]:.3f} ms"),
            ("streaming baseline: six torch LSTM calls, no force", f"median {med_t:.3f} ms",
             f"the fast NumPy step is {med_t / med[new]:.1f}× faster")]


def bench_vector_search(quick: bool) -> list[tuple]:
    import faiss

    faiss.omp_set_num_threads(1)
    rng = np.random.default_rng(0)
    n, m = (120_000, 6_000) if quick else (600_000, 30_000)
    base = rng.normal(size=(n, 12)).astype(np.float32)
    queries = rng.normal(size=(m, 12)).astype(np.float32)

    def numpy_brute():
        norms = (base**2).sum(1)
        out = np.empty(m, dtype=np.int64)
        for s in range(0, m, 1000):
            qb = queries[s:s + 1000]
            d = norms[None, :] - 2 * qb @ base.T
            out[s:s + 1000] = d.argmin(1)
        return out

    flat = faiss.IndexFlatL2(12)
    flat.add(base)
    ivf = faiss.IndexIVFFlat(faiss.IndexFlatL2(12), 12, 1024)
    ivf.train(base[:100_000])
    ivf.add(base)
    ivf.nprobe = 16
    reps = 1 if quick else 3
    t_np, _ = _median_time(numpy_brute, reps)
    t_flat, _ = _median_time(lambda: flat.search(queries, 1), reps)
    t_ivf, _ = _median_time(lambda: ivf.search(queries, 1), reps)
    exact = flat.search(queries, 1)[1][:, 0]
    recall = float((ivf.search(queries, 1)[1][:, 0] == exact).mean())
    agree = float((numpy_brute() == exact).mean())
    import tempfile
    from pathlib import Path

    from forceest.estimators import store

    with tempfile.TemporaryDirectory() as d:  # a model folder's IVF index: its layout checked before FAISS reads it
        path = Path(d) / "index.faiss"
        faiss.write_index(ivf, str(path))
        t_read, _ = _median_time(lambda: faiss.read_index(str(path)), reps)
        t_check, _ = _median_time(lambda: store._check_size(path, "vector_search/index.faiss"), reps)
    checked = [(f"IVF index's layout check (sizes, cells, every id) before loading, {n // 1000}k vectors",
                f"{1e3 * t_check:.0f} ms", f"{t_check / t_read:.2f}× FAISS reading it ({1e3 * t_read:.0f} ms)")]
    return checked + [(f"vector search, NumPy brute force ({n // 1000}k × 12, {m // 1000}k queries, 1 thread)",
             f"{m / t_np:,.0f} queries/s", "baseline"),
            ("vector search, FAISS IndexFlatL2 (exact)", f"{m / t_flat:,.0f} queries/s",
             f"{t_np / t_flat:.1f}× NumPy; same neighbour {100 * agree:.2f} %"),
            ("vector search, FAISS IVF1024 nprobe 16 (approx.)", f"{m / t_ivf:,.0f} queries/s",
             f"{t_np / t_ivf:.1f}× NumPy; recall@1 {100 * recall:.1f} %")]


def bench_precision(quick: bool) -> list[tuple]:
    """fp32 vs bf16-autocast LSTM training: throughput and the validation RMSE each reaches, same epochs."""
    import torch

    from forceest.base.compute import bf16_env
    try:  # this benchmark trains on the CPU: the same refusal as a bf16 fit's
        bf16_env()
    except ValueError as exc:
        return [("LSTM training bf16 autocast", "not run", str(exc))]
    from forceest.base.config import Params
    from forceest.data import schema
    from forceest.data.preprocess import max_torque, resample, split, windows
    from forceest.estimators.lstm import JointLSTM, LSTMEstimator
    from forceest.sim import simulate

    torch.set_num_threads(2)
    p = Params()
    rec = resample(simulate("si", "freespace", 120.0 if quick else 300.0, 0), p.data.rate_hz)
    parts = split(rec, (0.8, 0.1, 0.1), p.data.window)
    X, Y = windows(parts.train, p.data.window)
    x_all = parts.train.array(schema.Q + schema.QD)
    epochs = 4 if quick else 20
    rows, joint = [], 1  # joint 2 (index 1): the Si's largest gravity load
    for batch in (8, len(X)):
        res = {}
        for precision in ("fp32", "bf16"):
            est = LSTMEstimator(hidden=p.lstm.hidden, head=p.lstm.head, epochs=epochs, batch=batch, lr=p.lstm.lr,
                                val_every=epochs, patience=epochs, window=p.data.window, progress=False,
                                precision=precision, device="cpu")
            est.max_torque_ = max_torque(parts.train)
            _, log = est._fit_joint(joint, X, Y[:, :, joint], parts.val, x_all.mean(0), x_all.std(0) + 1e-6)
            res[precision] = (len(X) * p.data.window * log.epochs_run / log.seconds, log.val_curve[-1][1])
        (f32, v32), (b16, v16) = res["fp32"], res["bf16"]
        keep = abs(v16 - v32) <= 0.02 * v32
        rows += [(f"LSTM training fp32, Si joint 2, {batch} windows × {p.data.window} per batch, {epochs} epochs",
                  f"{f32:,.0f} sample-steps/s", f"val RMSE {v32:.4f} N·m"),
                 ("LSTM training bf16 autocast, same", f"{b16:,.0f} sample-steps/s",
                  f"{b16 / f32:.2f}× fp32; val RMSE {v16:.4f} N·m ({100 * (v16 - v32) / v32:+.1f} %: "
                  f"{'within' if keep else 'NOT within'} 2 %)")]
    # the paper variant: 50 min of free space at 200 Hz → 480 training windows of 1000, one full batch per epoch
    n_win = 480
    xt = torch.randn(n_win, p.data.window, 12)
    yt = torch.randn(n_win, p.data.window)
    for precision in ("fp32", "bf16"):
        net = JointLSTM(p.lstm.hidden, p.lstm.head)
        opt = torch.optim.Adam(net.parameters(), lr=1e-3)

        def epoch(net=net, opt=opt, bf16=precision == "bf16"):
            with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
                pred, _ = net(xt)
            loss = torch.mean((pred.float() - yt) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()

        t, _ = _median_time(epoch, 2 if quick else 3)
        rows.append((f"paper variant ({n_win} windows × {p.data.window}, full batch), {precision}",
                     f"{t:.1f} s per joint-epoch", f"1000 epochs × 6 joints ≈ {t * 6000 / 3600:.1f} h"))
    return rows


def bench_integrity(quick: bool) -> list[tuple]:
    import tempfile
    from pathlib import Path

    import pyarrow as pa
    import pyarrow.parquet as pq

    from forceest.base import io
    from forceest.base.config import params_from_dict
    from forceest.core.estimation import fit_estimators, load_estimators
    from forceest.data import preprocess
    from forceest.sim import simulate

    rec = simulate("si", "freespace", 60.0 if quick else 300.0, 0)
    table = pa.Table.from_pandas(rec.frame, preserve_index=False)
    reps = 3 if quick else 7
    rows = []
    with tempfile.TemporaryDirectory() as d:
        plain, checked = Path(d) / "plain.parquet", Path(d) / "checked.parquet"
        w_plain, _ = _median_time(lambda: pq.write_table(table, plain), reps)
        w_chk, _ = _median_time(lambda: pq.write_table(table, checked, write_page_checksum=True), reps)
        r_plain, _ = _median_time(lambda: pq.read_table(plain), reps)
        r_chk, _ = _median_time(lambda: io.read_table(checked), reps)
        mb = checked.stat().st_size / 2**20
        rows += [(f"Parquet write, {len(rec.frame):,} rows × {rec.frame.shape[1]} ({mb:.0f} MiB), page checksums",
                  f"{1e3 * w_chk:.0f} ms", f"{w_chk / w_plain:.2f}× without checksums ({1e3 * w_plain:.0f} ms)"),
                 ("Parquet read, checksums verified", f"{1e3 * r_chk:.0f} ms",
                  f"{r_chk / r_plain:.2f}× unverified ({1e3 * r_plain:.0f} ms)")]
        params = params_from_dict({"data": {"window": 1000}, "lstm": {"epochs": 1}})
        fs = preprocess.resample(rec, 200.0)
        parts = preprocess.split(fs, (0.8, 0.1, 0.1), 1000)
        model = Path(d) / "model"
        fit_estimators(params, parts.train, parts.val, model, progress=False)
        from forceest.estimators import ESTIMATORS, EXTRA_ESTIMATORS

        every = {**ESTIMATORS, **EXTRA_ESTIMATORS}
        unchecked = lambda: {n: every[n].load(model / n) for n in every if (model / n).is_dir()}  # noqa: E731
        t_raw, _ = _median_time(unchecked, reps)
        t_chk, _ = _median_time(lambda: load_estimators(model, robot="si", rate_hz=200.0), reps)
        size = sum(p.stat().st_size for p in model.rglob("*") if p.is_file()) / 2**20
        rows.append((f"model load with manifest (sha256 of every file, {size:.1f} MiB)", f"{1e3 * t_chk:.0f} ms",
                     f"{t_chk / t_raw:.2f}× loading the same files unchecked ({1e3 * t_raw:.0f} ms)"))
    from forceest.data import plausible, schema

    t_val, _ = _median_time(lambda: schema.validate(rec), reps)
    t_pl, _ = _median_time(lambda: plausible.check(rec, "bench", "freespace"), reps)
    rows.append((f"a recording's plausibility (data/plausible.py: velocities, rate, holes), {len(rec.frame):,} rows",
                 f"{1e3 * t_pl:.0f} ms", f"{t_pl / t_val:.2f}× the schema's own checks ({1e3 * t_val:.0f} ms)"))
    return rows


def _busy(n: int) -> list:
    import subprocess
    import sys

    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


def bench_fit(quick: bool) -> list[tuple]:
    """The six-joint LSTM fit of one robot: worker processes of one pinned thread (the code) against the first
    implementation (the six joints one after the other in this process on two threads), idle and with both
    cores kept busy by two other processes."""
    import torch

    from forceest.base.config import Params
    from forceest.data.preprocess import max_torque, resample, split, windows
    from forceest.estimators.lstm import LSTMEstimator
    from forceest.sim import simulate

    p = Params()
    rec = resample(simulate("classic", "freespace", 60.0 if quick else p.sim.freespace_s, 0), p.data.rate_hz)
    parts = split(rec, p.data.split_fractions, p.data.window)
    epochs = 2 if quick else 5
    kw = dict(hidden=p.lstm.hidden, head=p.lstm.head, epochs=epochs, batch=p.lstm.batch, window=p.data.window,
              val_every=p.lstm.val_every, progress=False, threads=2)

    def workers():
        LSTMEstimator(**kw).fit(parts.train, parts.val)

    def in_process():  # the first implementation: joint after joint, torch on two threads
        torch.set_num_threads(2)
        est = LSTMEstimator(**kw)
        X, Y = windows(parts.train, est.window)
        est.max_torque_ = max_torque(parts.train)
        x = parts.train.array(["q1", "q2", "q3", "q4", "q5", "q6", "qd1", "qd2", "qd3", "qd4", "qd5", "qd6"])
        for j in range(6):
            est._fit_joint(j, X, Y[:, :, j], parts.val, x.mean(0), x.std(0) + 1e-6)
        torch.set_num_threads(1)

    workers()  # start the pool once (a pipeline stage pays it once per process)
    out, times = [], {}
    for name, fn in (("workers", workers), ("in-process", in_process)):
        times[name, "idle"] = _median_time(fn, 1 if quick else 3)[0]
        load = _busy(2)
        try:
            times[name, "loaded"] = _median_time(fn, 1)[0]
        finally:
            for proc in load:
                proc.kill()
    per_epoch = {k: v / epochs for k, v in times.items()}
    for name in ("workers", "in-process"):
        out.append((f"LSTM fit, 6 joints, {len(parts.train.frame) / p.data.rate_hz:.0f} s of data, {name}, idle",
                    f"{per_epoch[name, 'idle']:.1f} s/epoch",
                    f"× {p.lstm.epochs} epochs ≈ {per_epoch[name, 'idle'] * p.lstm.epochs:.0f} s"))
        out.append((f"LSTM fit, {name}, both cores busy", f"{per_epoch[name, 'loaded']:.1f} s/epoch",
                    f"loaded / idle = {times[name, 'loaded'] / times[name, 'idle']:.1f}×"))
    ratio = times["in-process", "idle"] / times["workers", "idle"]
    out.append(("LSTM fit, in-process / workers (idle)", f"{ratio:.2f}×", "the speed-up of the worker processes"))
    return out


def bench_projection(quick: bool) -> list[tuple]:
    """The train stage's CPU projection (one step timed, scaled linearly) against the fit it projects, and what
    it projects for the paper variant (50 min, 1000 epochs, full batch) against a timed full-batch step."""
    from forceest.base.config import Params
    from forceest.data.preprocess import resample, split, windows
    from forceest.estimators.lstm import LSTMEstimator
    from forceest.sim import simulate

    p = Params()
    rec = resample(simulate("si", "freespace", 60.0 if quick else 120.0, 0), p.data.rate_hz)
    parts = split(rec, (0.8, 0.1, 0.1), p.data.window)
    n = len(windows(parts.train, p.data.window)[0])
    epochs = 5 if quick else 20
    est = LSTMEstimator(hidden=p.lstm.hidden, head=p.lstm.head, epochs=epochs, batch=p.lstm.batch, lr=p.lstm.lr,
                        val_every=epochs, patience=epochs, window=p.data.window, progress=False, threads=2)
    proj = est.projected_seconds(n)
    t0 = time.perf_counter()
    est.fit(parts.train, parts.val)
    actual = time.perf_counter() - t0
    paper = LSTMEstimator(hidden=p.lstm.hidden, head=p.lstm.head, epochs=1000, batch=32764, window=p.data.window,
                          progress=False, threads=2)
    pp = paper.projected_seconds(480)
    return [(f"train-stage projection, Si, {n} windows × {epochs} epochs × 6 joints, 2 workers",
             f"{proj['seconds']:.0f} s projected", f"{actual:.0f} s measured (incl. validation): "
             f"measured / projected = {actual / proj['seconds']:.2f}"),
            ("train-stage projection for the paper variant (480 windows, 1000 epochs, 2 workers)",
             f"{pp['seconds'] / 3600:.1f} h projected", f"{pp['ms_per_window_epoch']:.1f} ms per window-epoch "
             "(4-window steps, scaled linearly; the full-batch row above times the real step)")]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="smaller sizes, one repeat")
    ap.add_argument("--only", default=None,
                    choices=["sim", "kernels", "train", "fit", "bf16", "proj", "stream", "vs", "io", "stages",
                             "startup", "workers", "fixed", "run", "cluster"])
    ap.add_argument("--root", default=None, help="the checkout whose finished run `fixed` and `run` read (default: "
                    "this one)")
    args = ap.parse_args()
    root = {} if args.root is None else {"root": args.root}
    parts = {"sim": bench_simulator, "kernels": bench_kernels, "train": bench_training, "fit": bench_fit,
             "bf16": bench_precision,
             "proj": bench_projection, "stream": bench_streaming, "vs": bench_vector_search, "io": bench_integrity,
             "stages": bench_stages, "startup": bench_startup, "workers": bench_workers,
             "fixed": lambda q: bench_fixed_cost(q, **root) + bench_lock(q, **root),
             "run": lambda q: bench_run(q, **root),
             "cluster": bench_cluster}
    rows = []
    for key, fn in parts.items():
        if args.only in (None, key):
            rows += fn(args.quick)
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    print(f"| {'benchmark'.ljust(w0)} | {'figure'.ljust(w1)} | note |")
    print(f"|{'-' * (w0 + 2)}|{'-' * (w1 + 2)}|------|")
    for a, b, c in rows:
        print(f"| {a.ljust(w0)} | {b.ljust(w1)} | {c} |")


if __name__ == "__main__":
    main()
