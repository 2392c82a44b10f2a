"""Sliding ([Vina] Fig. 7): the right gripper holds the object, the left hand grasps it at
each design pose ^O x_H and slides along y_H; f_slip is the peak tangential force.

Runs this procedure's episodes of a campaign YAML (default: [Vina]'s fixed design,
``affordance/campaign/paper.yaml``)
through the library (``affordance campaign --procedure sliding``): in parallel, resumable
(rerun the same command after an interruption), failures recorded with their reason.

    python procedures/sliding.py --out data/sliding [--config campaign.yaml]
        [--workers N] [--no-progress] [--dry-run] [--smoke]
"""

import sys

from affordance.cli import app

if __name__ == "__main__":
    args = sys.argv[1:]
    if "--config" not in args:  # [Vina]'s fixed design: one procedure's grid
        args += ["--design", "paper"]
    app(["campaign", "--procedure", "sliding", *args], prog_name="sliding.py")
