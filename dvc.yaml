# forceest pipeline: params → data → prepare → train → estimate → filter (per robot) → analysis, sensitivity
# → report → one stage per figure → book. Every stage runs a thin notebook through `python -m forceest.app.runner`
# (papermill, written atomically and stripped of run-to-run metadata); the values come from params.yaml.
# Each stage declares every forceest source file it runs: tests/test_stage_deps.py checks this list
# against the code's own imports (exactly: none missing, none extra; `python tests/stage_deps.py` prints
# dvc.yaml with the lists regenerated), so an edit to a module re-runs exactly the stages that use it.
stages:
  params:
    # always runs: the whole params.yaml is validated (an unknown or misspelt key stops here, named),
    # not only the keys of the stages that happen to run. The stamp never changes, so it re-runs nothing.
    cmd: python -m forceest.base.config check params.yaml --stamp results/params.ok --pipeline results/pipeline.yaml
    always_changed: true
    deps:
    - src/forceest/__init__.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    outs:  # cached like every output, so that `dvc pull` restores them with the rest
    - results/params.ok
    - results/pipeline.yaml  # a copy of dvc.yaml, for the book's reproduce boxes

  calibration:
    # never re-runs the search (`make calibrate` does, ~25 min): stops when the committed record
    # (src/forceest/base/calibration.json) no longer matches its inputs, else re-measures every calibration
    # target of the pre-registered split on fresh seeds (sim.calibration_seeds) and draws the trace
    cmd: python -m forceest.app.calibrate check --params params.yaml --out results/calibration
    deps:
    - results/params.ok
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/calibration.py
    - src/forceest/analysis/transient.py
    - src/forceest/app/__init__.py
    - src/forceest/app/calibrate.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/trials.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/estimation.py
    - src/forceest/core/filters.py
    - src/forceest/core/forces.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/preprocess.py
    - src/forceest/data/schema.py
    - src/forceest/estimators
    - src/forceest/report/__init__.py
    - src/forceest/report/figures.py
    - src/forceest/robots
    - src/forceest/sim
    params:
    - variant
    - world
    - sim.calibration_seeds
    outs:
    - results/calibration

  data:
    foreach: ${robots}
    do:
      cmd: >-
        python -m forceest.app.runner --stage data@${item} notebooks/01_data.ipynb results/notebooks/01_data_${item}.ipynb
        -p robot ${item} -p source ${data.source} -p seed ${seed}
        -p freespace_s ${sim.freespace_s} -p contact_s ${sim.contact_s} -p episode_s ${sim.episode_s}
        -p transient_s ${sim.transient_s} -p pid_step_s ${sim.pid_step_s}
        -y "{gravity_feedforward: ${sim.gravity_feedforward}, pwm_ripple: ${sim.pwm_ripple}}"
      deps:
      - results/params.ok
      - notebooks/01_data.ipynb
      - src/forceest/__init__.py
      - src/forceest/app/__init__.py
      - src/forceest/app/pipeline.py
      - src/forceest/app/runner.py
      - src/forceest/base/__init__.py
      - src/forceest/base/calibration.json
      - src/forceest/base/compute.py
      - src/forceest/base/config.py
      - src/forceest/base/errors.py
      - src/forceest/base/io.py
      - src/forceest/base/jsonio.py
      - src/forceest/base/names.py
      - src/forceest/base/ranges.py
      - src/forceest/base/study_params.py
      - src/forceest/base/world.py
      - src/forceest/base/yamlio.py
      - src/forceest/data/__init__.py
      - src/forceest/data/bags.py
      - src/forceest/data/csvscan.py
      - src/forceest/data/ingest.py
      - src/forceest/data/plausible.py
      - src/forceest/data/readers.py
      - src/forceest/data/schema.py
      - src/forceest/robots
      - src/forceest/sim
      params:
      - seed
      - data.source
      - data.freespace
      - data.contact
      - sim.freespace_s
      - sim.contact_s
      - sim.episode_s
      - sim.transient_s
      - sim.pid_step_s
      - sim.gravity_feedforward
      - sim.pwm_ripple
      - world
      outs:
      - data/raw/${item}_freespace.parquet
      - data/raw/${item}_contact.parquet
      - data/raw/${item}_transient.parquet
      - data/raw/${item}_pid_step.parquet
      - results/notebooks/01_data_${item}.ipynb

  prepare:
    foreach: ${robots}
    do:
      cmd: >-
        python -m forceest.app.runner --stage prepare@${item} notebooks/02_prepare.ipynb results/notebooks/02_prepare_${item}.ipynb
        -p robot ${item} -p rate_hz ${data.rate_hz} -p val_frac ${data.val_frac} -p test_frac ${data.test_frac}
        -p window ${data.window}
      deps:
      - notebooks/02_prepare.ipynb
      - src/forceest/__init__.py
      - src/forceest/app/__init__.py
      - src/forceest/app/pipeline.py
      - src/forceest/app/runner.py
      - src/forceest/base/__init__.py
      - src/forceest/base/calibration.json
      - src/forceest/base/compute.py
      - src/forceest/base/config.py
      - src/forceest/base/errors.py
      - src/forceest/base/io.py
      - src/forceest/base/jsonio.py
      - src/forceest/base/names.py
      - src/forceest/base/ranges.py
      - src/forceest/base/study_params.py
      - src/forceest/base/world.py
      - src/forceest/base/yamlio.py
      - src/forceest/data
      - src/forceest/robots
      - data/raw/${item}_freespace.parquet
      - data/raw/${item}_contact.parquet
      params:  # the whole section: a lab's params may leave data.reference or data.known_force out
      - data
      outs:
      - data/prepared/${item}
      - results/notebooks/02_prepare_${item}.ipynb

  train:
    foreach: ${robots}
    do:
      cmd: >-
        python -m forceest.app.runner --stage train@${item} notebooks/03_train.ipynb results/notebooks/03_train_${item}.ipynb
        -p robot ${item} -p seed ${seed} -p window ${data.window}
        -p hidden ${lstm.hidden} -p head ${lstm.head} -p epochs ${lstm.epochs} -p batch ${lstm.batch}
        -p lr ${lstm.lr} -p val_every ${lstm.val_every} -p patience ${lstm.patience}
        -p plateau_patience ${lstm.plateau_patience} -p threads ${lstm.threads} -p precision ${lstm.precision}
        -p bias_velocity_threshold ${baselines.bias_velocity_threshold} -p bias_noise_multiple ${baselines.bias_noise_multiple} -p vs_index ${baselines.vs_index}
        -p vs_nlist ${baselines.vs_nlist} -p vs_nprobe ${baselines.vs_nprobe} -p vs_k ${baselines.vs_k}
        -p coulomb_velocity ${model_based.coulomb_velocity} -p accel_cutoff_hz ${model_based.accel_cutoff_hz}
        -p hybrid_epochs ${model_based.hybrid_epochs}
      deps:
      - notebooks/03_train.ipynb
      - src/forceest/__init__.py
      - src/forceest/app/__init__.py
      - src/forceest/app/pipeline.py
      - src/forceest/app/runner.py
      - src/forceest/base/__init__.py
      - src/forceest/base/calibration.json
      - src/forceest/base/compute.py
      - src/forceest/base/config.py
      - src/forceest/base/errors.py
      - src/forceest/base/io.py
      - src/forceest/base/jsonio.py
      - src/forceest/base/names.py
      - src/forceest/base/paper.py
      - src/forceest/base/ranges.py
      - src/forceest/base/study_params.py
      - src/forceest/base/world.py
      - src/forceest/base/yamlio.py
      - src/forceest/core/__init__.py
      - src/forceest/core/estimation.py
      - src/forceest/core/filters.py
      - src/forceest/core/forces.py
      - src/forceest/core/metrics.py
      - src/forceest/data/__init__.py
      - src/forceest/data/preprocess.py
      - src/forceest/data/schema.py
      - src/forceest/estimators
      - src/forceest/robots
      - data/prepared/${item}
      params:
      - seed
      - data.window
      - lstm
      - baselines
      - model_based
      outs:
      - models/${item}
      - results/notebooks/03_train_${item}.ipynb

  estimate:
    foreach: ${robots}
    do:
      cmd: >-
        python -m forceest.app.runner --stage estimate@${item} notebooks/04_estimate.ipynb results/notebooks/04_estimate_${item}.ipynb
        -p robot ${item} -p damping ${forces.damping} -p cond_threshold ${forces.cond_threshold}
        -p frame ${forces.frame}
      deps:
      - notebooks/04_estimate.ipynb
      - src/forceest/__init__.py
      - src/forceest/app/__init__.py
      - src/forceest/app/pipeline.py
      - src/forceest/app/runner.py
      - src/forceest/base/__init__.py
      - src/forceest/base/calibration.json
      - src/forceest/base/compute.py
      - src/forceest/base/config.py
      - src/forceest/base/errors.py
      - src/forceest/base/io.py
      - src/forceest/base/jsonio.py
      - src/forceest/base/names.py
      - src/forceest/base/paper.py
      - src/forceest/base/ranges.py
      - src/forceest/base/study_params.py
      - src/forceest/base/world.py
      - src/forceest/base/yamlio.py
      - src/forceest/core/__init__.py
      - src/forceest/core/estimation.py
      - src/forceest/core/evaluation.py
      - src/forceest/core/filters.py
      - src/forceest/core/forces.py
      - src/forceest/core/metrics.py
      - src/forceest/data/__init__.py
      - src/forceest/data/preprocess.py
      - src/forceest/data/schema.py
      - src/forceest/estimators
      - src/forceest/robots
      - data/prepared/${item}
      - models/${item}
      params:
      - forces
      outs:
      - results/estimates/${item}.parquet
      - results/notebooks/04_estimate_${item}.ipynb

  filter:
    foreach: ${robots}
    do:
      cmd: >-
        python -m forceest.app.runner --stage filter@${item} notebooks/05_filter.ipynb results/notebooks/05_filter_${item}.ipynb
        -p robot ${item} -p k ${filter.k}
      deps:
      - notebooks/05_filter.ipynb
      - src/forceest/__init__.py
      - src/forceest/app/__init__.py
      - src/forceest/app/pipeline.py
      - src/forceest/app/runner.py
      - src/forceest/base/__init__.py
      - src/forceest/base/calibration.json
      - src/forceest/base/compute.py
      - src/forceest/base/config.py
      - src/forceest/base/errors.py
      - src/forceest/base/io.py
      - src/forceest/base/jsonio.py
      - src/forceest/base/names.py
      - src/forceest/base/paper.py
      - src/forceest/base/ranges.py
      - src/forceest/base/study_params.py
      - src/forceest/base/world.py
      - src/forceest/base/yamlio.py
      - src/forceest/core/__init__.py
      - src/forceest/core/estimation.py
      - src/forceest/core/evaluation.py
      - src/forceest/core/filters.py
      - src/forceest/core/forces.py
      - src/forceest/core/metrics.py
      - src/forceest/data/__init__.py
      - src/forceest/data/preprocess.py
      - src/forceest/data/schema.py
      - src/forceest/estimators
      - src/forceest/robots
      - results/estimates/${item}.parquet
      params:
      - filter.k
      outs:
      - results/filtered/${item}.parquet
      - results/notebooks/05_filter_${item}.ipynb

  analysis:
    cmd: >-
      python -m forceest.app.runner --stage analysis notebooks/06_analysis.ipynb results/notebooks/06_analysis.ipynb
      -p seed ${seed} -p ablation_s ${sim.ablation_s}
    deps:
    - notebooks/06_analysis.ipynb
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/ablation.py
    - src/forceest/analysis/transient.py
    - src/forceest/app/__init__.py
    - src/forceest/app/pipeline.py
    - src/forceest/app/runner.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/forces.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/preprocess.py
    - src/forceest/data/schema.py
    - src/forceest/robots
    - src/forceest/sim
    - data/raw
    params:
    - robots
    - seed
    - sim.ablation_s
    - world
    outs:
    - results/analysis.json
    - results/notebooks/06_analysis.ipynb

  sensitivity:
    foreach: ${robots}
    do:
      cmd: >-
        python -m forceest.app.runner --stage sensitivity@${item} notebooks/08_sensitivity.ipynb results/notebooks/08_sensitivity_${item}.ipynb
        -p robot ${item}
      deps:
      - results/params.ok
      - notebooks/08_sensitivity.ipynb
      - data/prepared/${item}
      - models/${item}
      - results/estimates/${item}.parquet
      - src/forceest/__init__.py
      - src/forceest/analysis/__init__.py
      - src/forceest/analysis/ablation.py
      - src/forceest/analysis/replicates.py
      - src/forceest/analysis/transient.py
      - src/forceest/analysis/workers.py
      - src/forceest/app/__init__.py
      - src/forceest/app/pipeline.py
      - src/forceest/app/runner.py
      - src/forceest/base/__init__.py
      - src/forceest/base/calibration.json
      - src/forceest/base/compute.py
      - src/forceest/base/config.py
      - src/forceest/base/errors.py
      - src/forceest/base/io.py
      - src/forceest/base/jsonio.py
      - src/forceest/base/names.py
      - src/forceest/base/paper.py
      - src/forceest/base/ranges.py
      - src/forceest/base/study_params.py
      - src/forceest/base/world.py
      - src/forceest/base/yamlio.py
      - src/forceest/core/__init__.py
      - src/forceest/core/estimation.py
      - src/forceest/core/evaluation.py
      - src/forceest/core/filters.py
      - src/forceest/core/forces.py
      - src/forceest/core/metrics.py
      - src/forceest/data/__init__.py
      - src/forceest/data/preprocess.py
      - src/forceest/data/schema.py
      - src/forceest/estimators
      - src/forceest/robots
      - src/forceest/sim
      - src/forceest/studies/__init__.py
      - src/forceest/studies/sensitivity/__init__.py
      - src/forceest/studies/sensitivity/analysis.py
      - src/forceest/studies/sensitivity/design.py
      params:
      - seed
      - robots
      - sensitivity
      - sim.freespace_s
      - sim.contact_s
      - sim.episode_s
      - sim.gravity_feedforward
      - sim.pwm_ripple
      - world
      - data
      - lstm
      - baselines
      - forces
      - filter.k
      outs:
      - results/sensitivity/${item}.csv
      - results/notebooks/08_sensitivity_${item}.ipynb

  tradeoff:
    # beyond the paper: every causal post-filter on the unfiltered estimates, RMSE against added latency
    foreach: ${robots}
    do:
      cmd: >-
        python -m forceest.app.runner --stage tradeoff@${item} notebooks/10_tradeoff.ipynb results/notebooks/10_tradeoff_${item}.ipynb
        -p robot ${item} -p k_max ${tradeoff.k_max}
      deps:
      - notebooks/10_tradeoff.ipynb
      - src/forceest/__init__.py
      - src/forceest/analysis/__init__.py
      - src/forceest/analysis/anatomy_design.py
      - src/forceest/analysis/tradeoff.py
      - src/forceest/app/__init__.py
      - src/forceest/app/pipeline.py
      - src/forceest/app/runner.py
      - src/forceest/base/__init__.py
      - src/forceest/base/calibration.json
      - src/forceest/base/compute.py
      - src/forceest/base/config.py
      - src/forceest/base/errors.py
      - src/forceest/base/io.py
      - src/forceest/base/jsonio.py
      - src/forceest/base/names.py
      - src/forceest/base/ranges.py
      - src/forceest/base/study_params.py
      - src/forceest/base/world.py
      - src/forceest/base/yamlio.py
      - src/forceest/core/__init__.py
      - src/forceest/core/filters.py
      - src/forceest/core/metrics.py
      - src/forceest/data/__init__.py
      - src/forceest/data/schema.py
      - src/forceest/report/__init__.py
      - src/forceest/report/readings.py
      - src/forceest/robots
      - results/estimates/${item}.parquet
      params:
      - tradeoff
      outs:
      - results/tradeoff/${item}.csv
      - results/notebooks/10_tradeoff_${item}.ipynb

  transfer:
    # beyond the paper: two simulated units of one arm, matched, transferred and fine-tuned
    cmd: >-
      python -m forceest.app.runner --stage transfer notebooks/11_transfer.ipynb results/notebooks/11_transfer.ipynb
    deps:
    - results/params.ok
    - notebooks/11_transfer.ipynb
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/transfer.py
    - src/forceest/app/__init__.py
    - src/forceest/app/pipeline.py
    - src/forceest/app/runner.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/estimation.py
    - src/forceest/core/filters.py
    - src/forceest/core/forces.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/preprocess.py
    - src/forceest/data/schema.py
    - src/forceest/estimators
    - src/forceest/robots
    - src/forceest/sim
    params:
    - seed
    - transfer
    - sim.episode_s
    - sim.gravity_feedforward
    - sim.pwm_ripple
    - world
    - data
    - lstm
    - baselines
    - model_based
    - forces
    - filter.k
    outs:
    - results/transfer
    - results/notebooks/11_transfer.ipynb

  curve:
    # the NN's learning curve: Table II's RMSE against free-space minutes and epochs, over replicates
    foreach: ${robots}
    do:
      cmd: >-
        python -m forceest.app.runner --stage curve@${item} notebooks/12_curve.ipynb results/notebooks/12_curve_${item}.ipynb
        -p robot ${item}
      deps:
      - results/params.ok
      - notebooks/12_curve.ipynb
      - src/forceest/__init__.py
      - src/forceest/analysis/__init__.py
      - src/forceest/analysis/curve.py
      - src/forceest/analysis/transfer.py
      - src/forceest/analysis/workers.py
      - src/forceest/app/__init__.py
      - src/forceest/app/pipeline.py
      - src/forceest/app/runner.py
      - src/forceest/base/__init__.py
      - src/forceest/base/calibration.json
      - src/forceest/base/compute.py
      - src/forceest/base/config.py
      - src/forceest/base/errors.py
      - src/forceest/base/io.py
      - src/forceest/base/jsonio.py
      - src/forceest/base/names.py
      - src/forceest/base/paper.py
      - src/forceest/base/ranges.py
      - src/forceest/base/study_params.py
      - src/forceest/base/world.py
      - src/forceest/base/yamlio.py
      - src/forceest/core/__init__.py
      - src/forceest/core/estimation.py
      - src/forceest/core/filters.py
      - src/forceest/core/forces.py
      - src/forceest/core/metrics.py
      - src/forceest/data/__init__.py
      - src/forceest/data/preprocess.py
      - src/forceest/data/schema.py
      - src/forceest/estimators
      - src/forceest/robots
      - src/forceest/sim
      - data/prepared/${item}/contact.parquet
      params:
      - seed
      - curve
      - sim.episode_s
      - sim.contact_s
      - sim.gravity_feedforward
      - sim.pwm_ripple
      - world
      - data
      - lstm
      - baselines
      - model_based
      - forces
      - filter.k
      outs:
      - results/curve/${item}.csv
      - results/notebooks/12_curve_${item}.ipynb

  units:
    # a lab's units of one kind (robots: [si_a, si_b] with files): each one's estimators on the others
    cmd: >-
      python -m forceest.app.runner --stage units notebooks/13_units.ipynb results/notebooks/13_units.ipynb
    deps:
    - results/params.ok
    - notebooks/13_units.ipynb
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/units.py
    - src/forceest/app/__init__.py
    - src/forceest/app/pipeline.py
    - src/forceest/app/runner.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/estimation.py
    - src/forceest/core/evaluation.py
    - src/forceest/core/filters.py
    - src/forceest/core/forces.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/preprocess.py
    - src/forceest/data/schema.py
    - src/forceest/estimators
    - src/forceest/robots
    - models
    - data/prepared
    params:
    - robots
    - forces
    outs:
    - results/units
    - results/notebooks/13_units.ipynb

  diagnostics:
    # where each method's error lives (the anatomy) and what the model-based baseline identified: tables the
    # report stage copies (it computes none of them)
    cmd: >-
      python -m forceest.app.runner --stage diagnostics notebooks/16_diagnostics.ipynb results/notebooks/16_diagnostics.ipynb
    deps:
    - results/params.ok
    - notebooks/16_diagnostics.ipynb
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/ablation.py
    - src/forceest/analysis/anatomy.py
    - src/forceest/analysis/anatomy_design.py
    - src/forceest/analysis/identified.py
    - src/forceest/analysis/learnable.py
    - src/forceest/analysis/replicates.py
    - src/forceest/analysis/transient.py
    - src/forceest/analysis/workers.py
    - src/forceest/app/__init__.py
    - src/forceest/app/pipeline.py
    - src/forceest/app/runner.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/estimation.py
    - src/forceest/core/evaluation.py
    - src/forceest/core/filters.py
    - src/forceest/core/forces.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/preprocess.py
    - src/forceest/data/schema.py
    - src/forceest/estimators
    - src/forceest/robots
    - src/forceest/sim
    - results/filtered
    - models
    - data/prepared
    params:
    - robots
    - filter.k
    - forces
    - seed
    - sim
    - world
    - data
    outs:
    - results/diagnostics
    - results/notebooks/16_diagnostics.ipynb

  replicate:
    # the main run of each robot again under every seed of replicates.seeds: the claims rest on all of them
    foreach: ${robots}
    do:
      cmd: >-
        python -m forceest.app.runner --stage replicate@${item} notebooks/14_replicate.ipynb results/notebooks/14_replicate_${item}.ipynb
        -p robot ${item}
      deps:
      - results/params.ok
      - notebooks/14_replicate.ipynb
      - src/forceest/__init__.py
      - src/forceest/analysis/__init__.py
      - src/forceest/analysis/ablation.py
      - src/forceest/analysis/replicates.py
      - src/forceest/analysis/transient.py
      - src/forceest/analysis/workers.py
      - src/forceest/app/__init__.py
      - src/forceest/app/runner.py
      - src/forceest/base/__init__.py
      - src/forceest/base/calibration.json
      - src/forceest/base/compute.py
      - src/forceest/base/config.py
      - src/forceest/base/errors.py
      - src/forceest/base/io.py
      - src/forceest/base/jsonio.py
      - src/forceest/base/names.py
      - src/forceest/base/paper.py
      - src/forceest/base/ranges.py
      - src/forceest/base/study_params.py
      - src/forceest/base/world.py
      - src/forceest/base/yamlio.py
      - src/forceest/core/__init__.py
      - src/forceest/core/estimation.py
      - src/forceest/core/evaluation.py
      - src/forceest/core/filters.py
      - src/forceest/core/forces.py
      - src/forceest/core/metrics.py
      - src/forceest/data/__init__.py
      - src/forceest/data/preprocess.py
      - src/forceest/data/schema.py
      - src/forceest/estimators
      - src/forceest/robots
      - src/forceest/sim
      params:
      - seed
      - replicates
      - sim
      - world
      - data
      - lstm
      - baselines
      - model_based
      - forces
      outs:
      - results/replicates/${item}
      - results/notebooks/14_replicate_${item}.ipynb

  factorial:
    # the sensitivity design: a replicated 2^(6-1) fractional factorial whose base corner is the main run
    foreach: ${robots}
    do:
      cmd: >-
        python -m forceest.app.runner --stage factorial@${item} notebooks/15_factorial.ipynb results/notebooks/15_factorial_${item}.ipynb
        -p robot ${item}
      deps:
      - results/params.ok
      - notebooks/15_factorial.ipynb
      - src/forceest/__init__.py
      - src/forceest/analysis/__init__.py
      - src/forceest/analysis/ablation.py
      - src/forceest/analysis/replicates.py
      - src/forceest/analysis/transient.py
      - src/forceest/analysis/workers.py
      - src/forceest/app/__init__.py
      - src/forceest/app/runner.py
      - src/forceest/base/__init__.py
      - src/forceest/base/calibration.json
      - src/forceest/base/compute.py
      - src/forceest/base/config.py
      - src/forceest/base/errors.py
      - src/forceest/base/io.py
      - src/forceest/base/jsonio.py
      - src/forceest/base/names.py
      - src/forceest/base/paper.py
      - src/forceest/base/ranges.py
      - src/forceest/base/study_params.py
      - src/forceest/base/world.py
      - src/forceest/base/yamlio.py
      - src/forceest/core/__init__.py
      - src/forceest/core/estimation.py
      - src/forceest/core/evaluation.py
      - src/forceest/core/filters.py
      - src/forceest/core/forces.py
      - src/forceest/core/metrics.py
      - src/forceest/data/__init__.py
      - src/forceest/data/preprocess.py
      - src/forceest/data/schema.py
      - src/forceest/estimators
      - src/forceest/robots
      - src/forceest/sim
      - src/forceest/studies/__init__.py
      - src/forceest/studies/factorial/__init__.py
      - src/forceest/studies/factorial/analysis.py
      - src/forceest/studies/factorial/design.py
      params:
      - seed
      - factorial
      - sim
      - world
      - data
      - lstm
      - baselines
      - model_based
      - forces
      - filter
      outs:
      - results/factorial/${item}
      - results/notebooks/15_factorial_${item}.ipynb

  report:
    cmd: >-
      python -m forceest.app.runner --stage report notebooks/07_report.ipynb results/notebooks/07_report.ipynb
      -p k ${filter.k} -p seed ${seed}
    deps:
    - notebooks/07_report.ipynb
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/ablation.py
    - src/forceest/analysis/anatomy_design.py
    - src/forceest/analysis/replicates.py
    - src/forceest/analysis/transient.py
    - src/forceest/analysis/workers.py
    - src/forceest/app/__init__.py
    - src/forceest/app/pipeline.py
    - src/forceest/app/runner.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/numbers.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/estimation.py
    - src/forceest/core/evaluation.py
    - src/forceest/core/filters.py
    - src/forceest/core/forces.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/preprocess.py
    - src/forceest/data/schema.py
    - src/forceest/estimators
    - src/forceest/report/__init__.py
    - src/forceest/report/claims.py
    - src/forceest/report/curve.py
    - src/forceest/report/figures.py
    - src/forceest/report/readings.py
    - src/forceest/report/seeds.py
    - src/forceest/report/studies.py
    - src/forceest/report/tables.py
    - src/forceest/robots
    - src/forceest/sim
    - src/forceest/studies/__init__.py
    - src/forceest/studies/factorial/__init__.py
    - src/forceest/studies/factorial/design.py
    - src/forceest/studies/factorial/tables.py
    - src/forceest/studies/sensitivity/__init__.py
    - src/forceest/studies/sensitivity/design.py
    - src/forceest/studies/sensitivity/tables.py
    - results/filtered
    - results/analysis.json
    - results/sensitivity
    - results/tradeoff
    - results/transfer
    - results/curve
    - results/units
    - results/replicates
    - results/factorial
    - results/calibration
    - results/diagnostics
    - models
    params:
    - robots
    - seed
    - filter.k
    - curve
    - sim.freespace_s
    - lstm.epochs
    - lstm.val_every
    - model_based.hybrid_epochs
    - data.window
    - data.rate_hz
    outs:
    - results/tables
    - results/paper_comparison.csv
    - results/claims.csv
    - results/notebooks/07_report.ipynb
    metrics:
    - results/metrics.json

  fig1_setup:
    cmd: >-
      python -m forceest.app.runner --stage fig1_setup notebooks/09_figure.ipynb results/notebooks/09_figure_fig1_setup.ipynb
      -p name fig1_setup
    deps:
    - notebooks/09_figure.ipynb
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/transient.py
    - src/forceest/app/__init__.py
    - src/forceest/app/pipeline.py
    - src/forceest/app/runner.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/schema.py
    - src/forceest/report/__init__.py
    - src/forceest/report/figures.py
    - src/forceest/report/makers.py
    - src/forceest/report/registry.py
    - src/forceest/robots
    - data/raw
    params:
    - robots
    outs:
    - results/figures/fig1_setup.png
    - results/figures/fig1_setup.svg
    - results/notebooks/09_figure_fig1_setup.ipynb
    plots:
    - results/figures/fig1_setup.csv
  fig2_lstm:
    cmd: >-
      python -m forceest.app.runner --stage fig2_lstm notebooks/09_figure.ipynb results/notebooks/09_figure_fig2_lstm.ipynb
      -p name fig2_lstm
    deps:
    - notebooks/09_figure.ipynb
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/transient.py
    - src/forceest/app/__init__.py
    - src/forceest/app/pipeline.py
    - src/forceest/app/runner.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/schema.py
    - src/forceest/report/__init__.py
    - src/forceest/report/figures.py
    - src/forceest/report/makers.py
    - src/forceest/report/registry.py
    - src/forceest/robots
    - models
    - data/raw
    params:
    - robots
    outs:
    - results/figures/fig2_lstm.png
    - results/figures/fig2_lstm.svg
    - results/notebooks/09_figure_fig2_lstm.ipynb
    plots:
    - results/figures/fig2_lstm.csv:
        x: epoch
        y: val_rmse_over_first
  fig3_filter:
    cmd: >-
      python -m forceest.app.runner --stage fig3_filter notebooks/09_figure.ipynb results/notebooks/09_figure_fig3_filter.ipynb
      -p name fig3_filter
    deps:
    - notebooks/09_figure.ipynb
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/transient.py
    - src/forceest/app/__init__.py
    - src/forceest/app/pipeline.py
    - src/forceest/app/runner.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/schema.py
    - src/forceest/report/__init__.py
    - src/forceest/report/figures.py
    - src/forceest/report/makers.py
    - src/forceest/report/registry.py
    - src/forceest/robots
    - results/filtered
    params:
    - robots
    outs:
    - results/figures/fig3_filter.png
    - results/figures/fig3_filter.svg
    - results/notebooks/09_figure_fig3_filter.ipynb
    plots:
    - results/figures/fig3_filter.csv:
        x: t
        y: lstm_Fx
  fig4_methods:
    cmd: >-
      python -m forceest.app.runner --stage fig4_methods notebooks/09_figure.ipynb results/notebooks/09_figure_fig4_methods.ipynb
      -p name fig4_methods
    deps:
    - notebooks/09_figure.ipynb
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/transient.py
    - src/forceest/app/__init__.py
    - src/forceest/app/pipeline.py
    - src/forceest/app/runner.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/schema.py
    - src/forceest/report/__init__.py
    - src/forceest/report/figures.py
    - src/forceest/report/makers.py
    - src/forceest/report/registry.py
    - src/forceest/robots
    - results/filtered
    params:
    - robots
    outs:
    - results/figures/fig4_methods.png
    - results/figures/fig4_methods.svg
    - results/notebooks/09_figure_fig4_methods.ipynb
    plots:
    - results/figures/fig4_methods.csv:
        x: t
        y: truth_Fx
  fig5_transient:
    cmd: >-
      python -m forceest.app.runner --stage fig5_transient notebooks/09_figure.ipynb results/notebooks/09_figure_fig5_transient.ipynb
      -p name fig5_transient
    deps:
    - notebooks/09_figure.ipynb
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/transient.py
    - src/forceest/app/__init__.py
    - src/forceest/app/pipeline.py
    - src/forceest/app/runner.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/schema.py
    - src/forceest/report/__init__.py
    - src/forceest/report/figures.py
    - src/forceest/report/makers.py
    - src/forceest/report/registry.py
    - src/forceest/robots
    - data/raw
    - results/analysis.json
    params:
    - robots
    outs:
    - results/figures/fig5_transient.png
    - results/figures/fig5_transient.svg
    - results/notebooks/09_figure_fig5_transient.ipynb
    plots:
    - results/figures/fig5_transient.csv:
        x: t
        y: tau1
  fig6_pid_position:
    cmd: >-
      python -m forceest.app.runner --stage fig6_pid_position notebooks/09_figure.ipynb results/notebooks/09_figure_fig6_pid_position.ipynb
      -p name fig6_pid_position
    deps:
    - notebooks/09_figure.ipynb
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/transient.py
    - src/forceest/app/__init__.py
    - src/forceest/app/pipeline.py
    - src/forceest/app/runner.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/schema.py
    - src/forceest/report/__init__.py
    - src/forceest/report/figures.py
    - src/forceest/report/makers.py
    - src/forceest/report/registry.py
    - src/forceest/robots
    - data/raw
    - results/analysis.json
    params:
    - robots
    outs:
    - results/figures/fig6_pid_position.png
    - results/figures/fig6_pid_position.svg
    - results/notebooks/09_figure_fig6_pid_position.ipynb
    plots:
    - results/figures/fig6_pid_position.csv:
        x: t
        y: tau1
  fig7_pid_structure:
    cmd: >-
      python -m forceest.app.runner --stage fig7_pid_structure notebooks/09_figure.ipynb results/notebooks/09_figure_fig7_pid_structure.ipynb
      -p name fig7_pid_structure
    deps:
    - notebooks/09_figure.ipynb
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/transient.py
    - src/forceest/app/__init__.py
    - src/forceest/app/pipeline.py
    - src/forceest/app/runner.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/numbers.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/evaluation.py
    - src/forceest/core/forces.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/schema.py
    - src/forceest/report/__init__.py
    - src/forceest/report/claims.py
    - src/forceest/report/figures.py
    - src/forceest/report/makers.py
    - src/forceest/report/registry.py
    - src/forceest/report/tables.py
    - src/forceest/robots
    - results/analysis.json
    params:
    - robots
    outs:
    - results/figures/fig7_pid_structure.png
    - results/figures/fig7_pid_structure.svg
    - results/notebooks/09_figure_fig7_pid_structure.ipynb
    plots:
    - results/figures/fig7_pid_structure.csv
  fig8_sensitivity:
    cmd: >-
      python -m forceest.app.runner --stage fig8_sensitivity notebooks/09_figure.ipynb results/notebooks/09_figure_fig8_sensitivity.ipynb
      -p name fig8_sensitivity
    deps:
    - notebooks/09_figure.ipynb
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/anatomy_design.py
    - src/forceest/analysis/transient.py
    - src/forceest/app/__init__.py
    - src/forceest/app/pipeline.py
    - src/forceest/app/runner.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/numbers.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/schema.py
    - src/forceest/report/__init__.py
    - src/forceest/report/claims.py
    - src/forceest/report/curve.py
    - src/forceest/report/figures.py
    - src/forceest/report/makers.py
    - src/forceest/report/readings.py
    - src/forceest/report/registry.py
    - src/forceest/report/studies.py
    - src/forceest/robots
    - src/forceest/studies/__init__.py
    - src/forceest/studies/factorial/__init__.py
    - src/forceest/studies/factorial/design.py
    - src/forceest/studies/factorial/tables.py
    - src/forceest/studies/sensitivity/__init__.py
    - src/forceest/studies/sensitivity/design.py
    - src/forceest/studies/sensitivity/tables.py
    - results/sensitivity
    params:
    - robots
    outs:
    - results/figures/fig8_sensitivity.png
    - results/figures/fig8_sensitivity.svg
    - results/notebooks/09_figure_fig8_sensitivity.ipynb
    plots:
    - results/figures/fig8_sensitivity.csv
  fig9_filters:
    cmd: >-
      python -m forceest.app.runner --stage fig9_filters notebooks/09_figure.ipynb results/notebooks/09_figure_fig9_filters.ipynb
      -p name fig9_filters
    deps:
    - notebooks/09_figure.ipynb
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/anatomy_design.py
    - src/forceest/analysis/transient.py
    - src/forceest/app/__init__.py
    - src/forceest/app/pipeline.py
    - src/forceest/app/runner.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/numbers.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/schema.py
    - src/forceest/report/__init__.py
    - src/forceest/report/beyond.py
    - src/forceest/report/claims.py
    - src/forceest/report/curve.py
    - src/forceest/report/figures.py
    - src/forceest/report/makers.py
    - src/forceest/report/readings.py
    - src/forceest/report/registry.py
    - src/forceest/report/studies.py
    - src/forceest/robots
    - src/forceest/studies/__init__.py
    - src/forceest/studies/factorial/__init__.py
    - src/forceest/studies/factorial/design.py
    - src/forceest/studies/factorial/tables.py
    - src/forceest/studies/sensitivity/__init__.py
    - src/forceest/studies/sensitivity/design.py
    - src/forceest/studies/sensitivity/tables.py
    - results/tradeoff
    - results/estimates  # only the data source, for the title
    params:
    - robots
    outs:
    - results/figures/fig9_filters.png
    - results/figures/fig9_filters.svg
    - results/notebooks/09_figure_fig9_filters.ipynb
    plots:
    - results/figures/fig9_filters.csv
  fig10_transfer:
    cmd: >-
      python -m forceest.app.runner --stage fig10_transfer notebooks/09_figure.ipynb results/notebooks/09_figure_fig10_transfer.ipynb
      -p name fig10_transfer
    deps:
    - notebooks/09_figure.ipynb
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/transient.py
    - src/forceest/app/__init__.py
    - src/forceest/app/pipeline.py
    - src/forceest/app/runner.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/schema.py
    - src/forceest/report/__init__.py
    - src/forceest/report/beyond.py
    - src/forceest/report/figures.py
    - src/forceest/report/makers.py
    - src/forceest/report/registry.py
    - src/forceest/robots
    - results/transfer
    params:
    - robots
    outs:
    - results/figures/fig10_transfer.png
    - results/figures/fig10_transfer.svg
    - results/notebooks/09_figure_fig10_transfer.ipynb
    plots:
    - results/figures/fig10_transfer.csv
  fig11_curve:
    cmd: >-
      python -m forceest.app.runner --stage fig11_curve notebooks/09_figure.ipynb results/notebooks/09_figure_fig11_curve.ipynb
      -p name fig11_curve
    deps:
    - notebooks/09_figure.ipynb
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/transient.py
    - src/forceest/app/__init__.py
    - src/forceest/app/pipeline.py
    - src/forceest/app/runner.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/schema.py
    - src/forceest/report/__init__.py
    - src/forceest/report/curve.py
    - src/forceest/report/figures.py
    - src/forceest/report/makers.py
    - src/forceest/report/registry.py
    - src/forceest/robots
    - results/tables/curve_points.csv
    - results/tables/curve_fit.csv
    params:
    - robots
    outs:
    - results/figures/fig11_curve.png
    - results/figures/fig11_curve.svg
    - results/notebooks/09_figure_fig11_curve.ipynb
    plots:
    - results/figures/fig11_curve.csv
  fig12_anatomy:
    cmd: >-
      python -m forceest.app.runner --stage fig12_anatomy notebooks/09_figure.ipynb results/notebooks/09_figure_fig12_anatomy.ipynb
      -p name fig12_anatomy
    deps:
    - notebooks/09_figure.ipynb
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/anatomy_design.py
    - src/forceest/analysis/transient.py
    - src/forceest/app/__init__.py
    - src/forceest/app/pipeline.py
    - src/forceest/app/runner.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/core/__init__.py
    - src/forceest/core/metrics.py
    - src/forceest/data/__init__.py
    - src/forceest/data/schema.py
    - src/forceest/report/__init__.py
    - src/forceest/report/anatomy.py
    - src/forceest/report/figures.py
    - src/forceest/report/makers.py
    - src/forceest/report/registry.py
    - src/forceest/robots
    - results/tables/anatomy.csv
    - results/tables/sma_split.csv
    params:
    - robots
    outs:
    - results/figures/fig12_anatomy.png
    - results/figures/fig12_anatomy.svg
    - results/notebooks/09_figure_fig12_anatomy.ipynb
    plots:
    - results/figures/fig12_anatomy.csv
  book:
    # The HTML is not hashed into dvc.lock: its provenance page names the commit it was built from,
    # which no run can know in advance. The manifest (sha256 of every rendered source but that page)
    # is what DVC tracks, so a fresh run reproduces dvc.lock byte for byte.
    cmd: python -m forceest.book build
    deps:
    - book/_config.yml
    - book/_toc.yml
    - book/references.bib
    - book/templates
    - book/bibliography.md
    - book/cli.md
    - book/variants.yaml
    - params/smoke.yaml
    - params/seeds.yaml
    - params/curve.yaml
    - params/factorial.yaml
    - params/lab.yaml
    - params/paper.yaml
    - book/_static
    - src/forceest/__init__.py
    - src/forceest/analysis/__init__.py
    - src/forceest/analysis/anatomy_design.py
    - src/forceest/base/__init__.py
    - src/forceest/base/calibration.json
    - src/forceest/base/compute.py
    - src/forceest/base/config.py
    - src/forceest/base/errors.py
    - src/forceest/base/io.py
    - src/forceest/base/jsonio.py
    - src/forceest/base/names.py
    - src/forceest/base/numbers.py
    - src/forceest/base/paper.py
    - src/forceest/base/ranges.py
    - src/forceest/base/study_params.py
    - src/forceest/base/text.py
    - src/forceest/base/world.py
    - src/forceest/base/yamlio.py
    - src/forceest/book/__init__.py
    - src/forceest/book/anatomy_chapter.py
    - src/forceest/book/beyond_chapter.py
    - src/forceest/book/boxes.py
    - src/forceest/book/builder.py
    - src/forceest/book/context.py
    - src/forceest/book/graph.py
    - src/forceest/book/lab_chapter.py
    - src/forceest/book/links.py
    - src/forceest/book/manual_chapters.py
    - src/forceest/book/methods_chapter.py
    - src/forceest/book/paper_chapters.py
    - src/forceest/book/provenance.py
    - src/forceest/book/results.py
    - src/forceest/book/seeds_chapter.py
    - src/forceest/book/sphinx_ext.py
    - src/forceest/book/world_chapter.py
    - src/forceest/data/__init__.py
    - src/forceest/data/bags.py
    - src/forceest/data/csvscan.py
    - src/forceest/data/plausible.py
    - src/forceest/data/readers.py
    - src/forceest/data/schema.py
    - src/forceest/report/__init__.py
    - src/forceest/report/fmt.py
    - src/forceest/report/readings.py
    - src/forceest/report/registry.py
    - src/forceest/robots
    - src/forceest/studies/__init__.py
    - src/forceest/studies/factorial/__init__.py
    - src/forceest/studies/factorial/chapter.md
    - src/forceest/studies/factorial/chapter.py
    - src/forceest/studies/sensitivity/__init__.py
    - src/forceest/studies/sensitivity/chapter.md
    - src/forceest/studies/sensitivity/chapter.py
    - src/forceest/studies/sensitivity/design.py
    - results/pipeline.yaml
    - results/calibration
    - results/tables
    - results/paper_comparison.csv
    - results/claims.csv
    - results/metrics.json
    - results/analysis.json
    - results/figures
    - results/notebooks
    - models
    - data/raw
    params:
    - variant
    - robots
    - seed
    - sim
    - data
    - lstm
    - baselines
    - forces
    - filter
    - sensitivity
    - model_based
    - tradeoff
    - transfer
    - curve
    - world
    outs:
    - book/_build/manifest.json
