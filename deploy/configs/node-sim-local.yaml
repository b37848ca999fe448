# ipt-node-sim for the all-simulated local deployment (deploy/sim-local.yaml): a buried node behind a
# serial LoRa modem pty. Paths (store, pty link) and the hidden pose come from the manifest and
# deploy/run-sim-mission.sh (--set); the pose must be the sensor twin's plant.receiver_*.
# A short history and a fast radio so the whole upload fits in one mission's collect phase
# (configs/node-sim-serial.yaml has the slower bench settings). Every key: ipt-node-sim --print-config.
node: {radio_id: 1}                # DDS node_id node-1 (the bridge's node_prefix + id)
vehicle:
  id: "vehicle-1"
  state_timeout_s: 5               # no GantryState this long: no charging power, s
store:
  path: "/tmp/ipt-sim/node-1.store"   # overridden by the manifest
  history_days: 20                 # 80 readings already stored at first start
  interval_s: 21600
radio:
  duty_cycle: 0.5                  # sped up: the EU868 limit (0.01) would take hours
  uplink: {p_good_to_bad: 0.05, p_bad_to_good: 0.3, loss_good: 0.05, loss_bad: 0.6}
  downlink: {p_good_to_bad: 0.05, p_bad_to_good: 0.3, loss_good: 0.05, loss_bad: 0.6}
upload:
  report_period_s: 1               # status (stored count) each second: the mission ends on stored = 0
  ack_timeout_s: 3
  window_chunks: 6
  min_rectified_voltage_v: 0.5     # upload only while a vehicle is visiting (V_Rout present), V
transport:
  backend: "serial"
  serial_link: "/tmp/ipt-sim/lora-modem"   # overridden by the manifest
plant:
  model: "physics"
  receiver_x_m: 0.55               # hidden receiver: same as configs/sensor-sim.yaml
  receiver_y_m: 0.30
  distal_m: 0.20
sim:
  seed: 1
