# ipt-sensor on the transmitter's DC-input current monitor through Linux sysfs (an INA238 via the
# hwmon driver, or an IIO ADC). Swapping from the plant twin is this file (or `--driver hwmon`).
# docs/components-drivers.md (ipt-sensor): device selection, chip choice, shunt value.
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
  mode: "hwmon"               # hwmon: <root>/hwmonN/<files>; iio: <root>/iio:deviceN/(<ch>_raw + offset) * scale, scale/offset per channel else the shared in_voltage_scale/in_current_scale (default hwmon)
  root: "/sys/class/hwmon"    # iio: /sys/bus/iio/devices; the feeder: its root, e.g. /tmp/ipt-hwmon (default /sys/class/hwmon)
  # The INA238 (bus voltage 0..85 V): the INA226 senses only 0..36 V, below the inverter's 40 V input.
  device_name: "ina238"       # content of the device's `name` file: ina238, ina226, ina219 ... (default ina226)
  # Stable selectors, needed when two devices carry the name (hwmonN numbers change between boots); at most one:
  device_path: ""             # the device's sysfs folder, e.g. /sys/bus/i2c/devices/1-0040 (default "": by name under root)
  i2c_bus: -1                 # with i2c_address: the I2C bus number, the 1 of /dev/i2c-1 (default -1: not used)
  i2c_address: ""             # with i2c_bus: the 7-bit address in hex, e.g. "0x40" (default "": not used)
  current_file: "curr1_input" # hwmon: current in mA; iio: channel prefix such as in_current3 (default curr1_input)
  voltage_file: "in1_input"   # hwmon: bus voltage in mV; iio: e.g. in_voltage1 (default in1_input)
  # Shunt in micro-ohms, written to the kernel's <dev>/shunt_resistor at start (ina2xx driver; needs write access)
  # so curr1_input and power1_input are both right. By hand: echo 2000 | sudo tee .../hwmonN/shunt_resistor.
  # The ina238 driver has no such attribute: give it `shunt-resistor = <2000>;` in the device tree and keep 0 here.
  shunt_resistor_uohm: 0      # uohm; 0 leaves the kernel's value (default 0)
  # Advanced:
  current_scale: 1.0          # factor on the current only where the kernel cannot be told the shunt; power1_input stays wrong (default 1)
  max_abs_current_a: 50.0     # readings beyond are rejected as implausible; A (default 50)
  max_abs_voltage_v: 100.0    # V (default 100)
log_throttle_s: 5.0           # a repeating read error is logged at most once per this; s (default 5)
