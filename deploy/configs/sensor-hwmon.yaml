# ipt-sensor on the transmitter's DC-input current monitor through Linux sysfs (INA226/INA238 via
# the hwmon driver, or an IIO ADC). Swapping from the plant twin is this file (or `--driver hwmon`).
# For the simulated mission on hwmon, ipt-sysfs-feeder (sensor-sysfs-feeder.yaml) plays the device
# in a folder: set hwmon.root to its `root`. Every key: ipt-sensor --print-config.
vehicle_id: "vehicle-1"       # key of TransmitterSample; requests for other vehicles are ignored (default vehicle-1)
responder_id: "sensor-1"      # MeasurementAnswer.responder_id (default sensor-1)
driver: "hwmon"               # sim | hwmon (default sim)
rate_hz: 20.0                 # sampling and TransmitterSample rate; Hz (default 20)
measurement:
  max_window_s: 10.0          # longer MeasurementRequest windows are REJECTED; s (default 10)
  min_samples: 2              # fewer good samples in the window -> UNAVAILABLE (default 2)
hwmon:
  mode: "hwmon"               # hwmon: <root>/hwmonN/<files>; iio: <root>/iio:deviceN/<ch>_raw * <ch>_scale (default hwmon)
  root: "/sys/class/hwmon"    # iio: /sys/bus/iio/devices; the feeder: its root, e.g. /tmp/ipt-hwmon (default /sys/class/hwmon)
  device_name: "ina226"       # content of the device's `name` file: ina226, ina238, ina219 ... (default ina226)
  current_file: "curr1_input" # hwmon: current in mA; iio: channel prefix such as in_current3 (default curr1_input)
  voltage_file: "in1_input"   # hwmon: bus voltage in mV; iio: e.g. in_voltage1 (default in1_input)
  # Advanced:
  current_scale: 1.0          # correction factor when the shunt differs from the driver's value (default 1)
  max_abs_current_a: 50.0     # readings beyond are rejected as implausible; A (default 50)
  max_abs_voltage_v: 100.0    # V (default 100)
log_throttle_s: 5.0           # a repeating read error is logged at most once per this; s (default 5)
