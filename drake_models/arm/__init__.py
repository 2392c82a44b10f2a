"""Model files (arm) of the package affordance_models; see drake_models/README.md."""
