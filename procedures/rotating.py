"""Rotating ([Vina] Fig. 9): the right gripper holds the object, the left hand rotates
about x_H; tau_slip is the peak torque.

Runs this procedure's episodes of a campaign YAML (default: [Vina]'s fixed design,
``affordance/campaign/paper.yaml``)
through the library (``affordance campaign --procedure rotating``): in parallel, resumable
(rerun the same command after an interruption), failures recorded with their reason.

    python procedures/rotating.py --out data/rotating [--config campaign.yaml]
        [--workers N] [--no-progress] [--dry-run] [--smoke]
"""

import sys

from affordance.cli import app

if __name__ == "__main__":
    args = sys.argv[1:]
    if "--config" not in args:  # [Vina]'s fixed design: one procedure's grid
        args += ["--design", "paper"]
    app(["campaign", "--procedure", "rotating", *args], prog_name="rotating.py")
