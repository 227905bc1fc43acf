# flagsim's main configuration.  Every key is typed by flagsim/config/schema.py, where
# each has its unit and paper default (Table II).  Override on the command line:
#   flagsim scene=single t_end=0.01 motor.rate=-100
defaults:
  - flagsim_schema
  - scene: single
  - _self_

t_end: 0.01  # s
