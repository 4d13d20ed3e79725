"""Every number and trend the paper states, as data, each with the place it is stated.

Li et al., *Analytical investigation on dynamic characteristics of cylindrical roller
bearing-pedestal system under different working conditions* (``shared/paper``).  The report
puts ours beside these; nothing in the model reads them.
"""

from __future__ import annotations

#: Sect 3: peak-to-peak acceleration of the pedestal at 3000 r/min, 20 N [m s-2].
VALIDATION_PTP = {
    "simulated": {"x": 103.58, "y": 79.95},
    "measured": {"x": 123.21, "y": 72.42},
}

#: Sect 4.1 and conclusion 1: the largest deterioration over 0.2-5 g against 1 g [%].
GRAVITY_DETERIORATION = {"ptp": 24.1, "rms": 12.5, "rm": 12.0, "kurtosis": 6.0}
GRAVITY_VALUES = (0.2, 0.6, 1.0, 3.0, 5.0)

#: Table 2: outer raceway x acceleration against m_out [kg] -> (PTP, RMS) [m s-2].
TABLE2 = {5.0: (133.6, 19.8), 10.0: (66.4, 9.9), 15.0: (44.2, 6.6)}
TABLE2_DECREASE = {"ptp": 66.9, "rms": 66.7}  # Sect 4.3, from 5 to 15 kg [%]

#: Table 3: inner raceway x acceleration against m_in [kg] -> (PTP, RMS) [m s-2].
TABLE3 = {5.0: (126.6, 17.6), 10.0: (67.8, 9.2), 15.0: (45.5, 6.5)}
TABLE3_DECREASE = {"ptp": 64.1, "rms": 63.1}

#: Table 1 as printed, in the paper's units: symbol -> (value, unit).
TABLE1 = {
    "r_r": (3.39, "mm"), "r_m": (19.10, "mm"), "g0": (9.8, "m/s2"), "rho": (7810, "kg/m3"),
    "l": (6.48, "mm"), "mu_c": (0.002, ""), "k_c": (1e8, "N/m"), "m_in": (7.25, "kg"),
    "m_out": (6.97, "kg"), "r_i": (15.71, "mm"), "r_o": (22.49, "mm"), "k_i": (6.02e9, "N/m^1.1"),
    "k_o": (6.02e9, "N/m^1.1"), "I_c": (0.85e-6, "kg m2"), "k": (1.5e7, "N/m"), "c": (1.8e3, "N s/m"),
}

#: Sect 4.2 and conclusions 2-3: the trends, as (metric, grid dimension, sign, where stated).
#: sign +1: increases with the dimension, -1: decreases, 0: "changes little".
TRENDS = [
    ("roller_slip_rate", "speed", +1, "Sect 4.2, Fig 7: roller slip is positively correlated with n"),
    ("roller_slip_rate", "load", 0, "Sect 4.2, Fig 7: roller slip is hardly affected by F_a"),
    ("cage_slip_rate", "speed", +1, "Sect 4.2, Fig 8: cage slip is positively correlated with n"),
    ("cage_slip_rate", "load", -1, "Sect 4.2, Fig 8: cage slip reduces slightly as F_a rises"),
    ("ptp", "speed", +1, "Sect 4.2, Fig 9: the acceleration response grows with n"),
    ("ptp", "load", +1, "Sect 4.2, Fig 9: the acceleration response grows with F_a"),
    ("roller_displacement", "load", +1, "Sect 4.2, Fig 10: roller displacement grows with F_a"),
    ("roller_displacement", "speed", -1, "Sect 4.2, Fig 10: roller displacement falls with n"),
]

#: Conclusions 2-3: which dimension matters more, as (metric, stronger, weaker, where stated).
DOMINANCE = [
    ("roller_slip_rate", "speed", "load", "Conclusion 2: roller slip is more sensitive to speed than load"),
    ("cage_slip_rate", "speed", "load", "Conclusion 2: cage slip is more sensitive to speed than load"),
    ("roller_displacement", "load", "speed", "Conclusion 3: displacement is more affected by load"),
]
