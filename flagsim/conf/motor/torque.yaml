# A constant-torque motor, counterclockwise seen from the filament: the hook takes 2000 pN nm
# from it, about E. coli's motor torque below its knee speed; its rate follows the load
# (flagsim.model.motor.drive_acceleration), starting from rest.
rate: null
torque: 2000.0  # pN nm
