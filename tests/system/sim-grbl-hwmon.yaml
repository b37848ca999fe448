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
    # The fake sysfs tree is written by the feeder from the last GantryState it saw, so its values lag
    # the pose by up to a feeder period; at the fake GRBL's accelerated speed that is centimetres, and
    # on-move samples stamped with the interpolated pose would be wrong. With settled readings only and
    # hwmon's 1 mA resolution the tuned entropy/continuous-h defaults do not converge within 30
    # moves, so this rig runs the settled-reading 2D filter (the node's settings before the tuning).
    # Its posterior spread with hwmon's 1 mA steps settles at 1.8-2.5 mm, where 0.9 of the mass
    # within 4 mm is marginal (measured: the planner shuttles between the mode and (0.333, 0.6) and
    # 2 of 4 runs hit the 30-move limit with the mode 0.3-0.9 mm off); 6 mm holds it.
    args: [--set, on_move.enabled=false, --set, filter.init=uniform, --set, filter.distal_mode=fixed,
           --set, filter.known_distal_uncertainty_m=0, --set, filter.gain_prior_sigma=0,
           --set, planner.kind=expected_moves, --set, planner.stop_radius_m=0.006]
  - name: mission
    executable: ipt-mission
    config: ../../deploy/configs/mission.yaml
