# deploy/field.yaml's four-host layout with every hardware component replaced by its twin: try
# the whole distributed system before any hardware (docs/field-link.md, "Try it with the twins").
# Same hosts, same topics, same QoS set "field", same site file; the differences:
#   gantry    ipt-actuator with the kinematic gantry twin (configs/actuator-sim.yaml), not GRBL
#   vehicle   ipt-sensor with the IPT plant twin (configs/sensor-sim.yaml), not the hwmon INA226
#   gateway   ipt-node-sim, the buried node (battery, store, lossy radio) behind a serial modem pty
#             "lora-modem" in the state folder, and ipt-bridge reading that pty, not /dev/ttyUSB0
# The hidden receiver is at (0.55, 0.30) m, 0.20 m deep in both twins' configs.
# On each host:   ipt-launch deploy/field-sim.yaml --host <vehicle|gantry|gateway|fleet> --site /etc/ipt/site.env
# No `user:`: a developer runs it as themselves (as root it runs as root; field.yaml runs as ipt).
version: 1
defaults:
  profiles: qos/profiles.xml
  env: {IPT_QOS_SET: field}
  stop_timeout_s: 5
  restart: {policy: on-failure, max_restarts: 10, delay_s: 2, max_delay_s: 30, stable_s: 60}
  watchdog_s: 10
components:
  # --- fleet --------------------------------------------------------------------------------
  - name: discovery
    host: fleet
    executable: ${MANIFEST_DIR}/systemd/ipt-discovery-server.sh
    watchdog_s: 0   # fastdds does not speak sd_notify (ipt-discovery.service is Type=exec)
  - name: node-archive
    host: fleet
    executable: ipt-node-archive
    config: configs/node-archive.yaml
  - name: fleet
    host: fleet
    executable: ipt-fleet
    config: configs/fleet.yaml
    args: [run]
  # --- gateway ------------------------------------------------------------------------------
  # The node twin creates the modem pty and the link "lora-modem" in the state folder; the
  # bridge keeps retrying the port until it exists.
  - name: node-sim
    host: gateway
    executable: ipt-node-sim
    config: configs/node-sim-local.yaml
    args: [--set, store.path=node-1.store, --set, transport.serial_link=lora-modem]
  - name: bridge
    host: gateway
    executable: ipt-bridge
    config: configs/bridge-serial.yaml
    args: [--set, transport.serial_port=lora-modem]
  # --- gantry -------------------------------------------------------------------------------
  - name: actuator
    host: gantry
    executable: ipt-actuator
    config: configs/actuator-sim.yaml
  # --- vehicle ------------------------------------------------------------------------------
  - name: sensor
    host: vehicle
    executable: ipt-sensor
    config: configs/sensor-sim.yaml
  - name: estimator
    host: vehicle
    executable: ipt-estimator
    config: configs/estimator.yaml
  - name: mission
    host: vehicle
    executable: ipt-mission
    config: configs/mission.yaml
    args: [--set, collect.bridge=true, --set, state.path=mission-state.json]
