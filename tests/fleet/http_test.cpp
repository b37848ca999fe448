// The monitor's HTTP side: every view has a JSON API; unknown ids are 404, malformed ids and
// parameters 400, writes 405, all with a JSON error body; a burst of garbage never crashes it.
#include <gtest/gtest.h>
#include <httplib.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>

#include "ipt/fleet/http_server.hpp"

namespace ipt::fleet {
namespace {

using nlohmann::json;

class FleetHttp : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (std::filesystem::temp_directory_path() / ("ipt-fleet-http-" + std::to_string(getpid()) + ".sqlite")).string();
    for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(path_ + s);
    store_ = std::make_unique<Store>(path_, StoreLimits{});
    core_ = std::make_unique<MonitorCore>(*store_, metrics_, FleetLimits{});
    std::vector<NodeDataAckOut> acks;
    store_->begin();
    MissionUpdate m;
    m.vehicle_id = "vehicle-1";
    m.mission_id = 1797000000000000001ULL;  // beyond 2^53: must survive as a string
    m.node_id = "node-1";
    m.phase = Phase::kAligning;
    m.source_time_ns = 100;
    core_->apply(m, acks);
    CloudUpdate c;
    c.vehicle_id = "vehicle-1";
    c.mission_id = m.mission_id;
    c.iteration = 0;
    c.particles.assign(20, ParticleF{0.4f, 0.4f, 0.2f, 0.05f});
    c.source_time_ns = 110;
    core_->apply(c, acks);
    NodeStatusUpdate n;
    n.node_id = "node-1";
    n.state_of_charge = 0.2;
    n.source_time_ns = 120;
    core_->apply(n, acks);
    store_->commit();
    HttpOptions o;
    o.port = 0;
    server_ = std::make_unique<HttpServer>(*core_, metrics_, o);
    server_->start();
    client_ = std::make_unique<httplib::Client>("127.0.0.1", server_->port());
    client_->set_read_timeout(5, 0);
  }
  void TearDown() override {
    client_.reset();
    server_->stop();
  }
  // Returns (status, parsed body or null when not JSON).
  std::pair<int, json> get(const std::string& path) {
    auto res = client_->Get(path.c_str());
    if (!res) return {-1, json()};
    return {res->status, json::parse(res->body, nullptr, false)};
  }
  void expect_error(const std::string& path, int status) {
    auto [code, body] = get(path);
    EXPECT_EQ(code, status) << path;
    ASSERT_TRUE(body.is_object()) << path << " did not answer JSON";
    EXPECT_TRUE(body.contains("error")) << path << ": " << body.dump();
  }

  std::string path_;
  Metrics metrics_;
  std::unique_ptr<Store> store_;
  std::unique_ptr<MonitorCore> core_;
  std::unique_ptr<HttpServer> server_;
  std::unique_ptr<httplib::Client> client_;
};

TEST_F(FleetHttp, ViewsAnswerJson) {
  auto [code, v] = get("/api/vehicles");
  ASSERT_EQ(code, 200);
  ASSERT_EQ(v["vehicles"].size(), 1u);
  EXPECT_EQ(v["vehicles"][0]["phase"], "ALIGNING");
  EXPECT_EQ(v["vehicles"][0]["mission"]["mission_id"], "1797000000000000001");
  EXPECT_EQ(get("/api/vehicles/vehicle-1").first, 200);
  auto [nc, nodes] = get("/api/nodes");
  ASSERT_EQ(nc, 200);
  EXPECT_EQ(nodes["nodes"][0]["charge_due"], true);
  EXPECT_EQ(get("/api/nodes/node-1").first, 200);
  EXPECT_EQ(get("/api/missions").first, 200);
  auto [mc, m] = get("/api/missions/vehicle-1/1797000000000000001");
  ASSERT_EQ(mc, 200);
  EXPECT_EQ(m["cloud"]["particles"].size(), 20u);
  EXPECT_EQ(get("/api/missions/vehicle-1/1797000000000000001?iteration=0").first, 200);
  EXPECT_EQ(get("/api/summary").first, 200);
  auto page = client_->Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("app.js"), std::string::npos);
  auto metrics = client_->Get("/metrics");
  ASSERT_TRUE(metrics);
  EXPECT_NE(metrics->body.find("ipt_fleet_missions_total{outcome=\"DONE\"}"), std::string::npos);
  EXPECT_NE(metrics->body.find("ipt_fleet_http_requests_total"), std::string::npos);
}

TEST_F(FleetHttp, UnknownIdsAre404) {
  expect_error("/api/vehicles/nobody", 404);
  expect_error("/api/nodes/nowhere", 404);
  expect_error("/api/missions/vehicle-1/42", 404);
  expect_error("/api/missions/ghost/1797000000000000001", 404);
  expect_error("/api/missions/vehicle-1/1797000000000000001?iteration=7", 404);
  expect_error("/api/no/such/thing", 404);
  expect_error("/nothing.html", 404);
}

TEST_F(FleetHttp, MalformedRequestsAre400) {
  expect_error("/api/missions/vehicle-1/abc", 400);
  expect_error("/api/missions/vehicle-1/-1", 400);
  expect_error("/api/missions/vehicle-1/99999999999999999999999", 400);  // overflows uint64
  expect_error("/api/missions/vehicle-1/1e5", 400);
  expect_error("/api/missions?limit=abc", 400);
  expect_error("/api/missions?limit=0", 400);
  expect_error("/api/missions?limit=100000", 400);
  expect_error("/api/missions?offset=-3", 400);
  expect_error("/api/missions?outcome=sideways", 400);
  expect_error("/api/missions?vehicle=%27%3B%20DROP%20TABLE%20missions", 400);
  expect_error("/api/nodes?due=2", 400);
  expect_error("/api/vehicles/" + std::string(33, 'a'), 400);
  expect_error("/api/vehicles/%3Cscript%3E", 400);
  expect_error("/api/nodes/node-1?limit=x", 400);
  EXPECT_EQ(store_->count("missions"), 1);
}

TEST_F(FleetHttp, WritesAre405) {
  auto res = client_->Post("/api/vehicles", "{}", "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 405);
  EXPECT_TRUE(json::parse(res->body, nullptr, false).contains("error"));
  res = client_->Delete("/api/missions/vehicle-1/1797000000000000001");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 405);
}

TEST_F(FleetHttp, GarbageNeverCrashesTheServer) {
  std::mt19937_64 rng(5);
  const std::string alphabet = "abc/%?&=.-_019<>'\"\\ ~:;#";
  std::uniform_int_distribution<std::size_t> len(0, 60), pick(0, alphabet.size() - 1);
  const char* prefixes[] = {"/api/", "/api/missions/", "/api/vehicles/", "/api/nodes/", "/"};
  int server_errors = 0;
  for (int i = 0; i < 300; ++i) {
    std::string p = prefixes[i % 5];
    const std::size_t n = len(rng);
    for (std::size_t k = 0; k < n; ++k) p += alphabet[pick(rng)];
    auto res = client_->Get(p.c_str());
    if (res && res->status >= 500) ++server_errors;
  }
  EXPECT_EQ(server_errors, 0);
  EXPECT_EQ(get("/healthz").first, 200);
}

}  // namespace
}  // namespace ipt::fleet
