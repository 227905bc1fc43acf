# SLURM through submitit:  flagsim -m experiment=fig10 hydra/launcher=slurm \
#   hydra.launcher.partition=compute hydra.launcher.timeout_min=600
defaults:
  - submitit_slurm
partition: null
timeout_min: 240  # minutes per job
cpus_per_task: 2
mem_gb: 4
nodes: 1
tasks_per_node: 1
array_parallelism: 64
