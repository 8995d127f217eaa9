# forceest — every knob of `dvc repro`. Each key is documented in src/forceest/config.py.
# Default variant: runs end to end in ~7.5 min on 2 CPU cores (measured) (less data and
# fewer epochs than the paper; the book says so). Variants: params/smoke.yaml, params/paper.yaml.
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
data:
  source: sim             # sim | files (then fill data.freespace / data.contact)
  freespace: {}
  contact: {}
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
  threads: 2
baselines:
  bias_velocity_threshold: 0.02
  vs_index: flat
  vs_nlist: 256
  vs_nprobe: 8
  vs_k: 1
forces:
  damping: 0.0001
  cond_threshold: 1000
  frame: sensor
filter:
  k: 30
