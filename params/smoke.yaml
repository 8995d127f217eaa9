# Smoke variant: the whole pipeline at toy sizes, for tests (numbers are meaningless). At these sizes (2026-12-24:
# 16 s of free space, 8 s of contact) its 36 notebook stages took 464 CPU-s (book/variants.yaml: how it was measured).
variant: smoke
seed: 0
robots: [classic, si]
sim: {freespace_s: 16, contact_s: 8, episode_s: 8, transient_s: 0.3, pid_step_s: 0.6, ablation_s: 1.5,
      gravity_feedforward: false, pwm_ripple: true, calibration_seeds: [4, 5]}
data: {source: sim, freespace: {}, contact: {}, reference: {}, known_force: {}, rate_hz: 200, val_frac: 0.1, test_frac: 0.1, window: 100}
lstm: {hidden: 8, head: 4, epochs: 2, batch: 8, lr: 0.001, val_every: 1, patience: 4, plateau_patience: 2,
       threads: 2, precision: fp32}
baselines: {bias_velocity_threshold: 0.0, bias_noise_multiple: 3.0, vs_index: flat, vs_nlist: 256, vs_nprobe: 8, vs_k: 1}
model_based: {coulomb_velocity: 0.01, accel_cutoff_hz: 20, hybrid_epochs: 2}
forces: {damping: 0.0001, cond_threshold: 1000, frame: sensor}
filter: {k: 30}
sensitivity: {si_friction: [1.0, 2.0], sense_noise: [1.0, 2.0], contact_speed: [1.0], ft_calibration_deg: [0.25, 2.0]}
tradeoff: {k_max: 30}
transfer: {robot: si, spread: 0.1, freespace_s: 8, contact_s: 4, epochs: 1, batch: 1, finetune_s: [2, 4], finetune_steps: 2}
curve: {minutes: [0.1, 0.2], replicates: 2, epochs: [1, 2], epoch_minutes: 0.1, paper_minutes: 50,
        paper_epochs: 1000}
replicates: {count: 1}
factorial: {replicates: 0, friction: [1.0, 2.0], effort_noise: [1.0, 2.0], rests: [true, false], contact_speed: [1.0, 0.25],
            mass_scale: [1.0, 1.2], epochs_x: [1.0, 0.25]}
# the calibrated world of params.yaml (`make calibrate` rewrites the calibrated values in every variant)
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
