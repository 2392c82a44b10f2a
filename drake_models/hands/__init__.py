"""Model files (hands) of the package affordance_models; see drake_models/README.md."""
