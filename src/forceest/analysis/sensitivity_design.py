"""The sensitivity sweep's design (:mod:`forceest.analysis.sensitivity` runs it): each factor, what it scales, the
robots it applies to and its base level. No simulator or estimator: the report reads the design from here."""

from __future__ import annotations

from forceest.names import PAPER_METHODS

#: factor → (what it scales, the robots it applies to, its base level)
FACTORS = {
    "si_friction": ("Coulomb friction of the Si joints 1–3, × the identified value", ("si",), 1.0),
    "sense_noise": ("current-sense noise, × the inferred value", ("classic", "si"), 1.0),
    "contact_speed": ("operator stroke rate in contact, × the default (0.25 ≈ quasi-static)", ("classic", "si"), 1.0),
    "ft_calibration_deg": ("error of the sensor-to-base calibration [deg]", ("classic", "si"), 0.25),
    "freespace_min": ("free-space training data [min], same number of gradient steps (at least one epoch)",
                      ("classic", "si"), None),
    "epochs_x": ("LSTM training budget, × the sweep's epochs", ("classic", "si"), 1.0),
}
METHODS = (*PAPER_METHODS, "oracle")
