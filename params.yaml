# forceest — every knob of `dvc repro`. Each key is documented in src/forceest/base/config.py (studies: study_params.py; world: world.py).
# Default variant: its measured fresh-clone time is in README.md, Variants (one figure, one place) (less
# data and fewer epochs than the paper; the book says so). Variants: params/smoke.yaml, params/paper.yaml.
variant: default
seed: 0
robots: [classic, si]
sim:
  freespace_s: 300        # paper: ~3000 s of teleoperation per robot
  contact_s: 150          # paper: 150 s
  episode_s: 60
  transient_s: 0.3
  pid_step_s: 0.6
  ablation_s: 20
  gravity_feedforward: false   # paper's Si had none
  pwm_ripple: true
  calibration_seeds: [4, 5, 6]   # fresh seeds on which the calibration targets are re-measured
data:
  source: sim             # sim | files (then fill data.freespace / data.contact)
  freespace: {}
  contact: {}
  reference: {}          # files without an F/T sensor: robot → the contact run's trajectory, unloaded
  known_force: {}        # files without an F/T sensor: robot → [Fx, Fy, Fz], the contact run's load, base [N]
  rate_hz: 200
  val_frac: 0.1
  test_frac: 0.1
  window: 1000
lstm:
  hidden: 128
  head: 64
  epochs: 60              # paper: 1000
  batch: 8                # windows per batch (paper: 32,764 → one full batch per epoch)
  lr: 0.001
  val_every: 5
  patience: 4
  plateau_patience: 2
  threads: 2              # CPU cores: a fit's joints, or a study's units (seeds, levels, points), one per core
  precision: fp32        # or bf16 autocast (see the benchmark: no gain at 8 windows per batch)
baselines:
  bias_velocity_threshold: 0.0   # 0: near-static = all |qd_j| < bias_noise_multiple x velocity-noise std
  bias_noise_multiple: 3.0
  vs_index: flat
  vs_nlist: 256
  vs_nprobe: 8
  vs_k: 1
model_based:               # beyond the paper: identified dynamics + friction, and an LSTM on its residual
  coulomb_velocity: 0.01   # tanh(qd / v) Coulomb shape [rad/s; m/s]
  accel_cutoff_hz: 20      # low-pass of the causal qdd
  hybrid_epochs: 5         # residual LSTM epochs (at most lstm.epochs)
forces:
  damping: 0.0001
  cond_threshold: 1000
  frame: sensor
filter:
  k: 30
sensitivity:              # the main run with one factor changed at a time, at its sizes and seed (base: the main run's level)
  si_friction: [1.0, 2.0]        # x identified Si Coulomb friction, joints 1-3
  sense_noise: [1.0, 2.0]        # x current-sense noise
  contact_speed: [0.25, 1.0]     # x operator stroke rate in contact (0.25: four times slower strokes)
  ft_calibration_deg: [0.25, 2.0] # sensor-to-base calibration error [deg]
tradeoff:                 # beyond the paper: causal post-filters, accuracy against added latency
  k_max: 60
transfer:                 # beyond the paper: two simulated units, masses and friction +-spread (smaller sizes)
  robot: si
  spread: 0.1
  freespace_s: 60
  contact_s: 30
  epochs: 10
  batch: 1                 # windows per batch (same CPU cost per epoch, more steps)
  finetune_s: [30, 120, 300]
  finetune_steps: 16       # gradient steps (windows, batch 1) of each fine-tuning, whatever its data
curve:                    # the NN's learning curve (free-space minutes x epochs, replicates); params/curve.yaml: to 20 min
  minutes: [0.75, 1.5]       # sizes fitted [min], beside the main run's sim.freespace_s (the cheap points)
  replicates: 3              # free-space recordings (and network seeds) per size
  epochs: [10, 20, 30, 40, 50, 60]   # NN budgets of the epoch axis
  epoch_minutes: 0.75        # the size the epoch axis is measured at
  paper_minutes: 50          # extrapolated to: the paper's free space per robot [min]
  paper_epochs: 1000         # and its epochs
replicates:               # independent replicates of the main run (new recordings, new fits): the claims rest on all
  count: 2                   # 3 run seeds in all: `seed`, seed + 1000, seed + 2000 (params/seeds.yaml: 5)
factorial:                # the sensitivity design: 2^(6-1) fractional factorial, [main run's level, other]
  replicates: 0              # 0: not run, else >= 2 (32 corners per replicate, each ~ a main run: ~2.3 h on 2 cores)
  friction: [1.0, 2.0]       # x Coulomb friction of joints 1-3 (both arms)
  effort_noise: [1.0, 2.0]   # x current-sense noise
  rests: [true, false]       # the operator's holds in free space and contact (first: world.teleop.rest)
  contact_speed: [1.0, 0.25] # x operator stroke rate in contact
  mass_scale: [1.0, 1.2]     # x every link's mass and inertia
  epochs_x: [1.0, 0.25]      # x lstm.epochs (early stopping keeps the best epoch, often far below 60)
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
