// Serial lines of the LoRa modem: the host side (a tty opened raw) and, for the simulator, the
// modem side (a pseudo-terminal whose slave is published under a stable symlink).
#pragma once

#include <string>

namespace ipt::radio {

// Modem side. Opens a pty, puts it in raw mode, symlinks the slave to `link_path` (replacing a
// stale link) and keeps one slave descriptor open so the master never reads EIO while no host
// is attached (the host may close and reopen it, e.g. a restarted bridge).
class PtyModem {
 public:
  explicit PtyModem(const std::string& link_path);
  ~PtyModem();
  PtyModem(const PtyModem&) = delete;
  PtyModem& operator=(const PtyModem&) = delete;
  int fd() const { return master_; }
  const std::string& slave_path() const { return slave_path_; }

 private:
  int master_{-1};
  int slave_keep_{-1};
  std::string slave_path_;
  std::string link_path_;
};

// Host side: opens `path` raw (8N1, no echo, no flow control) at `baud`. Throws on failure with
// the path and errno text.
int open_serial(const std::string& path, int baud);

// Writes all of `data` (retrying short writes, waiting up to `timeout_ms` for room). False on error.
bool write_all(int fd, const std::string& data, int timeout_ms = 1000);

}  // namespace ipt::radio
