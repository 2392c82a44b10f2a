"""Pushing ([Vina] Fig. 8): the left hand holds the object, the right gripper pushes it on
a corner so that it turns about x_H in the left fingertips; tau_slip is the peak torque.

Runs this procedure's episodes of a campaign YAML (default: [Vina]'s fixed design,
``affordance/campaign/paper.yaml``)
through the library (``affordance campaign --procedure pushing``): in parallel, resumable
(rerun the same command after an interruption), failures recorded with their reason.

    python procedures/pushing.py --out data/pushing [--config campaign.yaml]
        [--workers N] [--no-progress] [--dry-run] [--smoke]
"""

import sys

from affordance.cli import app

if __name__ == "__main__":
    args = sys.argv[1:]
    if "--config" not in args:  # [Vina]'s fixed design: one procedure's grid
        args += ["--design", "paper"]
    app(["campaign", "--procedure", "pushing", *args], prog_name="pushing.py")
