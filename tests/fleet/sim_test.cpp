// Fleet simulator in simulated time: same seed => identical records; missions progress through
// the phases to an outcome; every record is published; failures carry a reason.
#include <gtest/gtest.h>

#include <functional>
#include <sstream>

#include "ipt/fleet/sim.hpp"

namespace ipt::fleet {
namespace {

struct Recorder : Sink {
  std::ostringstream trace;
  std::map<std::string, std::vector<Phase>> phases;
  std::size_t records{0};
  std::size_t clouds{0};
  std::vector<NodeDataUpdate> data;
  void publish(const Event& e) override {
    std::visit(
        [&](const auto& r) {
          using T = std::decay_t<decltype(r)>;
          trace << e.index() << ':' << r.source_time_ns << ';';
          if constexpr (std::is_same_v<T, MissionUpdate>) {
            trace << r.mission_id << ',' << r.readings << ',' << r.estimate_x_m << ',' << r.energy_delivered_j << ';';
            auto& v = phases[r.vehicle_id + "/" + std::to_string(r.mission_id)];
            if (v.empty() || v.back() != r.phase) v.push_back(r.phase);
          }
          if constexpr (std::is_same_v<T, CloudUpdate>) {
            ++clouds;
            for (const ParticleF& p : r.particles) trace << p.x_m << ',' << p.weight << ';';
          }
          if constexpr (std::is_same_v<T, NodeDataUpdate>) {
            records += r.records.size();
            data.push_back(r);
          }
        },
        e);
  }
};

SimParams fast() {
  SimParams p;
  p.vehicles = 3;
  p.nodes = 8;
  p.travel_min_s = 1;
  p.travel_max_s = 2;
  p.target_energy_j = 10;
  p.gantry_speed_m_s = 0.2;
  p.failure_probability = 0.3;
  p.particles = 600;
  p.cloud_particles = 200;
  return p;
}

void run(FleetSim& sim, Recorder& r, double seconds, std::function<void(FleetSim&, Recorder&)> each = {}) {
  const std::int64_t start = 1'700'000'000'000'000'000LL;
  for (int i = 0; i <= static_cast<int>(seconds / 0.05); ++i) {
    sim.step(start + static_cast<std::int64_t>(i) * 50'000'000LL, r);
    if (each) each(sim, r);
  }
}

TEST(FleetSim, SameSeedSameRecords) {
  std::mt19937_64 g1(42), g2(42), g3(43);
  const std::int64_t start = 1'700'000'000'000'000'000LL;
  FleetSim a(fast(), g1, start), b(fast(), g2, start), c(fast(), g3, start);
  Recorder ra, rb, rc;
  run(a, ra, 60);
  run(b, rb, 60);
  run(c, rc, 60);
  EXPECT_EQ(ra.trace.str(), rb.trace.str());
  EXPECT_NE(ra.trace.str(), rc.trace.str());
  EXPECT_GT(ra.trace.str().size(), 1000u);
}

TEST(FleetSim, MissionsGoThroughThePhasesToAnOutcome) {
  std::mt19937_64 g(7);
  FleetSim sim(fast(), g, 1'700'000'000'000'000'000LL);
  Recorder r;
  // Acknowledge every chunk at once, like a monitor would.
  std::size_t acked = 0;
  run(sim, r, 120, [&](FleetSim& s, Recorder& rec) {
    for (; acked < rec.data.size(); ++acked) {
      const auto& d = rec.data[acked];
      s.on_ack(NodeDataAckOut{d.node_id, d.chunk_id, d.records.back().record_id});
    }
  });
  ASSERT_GE(sim.finished().size(), 6u);
  int done = 0, failed = 0;
  for (const MissionTruth& m : sim.finished()) {
    const auto& ph = r.phases[m.vehicle_id + "/" + std::to_string(m.mission_id)];
    ASSERT_FALSE(ph.empty());
    EXPECT_EQ(ph.front(), Phase::kAligning);
    EXPECT_EQ(ph.back(), m.outcome);
    if (m.outcome == Phase::kDone) {
      ++done;
      EXPECT_EQ(ph, (std::vector<Phase>{Phase::kAligning, Phase::kCharging, Phase::kCollecting, Phase::kDone}));
      EXPECT_LT(m.error_m, 0.05) << m.vehicle_id << " aligned " << m.error_m << " m off";
    } else {
      ++failed;
    }
  }
  EXPECT_GT(done, 0);
  EXPECT_GT(r.clouds, 0u);
  EXPECT_EQ(r.records, sim.records_sent());
  EXPECT_EQ(sim.unacked_chunks(), 0u);
  std::printf("done %d failed %d records %zu\n", done, failed, r.records);
}

TEST(FleetSim, UnackedChunksAreResent) {
  SimParams p = fast();
  p.ack_timeout_s = 2.0;
  p.failure_probability = 0.0;
  std::mt19937_64 g(3);
  FleetSim sim(p, g, 1'700'000'000'000'000'000LL);
  Recorder r;
  run(sim, r, 60);
  EXPECT_GT(sim.unacked_chunks(), 0u);
  EXPECT_GT(r.records, sim.records_sent());  // re-sent copies of the same records
}

// The parameters of tests/fleet/fleet_harness.py. The simulator runs on the wall clock, so a
// run's random stream depends on its step times: every seed and step must reach the quota, and
// no mission may outlast its phases' budgets (a converged-but-wrong estimate must not charge
// forever at near-zero coupling).
TEST(FleetSim, EveryMissionEndsInBoundedTime) {
  SimParams p;
  p.vehicles = 3;
  p.nodes = 12;
  p.missions_per_vehicle = 6;
  p.travel_min_s = 4;
  p.travel_max_s = 6;
  p.gantry_speed_m_s = 0.25;
  p.settle_s = 0.2;
  p.reading_s = 0.2;
  p.target_energy_j = 15;
  p.charge_power_w = 8;
  p.failure_probability = 0.25;
  p.particles = 800;
  p.cloud_particles = 300;
  p.charge_timeout_s = 10;
  const std::int64_t start = 1'700'000'000'000'000'000LL;
  double worst_s = 0;
  int worst_seed = 0;
  for (int seed = 1; seed <= 200; ++seed) {
    std::mt19937_64 g(static_cast<std::uint64_t>(seed));
    FleetSim sim(p, g, start);
    Recorder r;
    const std::int64_t dt_ns = 40'000'000LL + 5'000'000LL * (seed % 5);  // 40..60 ms steps
    std::int64_t now = start;
    while (!sim.quota_done() && now - start < 300'000'000'000LL) {
      now += dt_ns;
      sim.step(now, r);
    }
    const double t = static_cast<double>(now - start) * 1e-9;
    for (const MissionTruth& m : sim.finished()) {
      // Charged to the target within the timeout: coupling >= 15 J / (8 W * 10 s), i.e. within 18 cm.
      if (m.outcome == Phase::kDone) {
        EXPECT_LT(m.error_m, 0.18) << "seed " << seed << " " << m.vehicle_id << " charged " << m.error_m << " m off";
      }
    }
    EXPECT_TRUE(sim.quota_done()) << "seed " << seed << ": " << sim.finished().size() << " of 18 missions after "
                                  << t << " s";
    if (t > worst_s) {
      worst_s = t;
      worst_seed = seed;
    }
  }
  std::printf("slowest quota: %.1f s (seed %d)\n", worst_s, worst_seed);
}

// The restart test checks that the latest estimate of every vehicle carries the posterior mode:
// 0 < mode_mass <= 1 and the mode inside the workspace, for every estimate the simulator
// publishes, in every phase (first reading, converged cloud, the last estimate of a failed run).
TEST(FleetSim, EveryEstimateCarriesTheMode) {
  struct Modes : Sink {
    std::size_t n{0}, bad{0};
    double max_mass{0};
    std::string first_bad;
    double edge{0};
    void publish(const Event& e) override {
      const auto* r = std::get_if<EstimateUpdate>(&e);
      if (r == nullptr) return;
      ++n;
      max_mass = std::max(max_mass, r->mode_mass);
      const bool ok = r->mode_mass > 0 && r->mode_mass <= 1 && r->mode_x_m >= 0 && r->mode_x_m <= edge &&
                      r->mode_y_m >= 0 && r->mode_y_m <= edge;
      if (!ok && bad++ == 0) {
        char b[160];
        std::snprintf(b, sizeof b, "mass %.17g at (%.4f, %.4f)", r->mode_mass, r->mode_x_m, r->mode_y_m);
        first_bad = b;
      }
    }
  };
  SimParams p = fast();
  p.particles = 800;
  double max_mass = 0;
  for (int seed = 1; seed <= 20; ++seed) {
    std::mt19937_64 g(static_cast<std::uint64_t>(seed));
    FleetSim sim(p, g, 1'700'000'000'000'000'000LL);
    Modes m;
    m.edge = p.workspace_m;
    const std::int64_t start = 1'700'000'000'000'000'000LL;
    for (int i = 0; i <= 1200; ++i) sim.step(start + static_cast<std::int64_t>(i) * 50'000'000LL, m);
    ASSERT_GT(m.n, 50u) << "seed " << seed;
    EXPECT_EQ(m.bad, 0u) << "seed " << seed << ": " << m.bad << " of " << m.n << " estimates, first " << m.first_bad;
    max_mass = std::max(max_mass, m.max_mass);
  }
  std::printf("largest mode mass: %.17g\n", max_mass);
}

}  // namespace
}  // namespace ipt::fleet
