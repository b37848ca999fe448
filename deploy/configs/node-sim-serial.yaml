# ipt-node-sim: a simulated buried node behind a serial LoRa modem (pty at transport.serial_link),
# for a bench rig or the local simulation. The hidden receiver matches configs/sensor-sim.yaml.
# radio.duty_cycle is 0.1 (10x the EU868 1 % limit) so an upload takes minutes, not hours.
# Every key with meaning, unit, range and default: ipt-node-sim --print-config.
node:
  # radio id in every frame; the bridge names the node node-<id> range [1, 2.68435e+08]
  radio_id: 1
vehicle:
  # vehicle whose GantryState/TransmitterSample power this node
  id: "vehicle-1"
  # no GantryState for this long = the vehicle is gone: no charging power [s] range [0.5, 60] s
  state_timeout_s: 3
  # only take power while a TransmitterSample says INVERTER_ON (else any fresh GantryState)
  require_inverter_on: false
store:
  # the node's persistent flash (readings, counters)
  path: "node-1.store"   # relative: in the state folder (the site's IPT_STATE_DIR; the unit's WorkingDirectory)
  # readings already stored at first start [d] range [0, 3650] d
  history_days: 90
  # one soil reading per interval (whole minutes) [s] range [60, 86400] s
  interval_s: 21600
battery:
  # state of charge at first start range [0, 1]
  initial_soc: 0.3
  # usable energy of the cell [J] range [1, 1e+07] J
  capacity_j: 3000
  # terminal voltage at 0 % charge [V] range [1, 5] V
  empty_v: 3
  # terminal voltage at 100 % charge [V] range [1, 5] V
  full_v: 4.2
  # radio off below this charge range [0, 0.5]
  brownout_soc: 0.02
  # draw between transmissions [W] range [0, 1] W
  sleep_power_w: 0.0001
  # draw while on air [W] range [0, 5] W
  tx_power_w: 0.4
  # charger input seen by the rectifier (R_out) [ohm] range [0.1, 100000] ohm
  load_resistance_ohm: 50
  # fraction of rectified power stored range [0.01, 1]
  charge_efficiency: 0.8
  # charger starts at this V_Rout [V] range [0, 100] V
  min_charge_voltage_v: 3.5
  # charger input limit [W] range [0, 100] W
  max_charge_power_w: 5
radio:
  # LoRa SF (airtime and so the duty-cycle off-time) range [7, 12]
  spreading_factor: 7
  # LoRa bandwidth [Hz] range [7800, 500000] Hz
  bandwidth_hz: 125000
  # coding rate 4/x range [5, 8]
  coding_rate_denominator: 5
  # bytes added by the MAC (LoRaWAN: 13) [B] range [0, 64] B (advanced)
  phy_overhead_bytes: 13
  # max fraction of time on air (EU868: 0.01; tests speed it up) range [0.0001, 1]
  duty_cycle: 0.1
  # mean RSSI at the gateway [dBm] range [-150, 0] dBm
  rssi_dbm: -115
  # mean SNR at the gateway [dB] range [-30, 30] dB
  snr_db: -5
  # RSSI/SNR drop in the BAD channel state [dB] range [0, 40] dB (advanced)
  bad_state_fade_db: 10
  # a delivered uplink arrives twice (multi-gateway, retries) range [0, 1]
  duplicate_probability: 0
  # failure knob: a delivered uplink has a byte flipped (the bridge must reject it by CRC) range [0, 1]
  corrupt_probability: 0
  uplink:
    # uplink Gilbert-Elliott: GOOD->BAD per frame range [0, 1]
    p_good_to_bad: 0.05
    # uplink Gilbert-Elliott: BAD->GOOD per frame (1/mean burst) range [0, 1]
    p_bad_to_good: 0.3
    # uplink frame loss in GOOD range [0, 1]
    loss_good: 0.02
    # uplink frame loss in BAD range [0, 1]
    loss_bad: 0.6
  downlink:
    # downlink Gilbert-Elliott: GOOD->BAD per frame range [0, 1]
    p_good_to_bad: 0.05
    # downlink Gilbert-Elliott: BAD->GOOD per frame (1/mean burst) range [0, 1]
    p_bad_to_good: 0.3
    # downlink frame loss in GOOD range [0, 1]
    loss_good: 0.02
    # downlink frame loss in BAD range [0, 1]
    loss_bad: 0.6
upload:
  # status report (V_Rout, battery) period [s] range [0.1, 3600] s
  report_period_s: 10
  # data chunks in flight before waiting for acks range [1, 64]
  window_chunks: 4
  # resend a chunk not acked within this [s] range [0.1, 86400] s
  ack_timeout_s: 30
  # upload only while V_Rout >= this (a vehicle is visiting); 0 = always [V] range [0, 100] V
  min_rectified_voltage_v: 0
transport:
  # radio backend the bridge listens on (one of serial | mqtt)
  backend: "serial"
  # serial: symlink to the modem pty's slave
  serial_link: "/tmp/ipt-lora-modem"
  # mqtt: broker host (ChirpStack's broker; with TLS the name its certificate carries)
  mqtt_host: "127.0.0.1"
  # mqtt: broker port (1883 plain, usually 8883 with TLS) range [1, 65535]
  mqtt_port: 1883
  # mqtt: QoS of uplinks (ChirpStack default 0) range [0, 2]
  mqtt_qos: 0
  # mqtt: ChirpStack application id, the UUID in the topics (unused with the serial backend; node-sim-mqtt.yaml)
  application_id: ""
