"""The parameters on a robot's panel, by folder (no viser: the links, the atlas and the class read it too)."""

from app.page.language import N_

Value = float | str
"""A parameter's value: a number (SI units) or a choice."""
FOLDERS = {
    N_("Gait (LIPM)"): ("strategy", "h_c", "T_step", "v_d", "x0"),
    N_("Posture and filter"): ("theta_d", "kp_posture", "kd_posture", "a"),
    N_("Hip gains"): ("kp_hip", "kd_hip"),
    N_("Knee gains"): ("kp_knee", "kd_knee"),
    N_("Ankle gains"): ("kp_ankle", "kd_ankle"),
    N_("Leg exchange"): ("handover", "posture_reset", "exchange"),
    N_("Terrain"): ("terrain", "slope_deg", "stair_rise", "stair_run", "rough_amp", "rough_seed"),
}
"""The parameters on the panel, by folder: a dropdown for a choice, else a slider. Ranges,
choices, units and texts come from PARAM_SPECS."""
PARAMS = tuple(name for names in FOLDERS.values() for name in names)
FOLDER_OF = {name: folder for folder, names in FOLDERS.items() for name in names}
"""The panel folder (title) of each parameter on it."""
