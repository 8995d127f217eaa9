"""The sensitivity sweep, step 1: its design (:mod:`~forceest.studies.sensitivity.analysis` runs it) — each factor,
what it scales, the robots it applies to and its base level, the main run's. No simulator or estimator: the report
reads the design from here."""

from __future__ import annotations

from forceest.base.names import PAPER_METHODS
from forceest.base.study_params import SENSITIVITY_BASE as _BASE

#: factor → (what it scales, the robots it applies to, its base level: the main run's)
FACTORS = {
    "si_friction": ("Coulomb friction of the Si joints 1–3, × the identified value", ("si",), _BASE["si_friction"]),
    "sense_noise": ("current-sense noise, × the inferred value", ("classic", "si"), _BASE["sense_noise"]),
    "contact_speed": ("operator stroke rate in contact, × the default (0.25: four times slower strokes)",
                      ("classic", "si"), _BASE["contact_speed"]),
    "ft_calibration_deg": ("error of the sensor-to-base calibration [deg]", ("classic", "si"),
                           _BASE["ft_calibration_deg"]),
}
#: the factors that change the arm (a level other than the base refits the main run); the others change the contact
#: set only (the main run's estimators on a contact set recorded at the level)
ARM_FACTORS = ("si_friction", "sense_noise")
METHODS = (*PAPER_METHODS, "oracle")
