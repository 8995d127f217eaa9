# forceest pipeline: data → prepare → train → estimate → filter (per robot) → analysis, sensitivity → report → book.
# Every stage runs a thin notebook with papermill; the values come from params.yaml.
stages:
  data:
    foreach: ${robots}
    do:
      cmd: >-
        mkdir -p results/notebooks && papermill -k python3 --no-progress-bar notebooks/01_data.ipynb results/notebooks/01_data_${item}.ipynb
        -p robot ${item} -p source ${data.source} -p seed ${seed}
        -p freespace_s ${sim.freespace_s} -p contact_s ${sim.contact_s} -p episode_s ${sim.episode_s}
        -p transient_s ${sim.transient_s} -p pid_step_s ${sim.pid_step_s}
        -y "{gravity_feedforward: ${sim.gravity_feedforward}, pwm_ripple: ${sim.pwm_ripple}}"
      deps:
      - src/forceest/pipeline.py
      - src/forceest/config.py
      - notebooks/01_data.ipynb
      - src/forceest/sim
      - src/forceest/robots
      - src/forceest/data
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
      outs:
      - data/raw/${item}_freespace.parquet
      - data/raw/${item}_contact.parquet
      - data/raw/${item}_transient.parquet
      - data/raw/${item}_pid_step.parquet
      - results/notebooks/01_data_${item}.ipynb:
          cache: false

  prepare:
    foreach: ${robots}
    do:
      cmd: >-
        mkdir -p results/notebooks && papermill -k python3 --no-progress-bar notebooks/02_prepare.ipynb results/notebooks/02_prepare_${item}.ipynb
        -p robot ${item} -p rate_hz ${data.rate_hz} -p val_frac ${data.val_frac} -p test_frac ${data.test_frac}
        -p window ${data.window}
      deps:
      - src/forceest/pipeline.py
      - src/forceest/config.py
      - notebooks/02_prepare.ipynb
      - src/forceest/data
      - data/raw/${item}_freespace.parquet
      - data/raw/${item}_contact.parquet
      params:
      - data.rate_hz
      - data.val_frac
      - data.test_frac
      - data.window
      outs:
      - data/prepared/${item}
      - results/notebooks/02_prepare_${item}.ipynb:
          cache: false

  train:
    foreach: ${robots}
    do:
      cmd: >-
        mkdir -p results/notebooks && papermill -k python3 --no-progress-bar notebooks/03_train.ipynb results/notebooks/03_train_${item}.ipynb
        -p robot ${item} -p seed ${seed} -p window ${data.window}
        -p hidden ${lstm.hidden} -p head ${lstm.head} -p epochs ${lstm.epochs} -p batch ${lstm.batch}
        -p lr ${lstm.lr} -p val_every ${lstm.val_every} -p patience ${lstm.patience}
        -p plateau_patience ${lstm.plateau_patience} -p threads ${lstm.threads}
        -p bias_velocity_threshold ${baselines.bias_velocity_threshold} -p bias_noise_multiple ${baselines.bias_noise_multiple} -p vs_index ${baselines.vs_index}
        -p vs_nlist ${baselines.vs_nlist} -p vs_nprobe ${baselines.vs_nprobe} -p vs_k ${baselines.vs_k}
      deps:
      - src/forceest/pipeline.py
      - src/forceest/config.py
      - notebooks/03_train.ipynb
      - src/forceest/estimators
      - data/prepared/${item}
      params:
      - seed
      - data.window
      - lstm
      - baselines
      outs:
      - models/${item}
      - results/notebooks/03_train_${item}.ipynb:
          cache: false

  estimate:
    foreach: ${robots}
    do:
      cmd: >-
        mkdir -p results/notebooks && papermill -k python3 --no-progress-bar notebooks/04_estimate.ipynb results/notebooks/04_estimate_${item}.ipynb
        -p robot ${item} -p damping ${forces.damping} -p cond_threshold ${forces.cond_threshold}
        -p frame ${forces.frame}
      deps:
      - src/forceest/pipeline.py
      - src/forceest/config.py
      - notebooks/04_estimate.ipynb
      - src/forceest/forces.py
      - src/forceest/estimators
      - data/prepared/${item}
      - models/${item}
      params:
      - forces
      outs:
      - results/estimates/${item}.parquet
      - results/notebooks/04_estimate_${item}.ipynb:
          cache: false

  filter:
    foreach: ${robots}
    do:
      cmd: >-
        mkdir -p results/notebooks && papermill -k python3 --no-progress-bar notebooks/05_filter.ipynb results/notebooks/05_filter_${item}.ipynb
        -p robot ${item} -p k ${filter.k}
      deps:
      - src/forceest/pipeline.py
      - src/forceest/config.py
      - notebooks/05_filter.ipynb
      - src/forceest/filters.py
      - results/estimates/${item}.parquet
      params:
      - filter.k
      outs:
      - results/filtered/${item}.parquet
      - results/notebooks/05_filter_${item}.ipynb:
          cache: false

  analysis:
    cmd: >-
      mkdir -p results/notebooks && papermill -k python3 --no-progress-bar notebooks/06_analysis.ipynb results/notebooks/06_analysis.ipynb
      -p seed ${seed} -p ablation_s ${sim.ablation_s}
    deps:
    - src/forceest/pipeline.py
    - src/forceest/config.py
    - notebooks/06_analysis.ipynb
    - src/forceest/analysis
    - src/forceest/report
    - src/forceest/metrics.py
    - src/forceest/io.py
    - src/forceest/sim
    - src/forceest/robots
    - src/forceest/data
    - src/forceest/forces.py
    - data/raw
    params:
    - robots
    - seed
    - sim.ablation_s
    outs:
    - results/analysis.json:
        cache: false
    - results/figures/fig5_transient.png
    - results/figures/fig5_transient.svg
    - results/figures/fig6_pid_position.png
    - results/figures/fig6_pid_position.svg
    - results/figures/fig7_pid_structure.png
    - results/figures/fig7_pid_structure.svg
    - results/notebooks/06_analysis.ipynb:
        cache: false
    plots:
    - results/figures/fig5_transient.csv:
        cache: false
        x: t
        y: tau1
    - results/figures/fig6_pid_position.csv:
        cache: false
        x: t
        y: tau1
    - results/figures/fig7_pid_structure.csv:
        cache: false

  sensitivity:
    foreach: ${robots}
    do:
      cmd: >-
        mkdir -p results/notebooks && papermill -k python3 --no-progress-bar notebooks/08_sensitivity.ipynb results/notebooks/08_sensitivity_${item}.ipynb
        -p robot ${item}
      deps:
      - src/forceest/pipeline.py
      - src/forceest/config.py
      - notebooks/08_sensitivity.ipynb
      - src/forceest/analysis/sensitivity.py
      - src/forceest/report/claims.py
      - src/forceest/report/paper.py
      - src/forceest/io.py
      - src/forceest/sim
      - src/forceest/robots
      - src/forceest/data
      - src/forceest/estimators
      - src/forceest/forces.py
      - src/forceest/filters.py
      - src/forceest/metrics.py
      params:
      - seed
      - robots
      - sensitivity
      - sim.episode_s
      - data
      - lstm
      - baselines
      - forces
      - filter.k
      outs:
      - results/sensitivity/${item}.csv
      - results/notebooks/08_sensitivity_${item}.ipynb:
          cache: false

  report:
    cmd: >-
      mkdir -p results/notebooks && papermill -k python3 --no-progress-bar notebooks/07_report.ipynb results/notebooks/07_report.ipynb
      -p k ${filter.k} -p seed ${seed}
    deps:
    - src/forceest/pipeline.py
    - src/forceest/config.py
    - notebooks/07_report.ipynb
    - src/forceest/report
    - src/forceest/analysis/sensitivity.py
    - src/forceest/metrics.py
    - src/forceest/io.py
    - src/forceest/robots
    - results/filtered
    - results/analysis.json
    - results/sensitivity
    - models
    - data/raw
    params:
    - robots
    - seed
    - filter.k
    outs:
    - results/tables
    - results/paper_comparison.csv:
        cache: false
    - results/claims.csv:
        cache: false
    - results/figures/fig8_sensitivity.png
    - results/figures/fig8_sensitivity.svg
    - results/figures/fig1_setup.png
    - results/figures/fig1_setup.svg
    - results/figures/fig2_lstm.png
    - results/figures/fig2_lstm.svg
    - results/figures/fig3_filter.png
    - results/figures/fig3_filter.svg
    - results/figures/fig4_methods_classic.png
    - results/figures/fig4_methods_classic.svg
    - results/figures/fig4_methods_si.png
    - results/figures/fig4_methods_si.svg
    - results/notebooks/07_report.ipynb:
        cache: false
    metrics:
    - results/metrics.json:
        cache: false
    plots:
    - results/figures/fig1_setup.csv:
        cache: false
    - results/figures/fig2_lstm.csv:
        cache: false
        x: epoch
        y: val_rmse
    - results/figures/fig3_filter.csv:
        cache: false
        x: t
    - results/figures/fig4_methods_classic.csv:
        cache: false
        x: t
    - results/figures/fig4_methods_si.csv:
        cache: false
        x: t
    - results/figures/fig8_sensitivity.csv:
        cache: false

  book:
    cmd: python -m forceest.book build
    deps:
    - book/_config.yml
    - book/_toc.yml
    - book/templates
    - book/intro.md
    - src/forceest/book.py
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
    outs:
    - book/_build/html:
        cache: false
