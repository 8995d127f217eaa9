# What each variant's run measured, the figures the book's page "Variants and studies" prints (its sizes are read
# from the params files themselves). A measurement names its machine and day; one not made says so (null) and
# gives what the estimate rests on. README's Variants table quotes these (tests/test_readme.py compares them).
machine: "AMD EPYC, AVX2 only, 2 cores"
variants:
  default:
    file: params.yaml
    what: the paper's pipeline on both arms, three run seeds, and every study beyond the paper
    wall_s: 1702
    cpu_s: 3033
    how: "a fresh clone's make repro (its stages two at once), install included, rc 0, the lock refreshed by it and
      committed (the sensitivity sweep's base had become the main run); CPU-seconds of every process its 40 stages
      ran; a one-core experiment shared the 2 cores for about 5 minutes. 1808 s at 3d3846a on 2026-12-25, 3285 s on
      2026-12-24, one stage at a time 2889 s on 2026-12-22"
    day: "2026-12-25"
  smoke:
    file: params/smoke.yaml
    what: every stage at toy sizes; its numbers mean nothing (the end-to-end tests run it)
    wall_s: null
    cpu_s: 464
    how: "not timed alone at these sizes: the CPU-seconds of its 36 notebook stages in one dvc repro that shared the
      2 cores with a default run and the tests (600 CPU-s at the former sizes under a like load; 709 s wall alone then)"
    day: "2026-12-24"
  seeds:
    file: params/seeds.yaml
    what: the default with four replicates, so that every claim's verdict rests on five run seeds
    wall_s: 1680
    cpu_s: null
    how: on top of a default run's outputs (the replicate stages, the calibration check, the report, the book)
    day: "2026-12-17"
  curve:
    file: params/curve.yaml
    what: the default with the learning curve to 20 min of free space and to 1000 epochs
    wall_s: null
    cpu_s: null
    how: "not run; estimated 1.5-2.5 h more than the default from the per-point times of a default run"
    day: null
  factorial:
    file: params/factorial.yaml
    what: the default with two replicates of the 32-corner fractional factorial design (64 corner runs of both arms)
    wall_s: null
    cpu_s: null
    how: "not run end to end; about 260 s per corner of both arms, so about 4.6 h more than the default"
    day: null
  lab:
    file: params/lab.yaml
    what: the whole pipeline and book on a lab's files without an F/T sensor (the committed fixtures)
    wall_s: 691
    cpu_s: null
    how: "dvc repro in a fresh clone, install not included (77 s), with a default run sharing the 2 cores; 469 s
      before the lab trained the paper's network (smoke-sized LSTM, 2026-12-17). Measured before the sensitivity
      sweep's base became a main run: a lab's sweep now simulates and fits one at the lab's sizes, not re-timed"
    day: "2026-12-23"
  paper:
    file: params/paper.yaml
    what: "the paper's sizes: 50 min of free space per arm, 1000 epochs, one full batch"
    wall_s: null
    cpu_s: null
    how: "not run; hours on 2 cores (the train stage prints its projection before it starts); a CUDA GPU is used when present"
    day: null
