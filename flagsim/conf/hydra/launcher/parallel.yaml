# The default for multirun: jobs in parallel on this machine through joblib, one per core.
defaults:
  - joblib
n_jobs: -1
