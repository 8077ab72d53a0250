"""What the paper's run must write, typed here independently of ffdock's code.

The names and order of ``trajectory.csv``'s 23 columns for the paper's two arms
(labelled R and L, README), and the file names of the paper's figures.
"""

PAPER_CSV_HEADER = (
    "t, phase, x_ref_R, y_ref_R, x_R, y_R, x_ref_L, y_ref_L, x_L, y_L, F_R, F_L, "
    "gamma_R, gamma_L, base_x, base_y, base_phi, obj_x, obj_y, obj_phi, p_x, p_y, L_z"
).split(", ")

#: Figs 8-15 of the paper, then the diagnostics the paper does not show.
PAPER_FIGURES = (
    "fig08_left_tip_path.png",
    "fig09_right_tip_path.png",
    "fig10_left_tip_x.png",
    "fig11_right_tip_x.png",
    "fig12_left_tip_y.png",
    "fig13_right_tip_y.png",
    "fig14_base_rotation.png",
    "fig15_gripper_force.png",
    "gamma.png",
    "momentum_drift.png",
    "object_path.png",
    "friction_ratio.png",
    "energy.png",
    "power.png",
)
