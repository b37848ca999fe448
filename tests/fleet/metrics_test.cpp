// The monitor's /metrics text follows the Prometheus text exposition format 0.0.4
// (prometheus/docs content/docs/instrumenting/exposition_formats.md): every family has HELP and
// TYPE before its samples; a histogram has cumulative le buckets ending in le="+Inf" equal to
// _count, plus _sum; counters, buckets, _sum and _count never fall. The ingest lag used to be a
// summary over the last 2048 samples, whose _count stopped at 2048 and whose _sum fell.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "ipt/fleet/metrics.hpp"

using ipt::fleet::Histogram;
using ipt::fleet::Metrics;

namespace {

struct Sample {
  std::string family;  // name without labels and without _bucket/_sum/_count for histograms/summaries
  std::string name;    // name without labels
  std::string labels;  // "{...}" or ""
  double value;
};

struct Exposition {
  std::map<std::string, std::string> help, type;
  std::vector<Sample> samples;
  std::vector<std::string> errors;
  // name{labels} -> value
  std::map<std::string, double> by_key() const {
    std::map<std::string, double> m;
    for (const Sample& s : samples) m[s.name + s.labels] = s.value;
    return m;
  }
};

std::string strip_suffix(const std::string& name, const std::map<std::string, std::string>& type) {
  for (const char* suffix : {"_bucket", "_sum", "_count"}) {
    const std::string s = suffix;
    if (name.size() > s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0) {
      const std::string base = name.substr(0, name.size() - s.size());
      auto it = type.find(base);
      if (it != type.end() && (it->second == "histogram" || it->second == "summary")) return base;
    }
  }
  return name;
}

// A strict reader of what render() writes: HELP/TYPE must come before the family's samples.
Exposition parse(const std::string& text) {
  Exposition e;
  std::istringstream in(text);
  std::set<std::string> seen_samples_of;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("# HELP ", 0) == 0 || line.rfind("# TYPE ", 0) == 0) {
      std::istringstream l(line.substr(7));
      std::string name, rest;
      l >> name;
      std::getline(l, rest);
      if (!rest.empty() && rest[0] == ' ') rest.erase(0, 1);
      auto& map = line[2] == 'H' ? e.help : e.type;
      if (map.count(name)) e.errors.push_back("second " + line.substr(0, 6) + " for " + name);
      if (seen_samples_of.count(name)) e.errors.push_back(line.substr(2, 4) + " of " + name + " after its samples");
      map[name] = rest;
      continue;
    }
    if (line.empty() || line[0] == '#') continue;
    const auto brace = line.find('{');
    const auto space = brace == std::string::npos ? line.find(' ') : line.find(' ', line.find('}'));
    Sample s;
    s.name = line.substr(0, std::min(brace, space));
    s.labels = brace == std::string::npos ? "" : line.substr(brace, space - brace);
    s.value = std::stod(line.substr(space + 1));
    s.family = strip_suffix(s.name, e.type);
    if (!e.help.count(s.family)) e.errors.push_back("no HELP before " + s.name);
    if (!e.type.count(s.family)) e.errors.push_back("no TYPE before " + s.name);
    seen_samples_of.insert(s.family);
    e.samples.push_back(s);
  }
  return e;
}

// The lag histogram of one topic: (le, cumulative count) in order, _sum, _count.
struct LagSeries {
  std::vector<std::pair<std::string, double>> buckets;
  double sum = NAN, count = NAN;
};
LagSeries lag_of(const Exposition& e, const std::string& topic) {
  LagSeries r;
  const std::string t = "topic=\"" + topic + "\"";
  for (const Sample& s : e.samples) {
    if (s.family != "ipt_fleet_ingest_lag_seconds" || s.labels.find(t) == std::string::npos) continue;
    if (s.name == "ipt_fleet_ingest_lag_seconds_bucket") {
      const auto p = s.labels.find("le=\"") + 4;
      r.buckets.emplace_back(s.labels.substr(p, s.labels.find('"', p) - p), s.value);
    } else if (s.name == "ipt_fleet_ingest_lag_seconds_sum") {
      r.sum = s.value;
    } else if (s.name == "ipt_fleet_ingest_lag_seconds_count") {
      r.count = s.value;
    }
  }
  return r;
}

}  // namespace

TEST(FleetHistogram, BucketsAreCumulativeAndInclusive) {
  Histogram h({0.01, 0.1, 1});
  for (double v : {0.005, 0.01, 0.02, 0.1, 0.5, 3.0}) h.observe(v);
  EXPECT_EQ(h.cumulative_counts(), (std::vector<std::uint64_t>{2, 4, 5, 6}));  // le 0.01 holds 0.01 itself
  EXPECT_EQ(h.count(), 6u);
  EXPECT_NEAR(h.sum(), 3.635, 1e-12);
}

TEST(FleetHistogram, NanInfinityAndNegativeAreNotCounted) {
  Histogram h({1});
  h.observe(NAN);
  h.observe(INFINITY);
  h.observe(-0.5);
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.sum(), 0.0);
}

