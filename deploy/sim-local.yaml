# Everything simulated on one machine: the main job of deploy/sim-mission.sh.
#   build/bin/ipt-launch deploy/sim-local.yaml [--domain N]
# then drive it with: build/bin/ipt-missionctl recharge --truth 0.55,0.30
# Each component is its own process talking over DDS; swap one for its real twin by editing its
# config (driver: grbl / hwmon) or by starting it on another host (see deploy/field manifests).
version: 1
defaults:
  host: local
  profiles: qos/profiles.xml          # QoS roles (stream, command, state, field link)
  stop_timeout_s: 5                   # SIGTERM, then SIGKILL after this, s
  restart: {policy: on-failure, max_restarts: 3, delay_s: 1}
components:
  # Gantry twin: kinematic 80 x 80 cm gantry at 3 cm/s, simulated 10x faster than real time.
  - name: actuator
    executable: ipt-actuator
    config: configs/actuator-sim.yaml
  # Transmitter current from the IPT plant at the gantry's pose; the hidden receiver is in its config.
  - name: sensor
    executable: ipt-sensor
    config: configs/sensor-sim.yaml
  - name: estimator
    executable: ipt-estimator
    config: configs/estimator.yaml
  - name: mission
    executable: ipt-mission
    config: configs/mission.yaml
