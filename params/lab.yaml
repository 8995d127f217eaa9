# Lab variant: the whole pipeline and book on a lab's own files, here the committed fixtures of tests/fixtures/lab
# (SIMULATED Classic runs written as a lab's logger writes them: header-less CSV, 21 columns q, qd, tau of six joints
# and the jaw, 200 Hz, no F/T sensor). Point the paths at your files, then `cp params/lab.yaml params.yaml &&
# make repro` (the book's page "Using your own recordings"). The studies at about the smoke variant's sizes (the
# files set the data's sizes).
variant: lab
seed: 0
robots: [classic]
sim: {freespace_s: 40, contact_s: 20, episode_s: 20, transient_s: 0.3, pid_step_s: 0.6, ablation_s: 3,
      gravity_feedforward: false, pwm_ripple: true, calibration_seeds: [4, 5]}
data:
  source: files
  rate_hz: 200
  val_frac: 0.1
  test_frac: 0.1
  window: 200
  # each file: header-less CSV at 200 Hz; mapping: canonical name → 0-based column (6, 13, 20: the jaw, unused)
  freespace:                 # robot → a file, {path, format, …}, or a list of them (the episodes of one recording)
    classic:
      - path: tests/fixtures/lab/freespace_1.csv.gz
        format: csv
        header: false
        rate_hz: 200
        mapping: {q1: 0, q2: 1, q3: 2, q4: 3, q5: 4, q6: 5, qd1: 7, qd2: 8, qd3: 9, qd4: 10, qd5: 11, qd6: 12, tau1: 14, tau2: 15,
          tau3: 16, tau4: 17, tau5: 18, tau6: 19}
      - path: tests/fixtures/lab/freespace_2.csv.gz
        format: csv
        header: false
        rate_hz: 200
        mapping: {q1: 0, q2: 1, q3: 2, q4: 3, q5: 4, q6: 5, qd1: 7, qd2: 8, qd3: 9, qd4: 10, qd5: 11, qd6: 12, tau1: 14, tau2: 15,
          tau3: 16, tau4: 17, tau5: 18, tau6: 19}
  contact:                   # the run to score: here under a known load, with no F/T sensor columns
    classic:
      path: tests/fixtures/lab/loaded.csv.gz
      format: csv
      header: false
      rate_hz: 200
      mapping: {q1: 0, q2: 1, q3: 2, q4: 3, q5: 4, q6: 5, qd1: 7, qd2: 8, qd3: 9, qd4: 10, qd5: 11, qd6: 12, tau1: 14, tau2: 15,
        tau3: 16, tau4: 17, tau5: 18, tau6: 19}
  reference:                 # the same trajectory unloaded: loaded − unloaded measured-only force is the reference
    classic:
      path: tests/fixtures/lab/unloaded.csv.gz
      format: csv
      header: false
      rate_hz: 200
      mapping: {q1: 0, q2: 1, q3: 2, q4: 3, q5: 4, q6: 5, qd1: 7, qd2: 8, qd3: 9, qd4: 10, qd5: 11, qd6: 12, tau1: 14, tau2: 15,
        tau3: 16, tau4: 17, tau5: 18, tau6: 19}
  known_force:               # the load of the contact run, base frame [N] (leave out when unknown)
    classic: [0.8, -0.5, 2.0]
# the paper's network (hidden 128, head 64) as in the default run; a lab's files are small (here 60 s of free space,
# 48 one-second windows), so more epochs than the default's 60, ended by early stopping when validation stalls
lstm: {hidden: 128, head: 64, epochs: 100, batch: 8, lr: 0.001, val_every: 5, patience: 4, plateau_patience: 2,
       threads: 2, precision: fp32}
baselines: {bias_velocity_threshold: 0.0, bias_noise_multiple: 3.0, vs_index: flat, vs_nlist: 256, vs_nprobe: 8, vs_k: 1}
model_based: {coulomb_velocity: 0.01, accel_cutoff_hz: 20, hybrid_epochs: 2}
forces: {damping: 0.0001, cond_threshold: 1000, frame: sensor}
filter: {k: 30}
sensitivity: {si_friction: [1.0, 2.0], sense_noise: [1.0], contact_speed: [1.0], ft_calibration_deg: [0.25, 2.0]}
tradeoff: {k_max: 30}
transfer: {robot: si, spread: 0.1, freespace_s: 20, contact_s: 10, epochs: 1, batch: 1, finetune_s: [5, 10], finetune_steps: 2}
curve: {minutes: [0.15, 0.3], replicates: 2, epochs: [5, 10, 20], epoch_minutes: 0.15, paper_minutes: 50,
        paper_epochs: 1000}
# the calibrated world of params.yaml (`make calibrate` rewrites the calibrated values in every variant)
replicates: {count: 0}    # a lab's own recordings are one replicate (a replicate re-simulates)
factorial: {replicates: 0, friction: [1.0, 2.0], effort_noise: [1.0, 2.0], rests: [true, false], contact_speed: [1.0, 0.25],
            mass_scale: [1.0, 1.2], epochs_x: [1.0, 0.25]}
world:                    # the simulated world's physics beyond the rigid body (src/forceest/base/world.py: sources, ranges)
  teleop:                 # declared from what teleoperation looks like, never fitted
    rest: true
    rest_fraction: 0.3
    hold_min_s: 0.5
    hold_max_s: 4.0
    contact_hold: true
    contact_hold_prob: 0.5
    contact_hold_max_s: 2.0
  friction:
    lugre: true
    stiction_ratio: 1.4896127 # calibrated
    bristle_rad: 0.001
    bristle_m: 0.0001
    bristle_damping: 1.0
    position: true
    position_amplitude: 0.15
    position_period_rad: 0.6
    position_period_m: 0.02
    drift: true
    drift_std_classic: 0.4171007     # calibrated
    drift_std_si: 0.27516306 # calibrated
    drift_tau_s: 20.0
  drive:
    noise_in_loop: true
    sense_noise_scale: 7.2816738 # calibrated
    pwm_hz: 72000.0         # documented (dRAC firmware)
    adc_locked: true        # documented: the ADC converts at a fixed tick of each PWM cycle
    clock_ppm: 30.0
    jitter_us: 1.0
  mass:                      # calibrated
    si_pitch_com_m: 0.18652723
    si_insertion_kg: 1.3231386
    classic_insertion_kg: 0.16150408
    classic_counter_scale: 1.2745423
  contact:                   # calibrated: stroke depth (sides, top) [m]
    classic: [0.010647296, 0.0040541478]
    si: [0.0021111892, 0.014054956]
  backlash: true
  backlash_rad: 0.001
