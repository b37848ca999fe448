# ipt-sysfs-feeder: plays an INA238 hwmon device in a folder, fed from the IPT plant at the pose of
# GantryState, so the simulated mission can run ipt-sensor with driver hwmon (sensor-hwmon.yaml
# with hwmon.root = root below). The hidden receiver keys must match what the mission is scored
# against (deploy/run-sim-mission.sh --receiver). Every key: ipt-sysfs-feeder --print-config.
vehicle_id: "vehicle-1"       # whose GantryState gives the transmitter pose (default vehicle-1)
root: "/tmp/ipt-hwmon"        # folder playing /sys/class/hwmon, created if missing (default /tmp/ipt-hwmon)
device_dir: "hwmon0"          # device folder under root (default hwmon0)
device_name: "ina238"         # written to <root>/<device_dir>/name; sensor-hwmon.yaml reads an ina238 (default ina226)
rate_hz: 50.0                 # curr1_input (mA) and in1_input (mV) rewritten atomically this often; Hz (default 50)
seed: 1                       # seed of the plant's sensor noise (default 1)
plant:
  receiver_x_m: 0.55          # hidden receiver centre x, gantry frame; m (default 0.55)
  receiver_y_m: 0.30          # m (default 0.30)
  distal_m: 0.20              # distal separation h; m (default 0.20)