TEST(FleetHistogram, BadBoundsAreRejectedWithTheBound) {
  try {
    Histogram h({0.1, 0.1});
    FAIL() << "equal bounds accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bound 1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Histogram({1, INFINITY}), std::invalid_argument);
}

TEST(FleetMetrics, EveryFamilyHasHelpAndType) {
  Metrics m;
  m.sample_received("GantryState", 0.004);
  m.mission_finished("DONE");
  m.http_request(200);
  m.db_commit(0.002);
  m.set_gauges([] {
    return std::vector<Metrics::Gauge>{{"ipt_fleet_vehicles", "Vehicles known.", 3},
                                       {"process_resident_memory_bytes", "RSS\\with a backslash", 1e6}};
  });
  const std::string text = m.render();
  const Exposition e = parse(text);
  EXPECT_TRUE(e.errors.empty()) << ::testing::PrintToString(e.errors) << "\n" << text;
  EXPECT_EQ(e.type.at("ipt_fleet_ingest_lag_seconds"), "histogram");
  EXPECT_EQ(e.type.at("ipt_fleet_vehicles"), "gauge");
  EXPECT_EQ(e.help.at("ipt_fleet_vehicles"), "Vehicles known.");
  EXPECT_EQ(e.help.at("process_resident_memory_bytes"), "RSS\\\\with a backslash");  // escaped in HELP
  for (const auto& [name, type] : e.type) {
    if (type == "counter") EXPECT_EQ(name.substr(name.size() - 6), "_total") << name;
  }
}

TEST(FleetMetrics, LagIsACumulativeHistogramEndingInInfEqualToCount) {
  Metrics m;
  for (double lag : {0.0005, 0.001, 0.003, 0.04, 0.7, 12.0}) m.sample_received("NodeStatus", lag);
  const Exposition e = parse(m.render());
  const LagSeries s = lag_of(e, "NodeStatus");
  ASSERT_EQ(s.buckets.size(), ipt::fleet::ingest_lag_buckets_s().size() + 1);
  EXPECT_EQ(s.buckets.front().first, "0.001");
  EXPECT_EQ(s.buckets.front().second, 2);  // 0.0005 and 0.001 (le is inclusive)
  EXPECT_EQ(s.buckets.back().first, "+Inf");
  for (std::size_t i = 1; i < s.buckets.size(); ++i) {
    EXPECT_GE(s.buckets[i].second, s.buckets[i - 1].second) << "le=" << s.buckets[i].first;
    EXPECT_LT(std::stod(s.buckets[i - 1].first), s.buckets[i].first == "+Inf" ? INFINITY : std::stod(s.buckets[i].first));
  }
  EXPECT_EQ(s.buckets[s.buckets.size() - 2].second, 5);  // le="10": all but the 12 s one
  EXPECT_EQ(s.buckets.back().second, 6);
  EXPECT_EQ(s.count, 6);
  EXPECT_NEAR(s.sum, 12.7445, 1e-9);
  // The bounds print as written (shortest round-trip), not as 0.10000000000000001.
  EXPECT_EQ(s.buckets[6].first, "0.1");
}

TEST(FleetMetrics, LagCountersOnlyGrowPastTheOldWindow) {
  // 2048 was the old window: its _count stopped there and its _sum fell as large lags left it.
  Metrics m;
  std::map<std::string, double> before;
  for (int round = 0; round < 6; ++round) {
    const double lag = round < 2 ? 0.9 : 0.001;  // large lags first, then small ones
    for (int i = 0; i < 1000; ++i) m.sample_received("AlignmentEstimate", lag);
    const Exposition e = parse(m.render());
    ASSERT_TRUE(e.errors.empty());
    const LagSeries s = lag_of(e, "AlignmentEstimate");
    EXPECT_EQ(s.count, 1000.0 * (round + 1));
    const std::map<std::string, double> now = e.by_key();
    for (const auto& [key, v] : before) {
      if (key.rfind("ipt_fleet_ingest_lag_seconds", 0) == 0 || key.rfind("ipt_fleet_samples_received_total", 0) == 0) {
        ASSERT_TRUE(now.count(key)) << key << " disappeared";
        EXPECT_GE(now.at(key), v) << key << " fell in round " << round;
      }
    }
    before = now;
  }
  EXPECT_NEAR(m.lag_histogram("AlignmentEstimate").sum(), 2000 * 0.9 + 4000 * 0.001, 1e-6);
}

TEST(FleetMetrics, NegativeLagCountsAsZero) {
  Metrics m;
  m.sample_received("MissionStatus", 0.5);
  m.sample_received("MissionStatus", -0.2);  // source clock ahead of the monitor's
  const Histogram h = m.lag_histogram("MissionStatus");
  EXPECT_EQ(h.count(), 2u);
  EXPECT_DOUBLE_EQ(h.sum(), 0.5);
  EXPECT_EQ(h.cumulative_counts().front(), 1u);  // the 0 in the first bucket
  EXPECT_EQ(m.lag_histogram("NeverSeen").count(), 0u);
}

TEST(FleetMetrics, LabelValuesAreEscaped) {
  Metrics m;
  m.sample_received("we\"ird\\topic", 0.01);
  const std::string text = m.render();
  EXPECT_NE(text.find("topic=\"we\\\"ird\\\\topic\""), std::string::npos) << text;
}
