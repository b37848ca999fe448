# The simulated mission with the real drivers against fake hardware: ipt-actuator --driver grbl on
# ipt-fake-grbl's pty, ipt-sensor --driver hwmon on a sysfs tree written by ipt-sysfs-feeder from the
# plant. Compared with deploy/sim-local.yaml only the actuator and sensor configs differ (plus the
# two fake-hardware processes). IPT_RUN_DIR is a per-run folder for the pty link and the sysfs tree.
version: 1
defaults:
  profiles: ../../deploy/qos/profiles.xml
  stop_timeout_s: 5
  restart: {policy: on-failure, max_restarts: 5, delay_s: 1}
components:
  - name: fake-grbl
    executable: ipt-fake-grbl
    config: ../../deploy/configs/actuator-fake-grbl.yaml
    args: [--link, "${IPT_RUN_DIR}/grbl"]
  - name: actuator
    executable: ipt-actuator
    config: ../../deploy/configs/actuator-grbl.yaml
    args: [--set, "grbl.port=${IPT_RUN_DIR}/grbl"]
  - name: feeder
    executable: ipt-sysfs-feeder
    config: ../../deploy/configs/sensor-sysfs-feeder.yaml
  - name: sensor
    executable: ipt-sensor
    config: ../../deploy/configs/sensor-hwmon.yaml
    args: [--set, "hwmon.root=${IPT_RUN_DIR}/hwmon"]
  - name: estimator
    executable: ipt-estimator
    config: ../../deploy/configs/estimator.yaml
  - name: mission
    executable: ipt-mission
    config: ../../deploy/configs/mission.yaml
