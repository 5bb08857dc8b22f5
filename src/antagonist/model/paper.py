"""Every number the paper prints, in one place.

The presets, the experiments, the tests and the reproduction report read the paper's
values from here and nowhere else. Names follow the paper's tables; units are SI.
"""

from __future__ import annotations

import math

__all__ = ["TABLE_1", "TABLE_2", "TABLE_3", "TABLE_4", "WORKING_RANGE"]

#: Section 2.1: α_min ≤ α ≤ α_max [rad].
WORKING_RANGE = (-math.pi / 3, math.pi / 4)

#: Table 1, joint parameters. K_max and B_max are "for max co-activation and low velocity".
TABLE_1 = {
    "r": 0.03,  # pulley radius [m]
    "J": 0.06125,  # moment of inertia [kg m^2]
    "m": 1.5,  # lever mass [kg]
    "l": 0.35,  # lever length [m]
    "K_max": 35.0,  # max joint stiffness [Nm/rad]
    "B_max": 4.0,  # max joint viscosity [Nms/rad]
}

#: Table 2, muscle parameters of M1 (extensor) and M2 (flexor).
TABLE_2 = {
    "M1": {
        "l_off": 0.0,
        "w_l0": 0.08,
        "f_max": 800.0,
        "k_p": 2.0,
        "p_l0": 0.14,
        "v_max": 150.0,
        "n_n": 1.8,
        "k_v": 5.0,
    },
    "M2": {
        "l_off": -0.035,
        "w_l0": 0.06,
        "f_max": 1200.0,
        "k_p": 2.0,
        "p_l0": 0.08,
        "v_max": 150.0,
        "n_n": 1.8,
        "k_v": 5.0,
    },
}

#: Table 3, the stability analysis (section 4, Fig. 3).
TABLE_3 = {
    "alpha_0": 0.5,  # initial position [rad]
    "omega_0": 5.0,  # initial velocity [rad/s]
    "alpha_star": -0.4,  # equilibrium position [rad]
    "load_mass": 3.0,  # M_L [kg]
    "load_force": -15.0,  # F_L [N]
    "impulse_torque": 20.0,  # T_L [Nm]
    "impulse_duration": 0.020,  # [s], section 4
    "impulse_time": 2.0,  # [s], section 4
    "duration": 5.0,  # [s], section 4
    "cases": {  # activation level -> (a1, a2)
        "low": (0.0, 0.21),
        "medium": (0.5, 0.6),
        "high": (1.0, 0.98),
    },
}

#: Table 4, controller gains (section 5).
TABLE_4 = {
    "c_p": 0.05,  # spindle proportional gain, both muscles
    "c_d": 0.001,  # spindle derivative gain, both muscles
    "c_p_alpha": 50.0,  # alpha-MN amplification
    "c_ff_alpha": 0.005,  # feed-forward scaling
    "c_p_K": 0.05,  # stiffness PI, proportional
    "c_i_K": 6.0,  # stiffness PI, integral
    "c_S": 0.25,  # adaptation gain
    "T": 0.5,  # adaptation window [s]
}
