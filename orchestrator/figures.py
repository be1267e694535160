"""Figures that do not come from a run log: the muscles' moment arms (docs/)."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from components.common.shoulder import DEGREE, AbductionProfile, shoulder_geometry  # noqa: E402
from components.muscle_controller.muscles import MUSCLES, abduction_moment_arms  # noqa: E402


def plot_moment_arms(path, glenoid_radius=0.032, humeral_head_radius=0.030):
    """Abduction moment arm of each muscle vs thoracohumeral elevation (PNG)."""
    elevations = np.linspace(0.0, 150.0, 61)
    arms = abduction_moment_arms(shoulder_geometry(glenoid_radius, humeral_head_radius),
                                 AbductionProfile(), elevations * DEGREE)
    figure, axes = plt.subplots(figsize=(8, 5.5))
    for k, muscle in enumerate(MUSCLES):
        axes.plot(elevations, 1e3 * arms[:, k], label=muscle.replace("_", " "),
                  linestyle="-" if k < 6 else "--")
    axes.axhline(0.0, color="k", linewidth=0.6)
    axes.set_xlabel("thoracohumeral elevation in the scapular plane of the thorax [deg]")
    axes.set_ylabel("abduction moment arm [mm]  (> 0: abductor)")
    axes.set_title("Moment arms about the elevation axis (normal of the elevation plane)")
    axes.legend(fontsize=7, ncol=2)
    axes.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
    return path
