# ipt-estimator for the all-simulated local deployment (deploy/sim-local.yaml).
# Every key with its meaning, unit, range and default: ipt-estimator --print-config.
# Vehicle this estimator serves (@key of every topic it reads and writes)
vehicle_id: "vehicle-1"
# Signal model z = f(r, h) the filter weighs particles with: numerical (eqs. 1-8), empirical:default (components/physics/data/empirical_default.yaml) or empirical:<file.yaml>
model: "empirical:default"
# Signal(s) measured at each settled pose: current = transmitter I_in from ipt-sensor; voltage = receiver V_Rout via the bridge; combined = both (one of current | voltage | combined)
signal: "current"
workspace:
  # Gantry travel in x (particles are drawn over it) [m] range [0.05, 5] m
  size_x_m: 0.8
  # Gantry travel in y [m] range [0.05, 5] m
  size_y_m: 0.8
filter:
  # Prior layout of the particles (one of uniform | low_discrepancy)
  init: "low_discrepancy"
  # Particles (the paper: 1875 over 0.8 x 0.8 m) range [10, 200000]
  particles: 1875
  # h of the particles: fixed uses filter.distal_m (the mission's h when it gives one); planes splits them over filter.distal_planes planes; continuous draws h and moves it with the particles (a mission's single h becomes h +- filter.known_distal_uncertainty_m) (one of fixed | planes | continuous)
  distal_mode: "continuous"
  # Distal separation assumed when the mission gives none [m] range [0.05, 0.5] m
  distal_m: 0.1975
  # Lower end of the h prior for planes/continuous [m] range [0.05, 0.5] m
  distal_lo_m: 0.16
  # Upper end of the h prior for planes/continuous [m] range [0.05, 0.5] m
  distal_hi_m: 0.3
  # Planes of the planes mode (Section 2.2.3) range [1, 64]
  distal_planes: 8
  # planes/continuous: half-width of the h prior around the h a mission gives (a rig's h is known to a few cm, like ipt-bench's filter.distal_uncertainty_m); 0 = the 2D filter at that h [m] range [0, 0.2] m
  known_distal_uncertainty_m: 0.03
  # Measurement likelihood (one of gaussian | student_t)
  likelihood: "gaussian"
  # never = SIS; once_above_threshold = the paper's SIR; ess = whenever ESS < half the particles (one of never | once_above_threshold | ess)
  resampling: "ess"
  # Resampling scheme (one of multinomial | systematic | stratified | residual)
  scheme: "systematic"
  # Rejuvenation after resampling (one of none | jitter | metropolis)
  move: "metropolis"
  # Prior std of an unknown model gain, marginalised (0 trusts the model) range [0, 1] (advanced)
  gain_prior_sigma: 0.1
planner:
  # Next-pose planner: mls = the paper's rule (one of mls | expected_moves | entropy)
  kind: "entropy"
  # mls: aligned when the best particle is this close [m] range [0.0005, 0.1] m
  mls_stop_m: 0.005
  # Information planners: score per metre of travel (entropy: nats/m; expected_moves: moves/m) [1/m] range [0, 100] 1/m
  path_cost_per_m: 3
  # entropy: nats credited per unit chance that a move ends aligned (0 = pure information) range [0, 100]
  align_bonus: 2
  # Information planners: posterior mass radius of the stopping rule [m] range [0.0005, 0.05] m
  stop_radius_m: 0.009
  # Information planners: mass within stop_radius_m that stops range [0.1, 0.999]
  stop_mass: 0.9
  # Information planners: the stop also needs the posterior mode (the published estimate) this close to the gantry, else a last short move goes to it (0 = off) [m] range [0, 0.05] m
  stop_mode_m: 0.0045
  # entropy: count the mirror ambiguity a straight move leaves (a hypothesis and its image across the path read alike)
  mirror_aware: true
  # entropy: share of a candidate's expected remaining distance to the receiver charged as path (0 = this move only) range [0, 10]
  remaining_path_weight: 0.5
  # entropy: also plan bent moves (one command through a via point) for this many best straight candidates; they pay off with on-move samples (0 = straight moves only) range [0, 64]
  via_candidates: 6
noise:
  # Std of a settled (averaged) I_in reading [A] range [1e-06, 1] A
  current_sigma_a: 0.003
  # Std of a settled V_Rout reading [V] range [0.0001, 50] V
  voltage_sigma_v: 0.3
  # Std of one I_in stream sample [A] range [1e-06, 1] A
  on_move_current_sigma_a: 0.005
on_move:
  # Fuse TransmitterSample stream samples taken while the gantry moves, each stamped with the pose interpolated from GantryState at its source time
  enabled: true
  # Stream rate the planner assumes [Hz] range [0.1, 1000] Hz
  rate_hz: 20
  # GantryState poses further apart than this cannot stamp a sample [s] range [0.01, 5] s (advanced)
  max_gap_s: 0.5
# Moves before the run gives up (FAILED: no convergence) range [1, 1000]
max_moves: 30
gantry:
  # Feed speed the planner assumes for path costs [m/s] range [0.001, 2] m/s
  speed_m_s: 0.03
  # Speed requested in GantryCommand; 0 = the actuator's default [m/s] range [0, 2] m/s
  command_speed_m_s: 0
  # Send GANTRY_HOME first when the gantry reports UNKNOWN
  home_if_unknown: true
protocol:
  # Averaging window asked of the sensor [s] range [0.01, 30] s
  measurement_window_s: 0.5
  # Wait beyond the window before re-sending a request (same id) [s] range [0.1, 60] s
  measurement_timeout_s: 2
  # Tries of one measurement before FAILED (sensor silent) range [1, 20]
  measurement_tries: 3
  # Wait for a GantryState naming the command before re-sending it [s] range [0.05, 30] s
  command_ack_timeout_s: 1
  # Tries of one gantry command before FAILED range [1, 20]
  command_tries: 3
  # Acknowledged move until SETTLED (80 cm diagonal at 3 cm/s is 38 s; a bent move at most ~57 s) [s] range [1, 3600] s
  move_timeout_s: 90
  # No GantryState at all for this long -> FAILED (the actuator heartbeats at >= 1 Hz; covers a supervised restart of ipt-actuator) [s] range [0.2, 600] s
  gantry_silent_s: 6
  # Wait for the first SETTLED state of a run (includes homing) [s] range [0.5, 3600] s
  settle_timeout_s: 30
  # A declared alignment whose final reading (above the far-field floor) is below this share of what the model expects there fails as inconsistent instead of charging off the coil; 0 = no check range [0, 1]
  converge_min_fraction: 0.5
  # AlignmentEstimate re-published at least this often [s] range [0.05, 60] s
  heartbeat_s: 1
cloud:
  # Particles per ParticleCloud sample (0 = none) range [0, 2000]
  points: 300
