"""The paper's published section III numbers, in one place: Table I (single-target movements per quadrant, and
per hand) and Table II (movement kinematics per hand group), in SI units. The synthetic generator draws from
them and the analysis prints them beside ours."""

from __future__ import annotations

#: Table I: single-target movements per quadrant (top/bottom x front/back x left/right); 83 in all.
TABLE_I_COUNTS = {
    "front_left_top": 11, "front_right_top": 15, "back_left_top": 8, "back_right_top": 8,
    "front_left_bottom": 14, "front_right_bottom": 12, "back_left_bottom": 7, "back_right_bottom": 8,
}
#: Table I: movements per pointing hand (the actor is right-handed).
TABLE_I_HANDS = {"right": 51, "left": 32}
#: Table II (mean, sd) per hand group ("both", "right" = dominant, "left" = non-dominant): duration (s), rise
#: time (s), peak speed (m/s), mean speed over the rise (m/s).
TABLE_II = {
    "both": {"duration": (2.40, 1.05), "rise_time": (0.71, 0.31), "peak_speed": (1.706, 0.392), "mean_speed": (0.849, 0.302)},
    "right": {"duration": (2.61, 1.13), "rise_time": (0.70, 0.30), "peak_speed": (1.825, 0.384), "mean_speed": (0.925, 0.317)},
    "left": {"duration": (2.11, 0.86), "rise_time": (0.73, 0.32), "peak_speed": (1.541, 0.340), "mean_speed": (0.745, 0.244)},
}
