# ipt-bridge on the field gateway with a serial LoRa modem (deploy/field.yaml, ipt-bridge.service).
# Every key with meaning, unit, range and default: ipt-bridge --print-config.
# Custody: readings stay in store.path until the fleet archive (acker fleet-archive) has them.
bridge:
  # DDS node_id = prefix + radio id
  node_prefix: "node-"
store:
  # custody store of received, unacknowledged readings
  path: "/var/lib/ipt/bridge.sqlite"
  # keep acknowledged readings this long to re-ack a node that lost the ack [s] range [60, 3.1536e+07] s
  retention_s: 604800
transport:
  # where node frames come from (one of serial | mqtt)
  backend: "serial"
  # serial: the LoRa modem's tty (or the node sim's pty link)
  serial_port: "/dev/ttyUSB0"
  # serial: line speed [Bd] range [9600, 230400] Bd
  baud: 115200
  # mqtt: ChirpStack's broker
  mqtt_host: "127.0.0.1"
  # mqtt: broker port range [1, 65535]
  mqtt_port: 1883
  # mqtt: subscription and downlink QoS range [0, 2]
  mqtt_qos: 1
  # mqtt: ChirpStack application id
  application_id: "ipt-field"
dds:
  # republish NodeData not acknowledged within this (lost sample, reader away, restart) [s] range [0.2, 3600] s
  republish_s: 5
  # chunks republished per round at most range [1, 10000] (advanced)
  republish_batch: 64
bridge:
  # responder_id of this bridge's MeasurementAnswers
  responder_id: "bridge-1"
measurement:
  # V_Rout measurement: wait this long for node reports before answering UNAVAILABLE [s] range [0.1, 600] s
  max_wait_s: 5
  # V_Rout measurement: reports needed after the request range [1, 100]
  min_samples: 1
dds:
  # only a NodeDataAck from this acker_id releases data (empty: any acker)
  required_acker: "fleet-archive"
