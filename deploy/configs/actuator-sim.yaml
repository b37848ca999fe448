# ipt-actuator, simulated gantry, for deploy/sim-local.yaml. Every key: ipt-actuator --print-config.
vehicle_id: "vehicle-1"
driver: "sim"
workspace:
  x_m: 0.8                 # travel in x, m
  y_m: 0.8                 # travel in y, m
motion:
  speed_m_s: 0.03          # the real gantry's feed speed, m/s (physical units; sim.speed_up scales time)
  settle_dwell_s: 0.3      # dwell after a move before SETTLED, s (physical)
sim:
  start_x_m: 0.4           # where the transmitter starts, m
  start_y_m: 0.4
  # Simulated time runs this many times faster than the wall clock, so the default mission takes
  # well under a minute; ipt-missionctl reports the duration at the real 3 cm/s as well.
  speed_up: 10.0
