// Fleet simulator (no DDS): N vehicles visiting M buried nodes, producing the same records the
// real components publish (MissionStatus, AlignmentEstimate, ParticleCloud, GantryState from each
// vehicle; NodeStatus, NodeData from each node via the bridge), with a physical story behind them:
//
// - a vehicle drives to the node that most needs charging (travel time drawn per trip), then
//   ALIGNING: a particle filter over (x, y, h) fed with the transmitter input current
//   I_in(r, h) = i_quiescent + i_coupled * exp(-r^2 / (2 s(h)^2)), s(h) = 0.08 m + 0.3 h, plus noise;
//   the gantry moves to the best particle (the paper's MLS planner) at gantry_speed_m_s, settles,
//   takes a reading, until the posterior spread is below converge_spread_m and the gantry is there;
// - CHARGING: received power falls with the residual misalignment; the node's battery rises;
// - COLLECTING: the node uploads its stored soil readings in chunks of 16 and forgets them only
//   when acknowledged (NodeDataAck), re-sending unacknowledged chunks after ack_timeout_s;
// - DONE, or FAILED on an injected fault (silent sensor, refused move, GRBL alarm) or no
//   convergence. The terminal status stays published while the vehicle drives on.
//
// Time is passed in (step(now_ns)), so a test can run it in simulated time: same seed and same
// steps => bit-identical records.
#pragma once

#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "ipt/common/config.hpp"
#include "ipt/fleet/records.hpp"

namespace ipt::fleet {

struct SimParams {
  int vehicles{3};
  int nodes{10};
  std::string vehicle_prefix{"vehicle-"};
  std::string node_prefix{"node-"};
  int missions_per_vehicle{0};   // 0 = keep going
  double workspace_m{0.8};
  double travel_min_s{5.0};
  double travel_max_s{15.0};
  double gantry_speed_m_s{0.1};
  double settle_s{0.5};
  double reading_s{0.5};
  int particles{1500};
  int cloud_particles{500};
  int max_readings{15};
  double converge_spread_m{0.012};
  double distal_min_m{0.15};
  double distal_max_m{0.25};
  double signal_noise_a{0.01};
  double charge_power_w{8.0};
  double target_energy_j{80.0};
  double charge_timeout_s{60.0};  // like the mission's charging.timeout_s: a wrong estimate fails, never charges forever
  double failure_probability{0.05};
  double status_period_s{1.0};
  double gantry_rest_period_s{1.0};
  double gantry_move_period_s{0.2};
  double node_status_period_s{10.0};
  double node_reading_period_s{30.0};
  int node_initial_records{20};
  int node_records_per_visit{64};
  double node_capacity_j{2000.0};
  double node_drain_w{0.02};
  double chunk_period_s{0.3};
  double ack_timeout_s{10.0};
};

ipt::config::Schema sim_schema();
SimParams sim_params(const ipt::config::Config& cfg);

struct MissionTruth {
  std::string vehicle_id;
  std::uint64_t mission_id{0};
  std::string node_id;
  Phase outcome{Phase::kIdle};
  double true_x_m{0}, true_y_m{0};    // hidden receiver position
  double error_m{0};                  // final |estimate - truth|
};

class FleetSim {
 public:
  FleetSim(SimParams params, std::mt19937_64& rng, std::int64_t start_ns);
  void step(std::int64_t now_ns, Sink& sink);
  void on_ack(const NodeDataAckOut& ack);

  const std::vector<MissionTruth>& finished() const { return finished_; }
  // (node_id, record_id) of every record published at least once.
  std::size_t records_sent() const { return records_sent_; }
  std::size_t unacked_chunks() const;
  std::size_t missions_started() const { return missions_started_; }
  // Every vehicle did missions_per_vehicle missions (never true when that is 0).
  bool quota_done() const;
  std::string truth_json() const;

 private:
  struct Particle {
    double x, y, h, w;
  };
  enum class VState { kTravel, kMoving, kMeasuring, kCharging, kCollecting };
  enum class Fault { kNone, kSensorSilent, kMoveRefused, kGantryAlarm };
  struct Vehicle {
    std::string id;
    VState state{VState::kTravel};
    double state_until_s{0};
    MissionUpdate mission;  // current or last
    bool has_mission{false};
    int node{-1};
    double rx{0}, ry{0}, rh{0};  // hidden receiver
    double gx{0}, gy{0};         // gantry pose
    double tx{0}, ty{0};         // move target
    double move_len_m{0};
    std::uint64_t command_id{0};        // gantry commands
    std::uint64_t mission_commands{0};  // MissionCommand ids
    std::vector<Particle> particles;
    std::uint32_t iteration{0};
    Fault fault{Fault::kNone};
    int fault_at_reading{0};
    double next_status_s{0};
    double next_gantry_s{0};
    int gantry_phase{1};
    int missions_done{0};
    std::int64_t last_mission_id{0};
    double est_x{0}, est_y{0}, est_h{0}, spread{0};
    int records_left{0};
    double next_chunk_s{0};
  };
  struct Chunk {
    std::uint32_t chunk_id{0};
    std::vector<SoilRecord> records;
    double sent_s{0};
  };
  struct Node {
    std::string id;
    double soc{0.5};
    double rect_v{0};
    std::uint32_t next_record_id{1};
    std::vector<SoilRecord> stored;  // not yet uploaded
    std::map<std::uint32_t, Chunk> unacked;
    std::uint32_t next_chunk_id{1};
    std::int64_t last_charge_ns{0};
    double next_status_s{0};
    double next_reading_s{0};
    bool busy{false};  // a vehicle is on its way or over it
    double rssi_dbm{-80};
    double loss{0.05};
  };

  double t_s(std::int64_t now_ns) const { return static_cast<double>(now_ns - start_ns_) * 1e-9; }
  void start_mission(Vehicle& v, double t, std::int64_t now_ns);
  void measure(Vehicle& v, double t, std::int64_t now_ns, Sink& sink);
  void finish(Vehicle& v, Phase outcome, const std::string& error, std::int64_t now_ns, Sink& sink);
  void publish_status(Vehicle& v, std::int64_t now_ns, Sink& sink);
  void publish_gantry(Vehicle& v, int phase, std::int64_t now_ns, Sink& sink);
  void publish_node(Node& n, std::int64_t now_ns, Sink& sink);
  void send_chunk(Node& n, std::vector<SoilRecord> records, double t, std::int64_t now_ns, Sink& sink);
  SoilRecord make_record(Node& n, std::int64_t taken_ns);
  double signal(double r, double h) const;
  int pick_node();
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }

  SimParams p_;
  std::mt19937_64& rng_;
  std::int64_t start_ns_;
  double last_t_{0};
  std::vector<Vehicle> vehicles_;
  std::vector<Node> nodes_;
  std::vector<MissionTruth> finished_;
  std::size_t records_sent_{0};
  std::size_t missions_started_{0};
};

}  // namespace ipt::fleet
