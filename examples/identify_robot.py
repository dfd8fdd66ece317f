"""From a lab robot's logs to its parameter file, checked on a second log.

A stand-in for a day in the lab: a "lab robot" whose parameters differ from the paper's (up
to 20 %, and the encoders zeroed anywhere in the contact pattern) plays the excitation signal
twice; its logs are what a drive and a motion-capture system would record (10,000-count
encoders, 1 mm / 1 mrad pose noise). The paper's robot is the first guess. Run::

    python examples/identify_robot.py OUTDIR            # logs, fitted.toml, the check
    python examples/identify_robot.py --example FILE    # the package's example log
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import omni_analysis as oa

#: The lab robot: what the fit has to find (it never sees these numbers).
LAB_ROBOT = oa.RobotParameters.paper(m=36.0, Iv=1.55, b0=7.0e-5, D_in=0.21, D_out=0.28)
LAB_OFFSETS = (0.41, 1.13, 0.22)  # each encoder's zero in the contact pattern [rad]


def lab_log(seed: int, duration: float = 10.0) -> oa.RobotLog:
    """One experiment: the excitation played on the lab robot, measured.

    Parameters
    ----------
    seed : int
        The excitation's and the noise's seed (each experiment its own).
    duration : float
        Length [s].

    Returns
    -------
    RobotLog
        The log.
    """
    from omni_analysis.studies.experiment import excitation_voltages

    t, u = excitation_voltages(LAB_ROBOT, duration, u_max=12.0, seed=seed)
    return oa.simulated_log(LAB_ROBOT, t, u, encoder_offsets=LAB_OFFSETS, seed=seed)


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    lab_log(1, 20.0).to_csv(out / "run1.csv", comment="lab robot, excitation seed 1")
    lab_log(2, 20.0).to_csv(out / "run2.csv", comment="lab robot, excitation seed 2")
    guess = oa.RobotParameters.paper()
    fit = oa.identify(out / "run1.csv", guess, fit=("m", "Iv", "b0", "D_in", "D_out"))
    fit.to_toml(out / "fitted.toml")
    for name in fit.fit:
        lo, hi = fit.intervals[name]
        print(f"{name:6s} {fit.estimates[name]:.6g}  95 % [{lo:.6g}, {hi:.6g}]")
    print("offsets", np.round(fit.encoder_offsets, 4).tolist(), "rad")
    check = oa.validate(out / "run2.csv", oa.RobotParameters.from_file(out / "fitted.toml"))
    for model in ("detailed", "average"):
        print(f"{model:8s} predicts run2 to {check.rms[model]['x'] * 1e3:.2f} mm RMS in x")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--example":
        lab_log(0).to_csv(
            sys.argv[2],
            comment=(
                "An example log in omni_analysis's format (docs/guide/identification.md):\n"
                "simulated by examples/identify_robot.py --example (a lab robot, not the\n"
                "paper's: m=36 kg, Iv=1.55 kg m^2, b0=7e-5 N m s/rad, D_in=0.21 m,\n"
                "D_out=0.28 m, encoder offsets 0.41, 1.13, 0.22 rad; 10,000-count encoders,\n"
                "1 mm / 1 mrad motion-capture noise; excitation seed 0, 10 s at 100 Hz)"
            ),
        )
    elif len(sys.argv) == 2:
        main(Path(sys.argv[1]))
    else:
        raise SystemExit(__doc__)
