"""Test pushes ([Vina] Sec. V-B): at held-out grasp poses, an external push ramps at a
random point and direction until the object slips; the event is (f_t*, tau_n*) in H.

Runs this procedure's episodes of a campaign YAML (default: [Vina]'s fixed design,
``affordance/campaign/paper.yaml``)
through the library (``affordance campaign --procedure test_push``): in parallel, resumable
(rerun the same command after an interruption), failures recorded with their reason.

    python procedures/test_pushes.py --out data/test_pushes [--config campaign.yaml]
        [--workers N] [--no-progress] [--dry-run] [--smoke]
"""

import sys

from affordance.cli import app

if __name__ == "__main__":
    args = sys.argv[1:]
    if "--config" not in args:  # [Vina]'s fixed design: one procedure's grid
        args += ["--design", "paper"]
    app(["campaign", "--procedure", "test_push", *args], prog_name="test_pushes.py")
