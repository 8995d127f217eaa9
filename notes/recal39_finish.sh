#!/usr/bin/env bash
# Finish branch recal-39 (issue 39): the calibration to its 220 trials, then the tests and the default run that the
# merge into main needs. Run from a worktree of recal-39 (git worktree add /tmp/recal recal-39), in the background;
# each step logs to /tmp/recal39_*.log and stops the script when it fails.
set -euo pipefail
cd "$(git rev-parse --show-toplevel)"
make setup
# 1. the calibration: resumes the study in the committed journal (a stopped trial is run again)
.venv/bin/python -m forceest.calibrate run --workers 2 --storage params/calibration.journal \
    > /tmp/recal39_calibrate.log 2>&1
git add params/calibration.journal src/forceest/calibration.json params.yaml params/*.yaml
git commit -q -m "recal-39: the recalibration's record (220 trials), the calibrated values in every params file"
# 2. the tests (the stale-record test passes now), then the default run with its lock
make test > /tmp/recal39_test.log 2>&1
make repro > /tmp/recal39_repro.log 2>&1
.venv/bin/python benchmarks/reproduction_summary.py . > /tmp/recal39_summary.txt 2>&1
# 3. how long validation keeps improving on this run's free space (issue 39 item 7: patience measured)
.venv/bin/python benchmarks/patience.py . > /tmp/recal39_patience.md 2>&1
echo "done: read /tmp/recal39_summary.txt and /tmp/recal39_patience.md; commit dvc.lock after a clean git status"
