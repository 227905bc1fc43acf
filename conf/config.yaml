# flagsim's main configuration.  Every key is typed by flagsim/config/schema.py, where
# each has its unit and paper default (Table II).  Override on the command line:
#   flagsim scene=single t_end=0.01 motor.rate=-100
#   flagsim scene=ring scene.n=3 polymorph=cycle polymorph.flagella=[0]
defaults:
  - flagsim_schema
  - scene: single
  - polymorph: none
  - _self_

t_end: 0.01  # s

hydra:
  job_logging:
    handlers:
      console:
        stream: ext://sys.stderr  # logs and errors on stderr; stdout says where results are
