"""The main job: campaign -> slip GPs -> affordance model -> report ([Vina] Secs. IV-V)."""
