"""Same params and seed → the same bytes: a model trained twice in separate processes, once with both cores
busy, once with another thread count (OpenMP's default on a three-core machine: OpenBLAS's least squares followed it
until forceest pinned it to one thread) and another CPU code path as far as it can be emulated here (the ATen,
oneDNN and MKL instruction caps of an AVX2-only machine), holds identical files; FAISS's thread count does not
move a vector-search neighbour."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from forceest.base import compute
from forceest.data import preprocess, schema
from forceest.sim import simulate

REPO = Path(__file__).resolve().parents[1]

FIT = textwrap.dedent("""
    import sys
    from pathlib import Path
    from forceest.base.config import params_from_dict
    from forceest.data import preprocess
    from forceest.data.schema import read_parquet
    from forceest.core.estimation import fit_estimators
    src, out, threads = Path(sys.argv[1]), Path(sys.argv[2]), int(sys.argv[3])
    params = params_from_dict({"data": {"window": 100}, "model_based": {"hybrid_epochs": 1},
                               "lstm": {"hidden": 16, "head": 8, "epochs": 2, "threads": threads}})
    for robot in ("classic", "si"):
        parts = preprocess.split(read_parquet(src / f"{robot}.parquet"), params.data.split_fractions, 100)
        fit_estimators(params, parts.train, parts.val, out / robot, parts.test, progress=False)
    (out / "pools.txt").write_text(str(len(sys.modules["forceest.estimators.lstm"]._POOLS)))
""")


def _fit(src: Path, out: Path, threads: int = 2, env: dict | None = None) -> dict[str, bytes]:
    full = dict(os.environ, PYTHONPATH=str(REPO / "src"), **(env or {}))
    r = subprocess.run([sys.executable, "-c", FIT, str(src), str(out), str(threads)], env=full,
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    return {p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}


def _busy(n: int, seconds: float) -> list[subprocess.Popen]:
    loop = f"import time\nt = time.time() + {seconds}\nwhile time.time() < t:\n    pass\n"
    return [subprocess.Popen([sys.executable, "-c", loop]) for _ in range(n)]


@pytest.fixture(scope="module")
def recordings(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("recordings")
    for robot in ("classic", "si"):
        rec = preprocess.resample(simulate(robot, "freespace", 20.0, seed=5), 200.0)
        schema.write_parquet(rec, folder / f"{robot}.parquet")
    return folder


def test_training_gives_the_same_bytes_idle_loaded_and_on_another_code_path(recordings, tmp_path):
    idle = _fit(recordings, tmp_path / "idle")
    assert {"classic/manifest.json", "si/lstm/joint1.pt", "si/vector_search/index.faiss",
            "si/hybrid/lstm/joint6.pt"} <= set(idle)
    load = _busy(2, 600)
    try:
        t0 = time.perf_counter()
        loaded = _fit(recordings, tmp_path / "loaded")
        assert time.perf_counter() - t0 < 600
    finally:
        for p in load:
            p.kill()
    other = _fit(recordings, tmp_path / "other",
                 env={"ATEN_CPU_CAPABILITY": "default", "ONEDNN_MAX_CPU_ISA": "SSE41",
                      "MKL_ENABLE_INSTRUCTIONS": "AVX2", "OMP_NUM_THREADS": "3"})
    for name, run in (("with both cores busy", loaded), ("on another code path", other)):
        differ = sorted(k for k in idle if run.get(k) != idle[k])
        assert set(run) == set(idle) and differ == [], f"{name}: {differ}"
    # lstm.threads sets how many joints train at once; the weights do not depend on it (config.json records it)
    one = _fit(recordings, tmp_path / "one", threads=1)
    weights = [k for k in idle if k.endswith((".pt", ".npy", ".faiss"))]
    assert len(weights) > 20 and [k for k in weights if one[k] != idle[k]] == []
    # a process started pinned (a study's unit, forked from the pinned server) trains its joints itself, not in a
    # worker of its own, and gets the workers' weights
    here = _fit(recordings, tmp_path / "here", threads=1, env=compute.pinned_env())
    assert (one["pools.txt"], here["pools.txt"]) == (b"1", b"0")
    assert [k for k in weights if here[k] != idle[k]] == []


def test_vector_search_neighbours_do_not_depend_on_faiss_threads(recordings):
    import faiss

    from forceest.estimators import VectorSearch

    rec = schema.read_parquet(recordings / "classic.parquet")
    parts = preprocess.split(rec, (0.8, 0.1, 0.1), 100)
    est = VectorSearch().fit(parts.train)
    queries = np.vstack([est._features(parts.test), est._features(parts.val)])
    saved = faiss.omp_get_max_threads()
    ids = {}
    for n in (1, 2, 4):
        faiss.omp_set_num_threads(n)
        ids[n] = est.search(queries)[1]
        assert faiss.omp_get_max_threads() == n  # the caller's setting is restored after the search
    faiss.omp_set_num_threads(saved)
    assert (ids[1] == ids[2]).all() and (ids[1] == ids[4]).all()


PROBE = textwrap.dedent("""
    import ctypes, glob, os, sys
    if sys.argv[1] == "forceest":
        import forceest  # noqa: F401  (first, as in the runner, the calibration check and the command line)
    import faiss, numpy
    from numpy._core._multiarray_umath import __cpu_features__ as features
    lib = glob.glob(os.path.join(os.path.dirname(numpy.__file__), "..", "numpy.libs", "*openblas*"))[0]
    corename = ctypes.CDLL(lib).scipy_openblas_get_corename64_
    corename.restype = ctypes.c_char_p
    avx512 = sorted(k for k in ("X86_V4", "AVX512_ICL", "AVX512_SPR") if features.get(k))
    print(corename().decode(), faiss.SIMDConfig.get_level_name(), "x86_v3" if features["X86_V3"] else "-",
          ",".join(avx512) or "-", "pins:" + ",".join(k for k in sys.argv[2:] if k in os.environ))
