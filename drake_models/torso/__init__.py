"""Model files (torso) of the package affordance_models; see drake_models/README.md."""
