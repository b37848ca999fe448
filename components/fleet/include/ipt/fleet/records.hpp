// Plain records of what the fleet sees, decoupled from DDS.
//
// The DDS adapter (dds_adapter.hpp) converts IDL samples to these, the fleet simulator produces
// them, and the monitor's state, store and HTTP views consume them. Keeping them free of DDS lets
// the simulator, the store and the views be tested without a participant.
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace ipt::fleet {

// Mirrors ipt::msg::MissionPhase (same numeric values); written meanings are in idl/mission.idl.
enum class Phase : int {
  kIdle = 0,
  kAligning = 1,
  kCharging = 2,
  kCollecting = 3,
  kCharacterizing = 4,
  kDone = 5,
  kFailed = 6,
  kAborted = 7,
};

const char* phase_name(Phase p);
// A terminal phase ends a mission: its record no longer changes.
bool phase_terminal(Phase p);
// Parses "DONE"/"done"; returns false on an unknown name.
bool parse_phase(const std::string& name, Phase& out);

// The IDL enums the fleet core needs, mirrored as ints so the core stays free of generated and DDS
// headers; dds_adapter.cpp static_asserts every value against the generated types, so a change
// in idl/ that is not made here fails the build.
namespace wire {
constexpr int kGantryUnknown = 0, kGantrySettled = 1, kGantryMoving = 2, kGantryHoming = 3, kGantryFault = 4;
constexpr int kCommandNone = 0, kCommandAccepted = 1, kCommandCompleted = 2, kCommandRefused = 3, kCommandFailed = 4,
              kCommandCancelled = 5;
constexpr int kRunIdle = 0, kRunRunning = 1, kRunConverged = 2, kRunFailed = 3, kRunCancelled = 4;
}  // namespace wire

// Mirrors ipt::msg::GantryPhase.
const char* gantry_phase_name(int phase);
// Mirrors ipt::msg::AlignmentRunState.
const char* run_state_name(int state);

struct MissionUpdate {
  std::string vehicle_id;
  std::uint64_t mission_id{0};
  std::uint64_t command_id{0};
  std::string node_id;
  Phase phase{Phase::kIdle};
  std::uint32_t moves{0};
  std::uint32_t readings{0};
  double estimate_x_m{0}, estimate_y_m{0}, estimate_h_m{0};
  double estimate_spread_m{0};  // the mission's final error estimate once terminal
  double gantry_x_m{0}, gantry_y_m{0};
  double energy_delivered_j{0};
  double target_energy_j{0};
  double received_power_w{0};
  double efficiency{0};
  std::uint32_t records_collected{0};
  std::int64_t started_ns{0};
  std::int64_t ended_ns{0};
  double duration_s{0};
  double path_m{0};
  std::string result;
  std::string error_text;
  std::int64_t source_time_ns{0};
  std::int64_t received_ns{0};
};

struct EstimateUpdate {
  std::string vehicle_id;
  std::uint64_t mission_id{0};
  std::uint32_t iteration{0};
  std::uint32_t moves{0};
  std::uint32_t readings{0};
  double best_x_m{0}, best_y_m{0}, best_h_m{0};
  double mean_x_m{0}, mean_y_m{0}, mean_h_m{0};
  // The posterior mode (what the mission reports as its estimate) and the mass near it.
  double mode_x_m{0}, mode_y_m{0}, mode_h_m{0}, mode_mass{0};
  double spread_m{0};
  double spread_h_m{0};
  double effective_sample_size{0};
  bool converged{false};
  double next_x_m{0}, next_y_m{0};
  std::string planner;
  int run_state{0};
  std::string fault_text;
  std::int64_t source_time_ns{0};
  std::int64_t received_ns{0};
};

struct ParticleF {
  float x_m{0}, y_m{0}, h_m{0}, weight{0};
};

struct CloudUpdate {
  std::string vehicle_id;
  std::uint64_t mission_id{0};
  std::uint32_t iteration{0};
  double gantry_x_m{0}, gantry_y_m{0};
  std::vector<ParticleF> particles;
  std::int64_t source_time_ns{0};
  std::int64_t received_ns{0};
};

struct GantryUpdate {
  std::string vehicle_id;
  int phase{0};  // ipt::msg::GantryPhase
  double x_m{0}, y_m{0};
  double speed_m_s{0};
  std::uint64_t command_id{0};
  int command_result{0};
  double workspace_x_m{0.8}, workspace_y_m{0.8};
  std::int32_t fault_code{0};
  std::string fault_text;
  std::string driver;
  std::int64_t source_time_ns{0};
  std::int64_t received_ns{0};
};

struct NodeStatusUpdate {
  std::string node_id;
  double battery_voltage_v{0};
  double state_of_charge{0};
  double rectified_voltage_v{0};
  std::uint32_t stored_records{0};
  std::int64_t last_charge_time_ns{0};
  double link_rssi_dbm{0};
  double link_loss_ratio{0};
  std::int64_t last_heard_ns{0};
  std::int64_t source_time_ns{0};
  std::int64_t received_ns{0};
};

struct SoilRecord {
  std::uint32_t record_id{0};
  std::int64_t taken_time_ns{0};
  double volumetric_water_content{0};
  double soil_temperature_k{0};
  double bulk_conductivity_s_m{0};
};

struct NodeDataUpdate {
  std::string node_id;
  std::uint32_t chunk_id{0};
  std::vector<SoilRecord> records;
  std::int64_t source_time_ns{0};
  std::int64_t received_ns{0};
};

// "The fleet side has stored these records": goes back to the bridge as NodeDataAck.
struct NodeDataAckOut {
  std::string node_id;
  std::uint32_t chunk_id{0};
  std::uint32_t last_record_id{0};
};

using Event = std::variant<MissionUpdate, EstimateUpdate, CloudUpdate, GantryUpdate,
                           NodeStatusUpdate, NodeDataUpdate>;

// Where producers (simulator, DDS adapter) hand records to.
class Sink {
 public:
  virtual ~Sink() = default;
  virtual void publish(const Event& event) = 0;
};

struct PathPoint {
  std::int64_t time_ns{0};
  double x_m{0}, y_m{0};
  bool settled{false};  // a reading was taken here
};

// Identifies a mission: mission_id is unique per vehicle.
struct MissionKey {
  std::string vehicle_id;
  std::uint64_t mission_id{0};
  bool operator<(const MissionKey& o) const {
    return vehicle_id < o.vehicle_id || (vehicle_id == o.vehicle_id && mission_id < o.mission_id);
  }
  bool operator==(const MissionKey& o) const {
    return vehicle_id == o.vehicle_id && mission_id == o.mission_id;
  }
};

}  // namespace ipt::fleet
