// A raw, non-blocking serial port (tty or pty). Owns the file descriptor; not copyable.
#pragma once

#include <string>

namespace ipt::actuator {

class SerialPort {
 public:
  SerialPort() = default;
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  // Opens `path` raw 8N1 at `baud` (115200, 57600, ...). Throws std::runtime_error naming the path
  // and the errno text.
  void open(const std::string& path, int baud);
  void close();
  bool is_open() const { return fd_ >= 0; }
  // Discards unread input (stale banner or replies from before we connected).
  void flush_input();

  // Writes all of `data`; false (and error() set) when the port failed.
  bool write(const std::string& data);
  // Appends whatever is available now to `out`; waits at most `timeout_ms` for the first byte.
  // False (and error() set) when the port failed or was hung up.
  bool read_available(std::string& out, int timeout_ms);
  const std::string& error() const { return error_; }

 private:
  int fd_{-1};
  std::string path_;
  std::string error_;
};

}  // namespace ipt::actuator
