# ipt-sensor, plant twin, for deploy/sim-local.yaml. Every key: ipt-sensor --print-config.
# The plant.receiver_* keys are the hidden ground truth: only the sensor twin knows them.
vehicle_id: "vehicle-1"
driver: "sim"
rate_hz: 20.0              # TransmitterSample rate, Hz
plant:
  receiver_x_m: 0.55       # hidden receiver centre, gantry frame, m
  receiver_y_m: 0.30
  distal_m: 0.20           # distal separation h, m
sim:
  seed: 1                  # noise generator seed (deploy/run-sim-mission.sh --seed sets it)
