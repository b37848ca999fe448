// ipt-security-rtt: command round trip through a real ipt-actuator, for the cost of DDS-Security.
// Sends N GantryCommand STOPs (fresh ids, one at a time) to vehicle VEHICLE and times each until
// the actuator's GantryState carries that command_id. Prints p50/p99/max in ms.
//   ipt-security-rtt PROFILES DOMAIN QOS_SET(""=default) VEHICLE COUNT
// The secure set takes its identity from IPT_SEC_DIR / IPT_SEC_IDENTITY (an identity allowed to
// publish GantryCommand: vehicle-1/estimator or vehicle-1/mission).
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "gantryPubSubTypes.h"
#include "ipt/dds/dds.hpp"

int main(int argc, char** argv) {
  if (argc != 6) {
    std::fprintf(stderr, "usage: ipt-security-rtt PROFILES DOMAIN QOS_SET VEHICLE COUNT\n");
    return 64;
  }
  const std::string profiles = argv[1], qos_set = argv[3], vehicle = argv[4];
  const int domain = std::atoi(argv[2]), count = std::atoi(argv[5]);
  try {
    ipt::dds::Participant p(profiles, domain, "ipt-security-rtt", qos_set);
    std::mutex m;
    std::condition_variable cv;
    unsigned long long answered = 0;
    ipt::dds::Writer<ipt::msg::GantryCommandPubSubType> w(p, ipt::dds::topics::kGantryCommand,
                                                          ipt::dds::roles::kCommandWriter);
    ipt::dds::Reader<ipt::msg::GantryStatePubSubType> r(
        p, ipt::dds::topics::kGantryState, ipt::dds::roles::kStateReader,
        [&](const ipt::msg::GantryState& s, const ipt::dds::SampleContext&) {
          std::lock_guard<std::mutex> lock(m);
          answered = std::max(answered, static_cast<unsigned long long>(s.command_id()));
          cv.notify_all();
        });
    const auto t0 = std::chrono::steady_clock::now();
    while ((w.matched() == 0 || r.matched() == 0) && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (w.matched() == 0 || r.matched() == 0) {
      std::fprintf(stderr, "ipt-security-rtt: no actuator matched within 20 s\n");
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    std::vector<double> ms;
    const unsigned long long base = 1000000 + static_cast<unsigned long long>(std::chrono::system_clock::now().time_since_epoch().count() % 1000000) * 1000;
    for (int i = 1; i <= count; ++i) {
      ipt::msg::GantryCommand c;
      c.vehicle_id(vehicle);
      c.command_id(base + static_cast<unsigned long long>(i));
      c.kind(ipt::msg::GANTRY_STOP);
      c.issuer("rtt");
      const auto start = std::chrono::steady_clock::now();
      w.write(c);
      std::unique_lock<std::mutex> lock(m);
      if (!cv.wait_for(lock, std::chrono::seconds(5), [&] { return answered >= c.command_id(); })) {
        std::fprintf(stderr, "ipt-security-rtt: command %d not answered within 5 s\n", i);
        return 1;
      }
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
      lock.unlock();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::sort(ms.begin(), ms.end());
    auto q = [&](double f) { return ms[std::min(ms.size() - 1, static_cast<std::size_t>(f * ms.size()))]; };
    std::printf("rtt set=%s n=%zu p50_ms=%.2f p99_ms=%.2f max_ms=%.2f\n", qos_set.empty() ? "default" : qos_set.c_str(),
                ms.size(), q(0.50), q(0.99), ms.back());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ipt-security-rtt: %s\n", e.what());
    return 70;
  }
  return 0;
}
