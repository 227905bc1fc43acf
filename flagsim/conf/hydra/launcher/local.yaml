# submitit's local executor (processes on this machine, submitit's bookkeeping):
#   flagsim -m experiment=fig10 hydra/launcher=local
defaults:
  - submitit_local
timeout_min: 240
cpus_per_task: 1
