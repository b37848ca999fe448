# ipt-bridge next to ChirpStack v4: uplinks from its MQTT integration (application/<application UUID>/device/
# <devEui>/event/up), downlinks to .../command/down. Set transport.application_id (below) before the first start;
# for a broker with logins and TLS fill mqtt_username/mqtt_password and mqtt_tls_*. Every key: ipt-bridge --print-config.
# Custody: readings stay in store.path until the fleet archive (acker fleet-archive) has them.
bridge:
  # DDS node_id = prefix + radio id
  node_prefix: "node-"
  # responder_id of this bridge's MeasurementAnswers
  responder_id: "bridge-1"
store:
  # custody store of received, unacknowledged readings
  path: "bridge.sqlite"   # relative: in the state folder (the site's IPT_STATE_DIR; the unit's WorkingDirectory)
  # keep acknowledged readings this long to re-ack a node that lost the ack [s] range [60, 3.1536e+07] s
  retention_s: 604800
transport:
  # where node frames come from (one of serial | mqtt)
  backend: "mqtt"
  # serial: the LoRa modem's tty (or the node sim's pty link)
  serial_port: "/dev/ttyUSB0"
  # serial: line speed [Bd] range [9600, 230400] Bd
  baud: 115200
  # mqtt: broker host (ChirpStack's broker; with TLS the name its certificate carries)
  mqtt_host: "127.0.0.1"
  # mqtt: broker port (1883 plain, usually 8883 with TLS) range [1, 65535]
  mqtt_port: 1883
  # mqtt: ChirpStack application id, the UUID in the topics (web UI: Applications -> the application -> its id,
  # also in the page's URL). REQUIRED: left empty here the bridge refuses to start (exit 78). ChirpStack v4
  # publishes application/<this UUID>/device/<devEui>/event/up and parses the id of a .../command/down topic as
  # a UUID, so a name such as "ipt-field" can never work. Example: "5f0c1d2e-8a4b-4c3d-9e6f-7a8b9c0d1e2f"
  application_id: ""
  # mqtt: user name (empty: anonymous); ChirpStack's broker usually has one per integration
  mqtt_username: ""
  # mqtt: password of mqtt_username (or mqtt_password_file)
  mqtt_password: ""
  # mqtt: file whose first line is the password (instead of mqtt_password; e.g. a systemd credential)
  mqtt_password_file: ""
  # mqtt: CA certificate (PEM) the broker's certificate must chain to; set = TLS on, the broker host name is verified (a public CA: /etc/ssl/certs/ca-certificates.crt)
  mqtt_tls_ca_file: ""
  # mqtt: client certificate (PEM) if the broker asks for one (with mqtt_tls_key_file)
  mqtt_tls_cert_file: ""
  # mqtt: private key (PEM, unencrypted) of mqtt_tls_cert_file
  mqtt_tls_key_file: ""
  # mqtt: larger incoming messages are rejected unread (a ChirpStack uplink is 1-3 kB) [B] range [1024, 1.67772e+07] B
  mqtt_max_message_bytes: 65536
  # mqtt: ChirpStack's [integration.mqtt] json; only true (JSON payloads) is supported, false (protobuf) refuses to start
  mqtt_json: true
  # mqtt: subscription and downlink QoS range [0, 2]
  mqtt_qos: 1
dds:
  # republish NodeData not acknowledged within this (lost sample, reader away, restart) [s] range [0.2, 3600] s
  republish_s: 5
  # chunks republished per round at most range [1, 10000] (advanced)
  republish_batch: 64
  # only a NodeDataAck from this acker_id releases data (empty: any acker)
  required_acker: "fleet-archive"
measurement:
  # V_Rout measurement: wait this long for node reports before answering UNAVAILABLE [s] range [0.1, 600] s
  max_wait_s: 5
  # V_Rout measurement: reports needed after the request range [1, 100]
  min_samples: 1
