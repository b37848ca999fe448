# Everything simulated on one machine: the main job of deploy/sim-mission.sh.
#   mkdir -p /tmp/ipt-sim && build/bin/ipt-launch deploy/sim-local.yaml [--domain N]
# then drive it with: build/bin/ipt-missionctl recharge --truth 0.55,0.30
# Writable files (node store, modem pty link, bridge custody store, archive) go to $IPT_RUN_DIR
# (default /tmp/ipt-sim, which must exist); deploy/run-sim-mission.sh and the system tests
# (tests/system/lib.sh) make a fresh one per run, so parallel runs never share a node or a pty.
# The node sim's hidden pose (plant.receiver_*) must equal the sensor twin's (the bridge's V_Rout
# reports become the mission's charging power): move both, as run-sim-mission.sh --receiver does.
# Each component is its own process talking over DDS; swap one for its real twin by editing its
# config (driver: grbl / hwmon) or by starting it on another host (see deploy/field manifests).
# IPT_SEC_IDENTITY: each component's DDS-Security identity, used only with --qos-set secure
# (deploy/run-sim-mission.sh --secure; docs/security.md); ignored by the other QoS sets.
version: 1
defaults:
  host: local
  profiles: qos/profiles.xml          # QoS roles (stream, command, state, field link)
  stop_timeout_s: 5                   # SIGTERM, then SIGKILL after this, s
  restart: {policy: on-failure, max_restarts: 5, delay_s: 1, max_delay_s: 8, stable_s: 15}   # 1, 2, 4, 8, 8 s; budget and delay back after 15 s up
  watchdog_s: 10                      # each component pings WATCHDOG=1 (sd_notify) at 5 s; silent 10 s = frozen: killed, restarted
components:
  # Gantry twin: kinematic 80 x 80 cm gantry at 3 cm/s, simulated 10x faster than real time.
  - name: actuator
    executable: ipt-actuator
    env: {IPT_SEC_IDENTITY: gantry-1/actuator}
    config: configs/actuator-sim.yaml
  # Transmitter current from the IPT plant at the gantry's pose; the hidden receiver is in its config.
  - name: sensor
    executable: ipt-sensor
    env: {IPT_SEC_IDENTITY: vehicle-1/sensor}
    config: configs/sensor-sim.yaml
  - name: estimator
    executable: ipt-estimator
    env: {IPT_SEC_IDENTITY: vehicle-1/estimator}
    config: configs/estimator.yaml
  - name: mission
    executable: ipt-mission
    env: {IPT_SEC_IDENTITY: vehicle-1/mission}
    config: configs/mission.yaml
    # The bridge below is deployed: collect node data after charging. The journal lets a restarted
    # ipt-mission resume the mission it was running.
    args: [--set, collect.bridge=true, --set, "state.path=${IPT_RUN_DIR:-/tmp/ipt-sim}/mission-state.json"]
  # Fleet side: keeps every node reading once (SQLite) and acknowledges it end to end.
  - name: node-archive
    executable: ipt-node-archive
    env: {IPT_SEC_IDENTITY: fleet/archive}
    config: configs/node-archive.yaml
    args: [--set, "archive.path=${IPT_RUN_DIR:-/tmp/ipt-sim}/node-archive.sqlite"]
  # The buried node: battery, stored soil readings, lossy duty-cycled radio behind a serial modem
  # pty (it creates the pty and the symlink); charged by the IPT plant at the gantry's pose.
  - name: node
    executable: ipt-node-sim
    env: {IPT_SEC_IDENTITY: node-1/node-sim}
    config: configs/node-sim-local.yaml
    args: [--set, "store.path=${IPT_RUN_DIR:-/tmp/ipt-sim}/node-1.store",
           --set, "transport.serial_link=${IPT_RUN_DIR:-/tmp/ipt-sim}/lora-modem"]
  # Gateway: node frames from the modem pty to DDS. Started after the node; it keeps retrying to
  # open the port until the node's pty link exists (and re-opens it if it closes), so the start
  # order is not critical.
  - name: bridge
    executable: ipt-bridge
    env: {IPT_SEC_IDENTITY: gateway-1/bridge}
    config: configs/bridge-serial.yaml
    args: [--set, "store.path=${IPT_RUN_DIR:-/tmp/ipt-sim}/bridge.sqlite",
           --set, "transport.serial_port=${IPT_RUN_DIR:-/tmp/ipt-sim}/lora-modem",
           --set, dds.republish_s=3]