sim:
  # seed of the node's generator (store, channel, noise) range [0, 2.14748e+09]
  seed: 1
  # main loop period [s] range [0.001, 1] s (advanced)
  tick_s: 0.02
link:
  # Transmission frequency f (Table 1: 13.56 MHz, omega = 85.2 Mrad/s) [Hz] range [1000, 1e+09] Hz
  frequency_hz: 1.356e+07
  # DC input voltage V_in of the Class EF inverter (Table 1) [V] range [1, 1000] V
  input_voltage_v: 40
  # Receiver load R_out on the rectifier output (Table 1: 200 ohm rheostat) [ohm] range [1, 1e+06] ohm
  load_ohm: 200
  tx:
    # Transmitter loop radius (40 cm diameter copper-pipe coil) [m] range [0.01, 2] m
    radius_m: 0.2
    # Transmitter turns; one turn reproduces the paper's 10 W at 20 cm [turns] range [1, 100] turns
    turns: 1
    # Primary coil rms current i_p, held constant by the load-independent Class EF inverter [A] range [0, 100] A
    current_rms_a: 6.25
    # Primary self-inductance L_p (Table 1 prints 1181 nF; it means nH) [H] range [1e-09, 0.001] H
    inductance_h: 1.181e-06
    # Primary coil quality factor Q_p (Table 1) range [1, 100000]
    quality_factor: 767
  rx:
    # Receiver square PCB coil side (20 cm) [m] range [0.01, 2] m
    side_m: 0.2
    # Receiver turns N (Table 1) [turns] range [1, 100] turns
    turns: 2
    # Secondary self-inductance L_s (Table 1 prints 2470 nF; it means nH) [H] range [1e-09, 0.001] H
    inductance_h: 2.47e-06
    # Secondary coil quality factor Q_s (Table 1) range [1, 100000]
    quality_factor: 767
  # Gauss-Legendre nodes per receiver side for the flux integral (order^2 field samples) [nodes] range [2, 64] nodes (advanced)
  quadrature_order: 12
plant:
  rectifier:
    # DC output per volt of induced rms EMF before the diode drop (eq. 6 assumes 1; the loaded Class D multiplier delivers a little less) range [0.1, 4]
    gain: 0.9
    # Total forward drop of the rectifier diodes in the conduction path; EMFs below it give 0 V [V] range [0, 20] V
    diode_drop_v: 2.5
  inverter:
    # Input power drawn with no receiver present (gate drive, controller) [W] range [0, 50] W
    idle_power_w: 1.2
  calibration:
    # End-to-end efficiency P_out/(V_in I_in) the plant must show at perfect alignment and plant.calibration.distal_m (paper: 40.8 % at 19.75 cm); sets the inverter efficiency range [0.01, 1]
    efficiency: 0.408
    # Distal separation of the efficiency calibration point [m] range [0.05, 1] m
    distal_m: 0.1975
  metal:
    # Radius of the effective eddy-current image loop standing in for nearby metal [m] range [0.005, 1] m
    radius_m: 0.08
    # Height of the image loop above the transmitter plane (0: in the coil plane, like the inverter PCB and heat sinks inside the transmitter coil) [m] range [-0.5, 0.12] m
    axial_m: 0
    # Opposing image-loop current as a fraction of the transmitter ampere-turns at plant.metal.reference_distal_m (scaled by s(h) elsewhere); 0 removes the field distortion range [0, 1]
    current_ratio: 0.9
    # Eddy loss in the metal as a fraction of the rectifier input power at plant.metal.reference_distal_m (scaled by s(h)^2 elsewhere: loss ~ current^2); raises I_in at small distal separation range [0, 20]
    eddy_loss_fraction: 1.6
    # Distal separation at which plant.metal.current_ratio and plant.metal.eddy_loss_fraction are stated [m] range [0.05, 1] m
    reference_distal_m: 0.16
    # s(h) = exp(-(h - reference_distal_m) / decay_length_m): how fast both metal effects fade as the receiver moves away from the transmitter-side metal [m] range [0.001, 10] m
    decay_length_m: 0.025
  noise:
    # Standard deviation of the Gaussian noise on one I_in sample [A] range [0, 1] A
    current_sd_a: 0.003
    # Standard deviation of the Gaussian noise on one V_Rout sample [V] range [0, 50] V
    voltage_sd_v: 0.3
  # where V_Rout comes from: physics (the IPT plant), spot (Gaussian), fixed (constant) (one of physics | spot | fixed)
  model: "physics"
  # hidden receiver centre x, gantry frame [m] range [-1, 2] m
  receiver_x_m: 0.55
  # hidden receiver centre y, gantry frame [m] range [-1, 2] m
  receiver_y_m: 0.3
  # distal separation h below the transmitter plane [m] range [0.05, 1] m
  distal_m: 0.2
  # spot model: V_Rout when aligned [V] range [0, 100] V (advanced)
  spot_peak_v: 20
  # spot model: lateral width [m] range [0.005, 1] m (advanced)
  spot_sigma_m: 0.08
  # fixed model: V_Rout while the transmitter is near [V] range [0, 100] V (advanced)
  fixed_v: 0
