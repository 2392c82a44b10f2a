"""The main job: campaign -> slip GPs -> affordance model -> report (seed 001 Secs. IV-V)."""