""")


def _probe(env: dict, first: str = "forceest") -> str:
    clean = {k: v for k, v in os.environ.items() if k not in compute.LIBRARY_PINS}
    cmd = [sys.executable, "-c", PROBE, first, *sorted(compute.LIBRARY_PINS)]
    r = subprocess.run(cmd, env={**clean, **env}, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout.strip()


@pytest.mark.skipif(not compute.has_avx2(), reason="the pins are for x86-64 CPUs with AVX2; this one keeps its own")
def test_a_forceest_process_runs_numpy_openblas_and_faiss_on_their_avx2_kernels():
    """What each library reports it chose, in a fresh process that imports forceest first: OpenBLAS's Haswell
    kernels, FAISS's AVX2 level, numpy's X86_V3 targets and none of its AVX-512 ones, with forceest's three
    variables set — whatever this CPU offers beyond AVX2 (an AVX-512 machine's libraries pick more without them;
    on an AVX2-only CPU they are its own choice, so there the variables are what shows forceest's part)."""
    pins = "pins:" + ",".join(sorted(compute.LIBRARY_PINS))
    assert _probe({}) == f"Haswell AVX2 x86_v3 - {pins}"
    assert _probe({}, first="numpy").endswith(" pins:")  # the variables are forceest's, not this machine's
    # the probe sees the libraries' own choice, not forceest's variables: a setting of the user's is kept
    # (numpy keeps X86_V4 and AVX512_ICL on an AVX-512 CPU when only X86_V3 is disabled: the user names them too)
    lower = {"OPENBLAS_CORETYPE": "Sandybridge", "FAISS_SIMD_LEVEL": "NONE",
             "NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"}
    assert _probe(lower) == f"Sandybridge NONE - - {pins}"


def test_the_library_pins_are_set_where_unset_and_only_on_an_avx2_cpu(monkeypatch):
    for key in (*compute.LIBRARY_PINS, *compute.BLAS_THREADS, "NPY_ENABLE_CPU_FEATURES"):
        monkeypatch.delenv(key, raising=False)
    monkeypatch.setattr(compute, "has_avx2", lambda: False)
    compute.pin_libraries()
    assert not set(compute.LIBRARY_PINS) & set(os.environ)  # another CPU keeps its own kernels …
    assert os.environ["OPENBLAS_NUM_THREADS"] == "1"  # … but not its own thread count
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "4")
    compute.pin_libraries()
    assert os.environ["OPENBLAS_NUM_THREADS"] == "4"
    monkeypatch.setattr(compute, "has_avx2", lambda: True)
    monkeypatch.setenv("OPENBLAS_CORETYPE", "SkylakeX")  # the user's own setting wins
    compute.pin_libraries()
    assert os.environ["OPENBLAS_CORETYPE"] == "SkylakeX"
    assert os.environ["NPY_DISABLE_CPU_FEATURES"] == "X86_V4 AVX512_ICL AVX512_SPR"
    assert os.environ["FAISS_SIMD_LEVEL"] == "AVX2"
    monkeypatch.delenv("NPY_DISABLE_CPU_FEATURES")
    monkeypatch.setenv("NPY_ENABLE_CPU_FEATURES", "X86_V3")  # numpy refuses both variables: no pin of its
    compute.pin_libraries()
    assert "NPY_DISABLE_CPU_FEATURES" not in os.environ
