# ipt-mission for the all-simulated local deployment (deploy/sim-local.yaml).
# Every key with its meaning, unit, range and default: ipt-mission --print-config.
# Vehicle this mission controller runs on (@key of its topics)
vehicle_id: "vehicle-1"
# Node a command without node_id is for
node_id: "node-1"
# Energy to deliver when the command gives 0 [J] range [0, 100000] J
target_energy_j: 30
# Default h prior for the estimator (0,0 = the estimator's own) [m] range [0, 0.5] m
# The simulated rig's coil spacing is known (the sensor twin's plant.distal_m): the estimator's
# continuous-h filter takes it as h +- filter.known_distal_uncertainty_m (deploy/configs/estimator.yaml).
# A range (e.g. 0.16 .. 0.30) makes the estimator search h as well (Section 2.2.3).
distal_min_m: 0.2
# Upper end of the default h prior [m] range [0, 0.5] m
distal_max_m: 0.2
# Estimator seed of the first mission; mission k of this process uses seed + k - 1 range [0, 2.14748e+09]
seed: 1
# MissionStatus heartbeat (it is also published on every change) [s] range [0.05, 60] s
status_period_s: 1
faults:
  # Wait for actuator, estimator and sensor to appear after a command [s] range [0.5, 600] s
  startup_wait_s: 10
  # No GantryState this long -> FAILED (actuator heartbeats >= 1 Hz; covers a supervised restart of ipt-actuator) [s] range [0.2, 600] s
  actuator_silent_s: 6
  # No TransmitterSample this long -> FAILED (20 Hz stream; covers a supervised restart of ipt-sensor) [s] range [0.1, 600] s
  sensor_silent_s: 6
  # No AlignmentEstimate this long while aligning -> FAILED (covers a supervised restart of ipt-estimator) [s] range [0.2, 600] s
  estimator_silent_s: 8
  # Re-send AlignmentControl START until the estimator reports the mission [s] range [0.1, 60] s (advanced)
  control_retry_s: 2
aligning:
  # Alignment must converge within this [s] range [1, 86400] s
  timeout_s: 600
charging:
  # Receiver load R_out: P_out = V_Rout^2 / R_out [ohm] range [1, 100000] ohm
  load_ohm: 200
  # Nominal inverter input voltage for the model efficiency [V] range [1, 1000] V
  input_voltage_v: 40
  # A ReceiverSample older than this is not used for power [s] range [0.05, 60] s
  receiver_stale_s: 1
  # A slower node's sample taken while charging stays the power reading for 1.5 report periods, up to this [s] range [0.05, 600] s
  receiver_stale_max_s: 30
  # Gaps between TransmitterSamples longer than this are not integrated [s] range [0.01, 60] s
  max_sample_gap_s: 0.5
  # Target energy must be reached within this [s] range [1, 864000] s
  timeout_s: 600
  # P_out / P_in used when no model is loaded (the paper's 40.8 %) range [0.001, 1]
  assumed_efficiency: 0.408
  # h for the model efficiency when no estimate gives one [m] range [0.05, 0.5] m
  default_distal_m: 0.1975
# Signal model for the charging efficiency without ReceiverSample (model_factory spec: numerical, empirical:default, empirical:<file.yaml>); empty = charging.assumed_efficiency
model: "empirical:default"
collect:
  # A telemetry bridge is deployed: collect the node's stored data after charging
  bridge: false
  # The node must report 0 stored readings within this -> else FAILED with the counts left and arrived [s] range [1, 86400] s
  # (the node's NodeStatus period, upload.report_period_s in node-sim-local.yaml: 1 s, must be well below it)
  timeout_s: 60
  # No new NodeData this long after some arrived: DONE if the node last reported 0 stored, else wait for it (timeout_s) [s] range [0.5, 3600] s
  idle_s: 5
characterize:
  # Sweep from -L to +L through the peak (the paper: 0..30 cm) [m] range [0.01, 0.6] m
  half_length_m: 0.3
  # Distance between sweep points (the paper: 1 mm) [m] range [0.0005, 0.1] m
  step_m: 0.01
  # Sweeps per run, averaged per offset range [1, 100]
  repeats: 3
  # Gantry axis the sweep runs along (one of x | y)
  axis: "x"
  # Averaging window of each sweep reading [s] range [0.01, 30] s
  window_s: 0.3
  # Distal separation of the rig during this run (in sim: the sensor's plant.distal_m) [m] range [0.05, 0.5] m
  distal_m: 0.1975
  # Model file written when the command gives no output_path
  output: "empirical_characterized.yaml"
  # CSV that accumulates sweeps across runs at different h (fit uses all of it); empty = this run only
  data: ""
protocol:
  # Sweep moves: re-send when unacknowledged this long [s] range [0.05, 30] s
  command_ack_timeout_s: 1
  # Sweep moves: tries before FAILED range [1, 20]
  command_tries: 3
  # Sweep moves: acknowledged move until SETTLED [s] range [1, 3600] s
  move_timeout_s: 90
  # Sweep readings: wait beyond the window before re-sending [s] range [0.1, 60] s
  measurement_timeout_s: 2
  # Sweep readings: tries before FAILED range [1, 20]
  measurement_tries: 3
