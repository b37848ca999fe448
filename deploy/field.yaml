# The field deployment: four hosts, discovery through a Fast DDS discovery server, no multicast.
#   vehicle   the irrigation mover's computer: transmitter sensing, estimator, mission
#   gantry    the gantry controller next to the GRBL board (may be the vehicle computer itself)
#   gateway   the field-edge box with the LoRa modem (serial) or the ChirpStack gateway + broker
#   fleet     the farm office: discovery server, node data archive, fleet monitor
# On each host:   ipt-launch deploy/field.yaml --host <vehicle|gantry|gateway|fleet> --site /etc/ipt/site.env
# or install the systemd units of deploy/systemd/ (docs/field-link.md has both procedures).
# The site file (deploy/site.env) gives the domain, the discovery server's address, the vehicle
# id and the state and log folders; without it every component refuses to start (78): set
# "field" needs the discovery server's address. deploy/field-sim.yaml is this layout with every
# hardware component replaced by its twin.
version: 1
defaults:
  profiles: qos/profiles.xml
  env: {IPT_QOS_SET: field}   # its "field" set: discovery-server client, UDP only, tuned field roles
  user: ipt                   # started as root: every component runs as ipt, like the units' User=ipt
  stop_timeout_s: 5
  # Never after exit 78/64; 2, 4, 8 ... 30 s between failures in a row; the budget comes back after 60 s up.
  restart: {policy: on-failure, max_restarts: 10, delay_s: 2, max_delay_s: 30, stable_s: 60}
  watchdog_s: 10   # as the units' WatchdogSec=10: a component silent (no WATCHDOG=1) for 10 s is killed and restarted
components:
  # --- fleet (farm office) ------------------------------------------------------------------
  # The discovery server every participant is a client of (address, port, id: the site file).
  - name: discovery
    host: fleet
    executable: ${MANIFEST_DIR}/systemd/ipt-discovery-server.sh
    watchdog_s: 0   # fastdds does not speak sd_notify (ipt-discovery.service is Type=exec)
  # Keeps every node reading once and acknowledges it; only then may the bridge and the node forget it.
  - name: node-archive
    host: fleet
    executable: ipt-node-archive
    config: configs/node-archive.yaml
  # Follows every vehicle, node and mission; web dashboard and JSON API on 127.0.0.1:8780.
  - name: fleet
    host: fleet
    executable: ipt-fleet
    config: configs/fleet.yaml
    args: [run]
  # --- gateway (field edge) -------------------------------------------------------------------
  # Node frames from the LoRa modem on a serial port (configs/bridge-mqtt.yaml for ChirpStack).
  - name: bridge
    host: gateway
    executable: ipt-bridge
    config: configs/bridge-serial.yaml
  # --- gantry controller ----------------------------------------------------------------------
  - name: actuator
    host: gantry
    executable: ipt-actuator
    config: configs/actuator-grbl.yaml
  # --- vehicle --------------------------------------------------------------------------------
  - name: sensor
    host: vehicle
    executable: ipt-sensor
    config: configs/sensor-hwmon.yaml
  - name: estimator
    host: vehicle
    executable: ipt-estimator
    config: configs/estimator.yaml
  - name: mission
    host: vehicle
    executable: ipt-mission
    config: configs/mission.yaml
    # A bridge is deployed: collect node data after charging. The journal (in the state folder)
    # lets a restarted ipt-mission resume the mission it was running.
    args: [--set, collect.bridge=true, --set, state.path=mission-state.json]
