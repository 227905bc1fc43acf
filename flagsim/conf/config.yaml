# flagsim's main configuration.  Every key is typed by flagsim/config/schema.py, where
# each has its unit and paper default (Table II).  Override on the command line:
#   flagsim scene=single t_end=0.01 motor.rate=-100
#   flagsim scene=ring scene.n=3 polymorph=cycle polymorph.flagella=[0]
#   flagsim experiment=fig5 resolution=quick
#   flagsim -m experiment=fig10 resolution=quick            # the figure's sweep
defaults:
  - flagsim_schema
  - _self_
  - scene: single
  - flagellum: normal
  - motor: ccw
  - polymorph: none
  - fluid: water
  - output: default
  - resolution: paper
  - solver: implicit  # after the resolution: solver=euler sets its own step
  - experiment: null  # last: an experiment may set anything (a name not in experiment/ is refused)
  - override hydra/launcher: parallel

t_end: 0.01  # s

hydra:
  help:
    app_name: flagsim
  job:
    name: flagsim  # the log is flagsim.log in the job's directory
  job_logging:
    handlers:
      console:
        stream: ext://sys.stderr  # logs and errors on stderr; stdout says where results are
  sweep:
    dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
