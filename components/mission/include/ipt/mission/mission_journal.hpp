// The mission journal: the running mission's Snapshot on disk, so that a restarted ipt-mission
// resumes it (MissionMachine::resume). One JSON file, replaced atomically (written to FILE.tmp,
// fsynced, renamed over FILE, folder fsynced): a crash or power cut leaves the old or the new
// snapshot, never a torn one. No DDS here.
#pragma once

#include <optional>
#include <string>

#include "ipt/mission/mission_machine.hpp"

namespace ipt::mission {

class MissionJournal {
 public:
  // `path` empty: journaling off (save and load do nothing). `vehicle_id` is written into the
  // file and a file of another vehicle is not resumed.
  MissionJournal(std::string path, std::string vehicle_id);

  // Throws std::runtime_error naming the file and the errno text.
  void save(const Snapshot& s) const;
  // The journaled snapshot; nullopt when there is none, or (logged, file renamed to FILE.bad) when
  // it cannot be parsed or belongs to another vehicle.
  std::optional<Snapshot> load() const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::string vehicle_id_;
};

}  // namespace ipt::mission
