#include "ipt/actuator/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace ipt::actuator {

namespace {
speed_t baud_constant(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    default: throw std::runtime_error("unsupported baud rate " + std::to_string(baud));
  }
}
}  // namespace

SerialPort::~SerialPort() { close(); }

void SerialPort::open(const std::string& path, int baud) {
  close();
  path_ = path;
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot open serial port " + path + ": " + std::strerror(errno));
  termios tio{};
  if (tcgetattr(fd, &tio) != 0) {
    const std::string e = std::strerror(errno);
    ::close(fd);
    throw std::runtime_error("serial port " + path + " is not a tty: " + e);
  }
  cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~CRTSCTS;
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  const speed_t b = baud_constant(baud);
  cfsetispeed(&tio, b);
  cfsetospeed(&tio, b);
  if (tcsetattr(fd, TCSANOW, &tio) != 0) {
    const std::string e = std::strerror(errno);
    ::close(fd);
    throw std::runtime_error("cannot configure serial port " + path + ": " + e);
  }
  fd_ = fd;
  error_.clear();
}

void SerialPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void SerialPort::flush_input() {
  if (fd_ >= 0) tcflush(fd_, TCIFLUSH);
}

bool SerialPort::write(const std::string& data) {
  if (fd_ < 0) {
    error_ = "serial port not open";
    return false;
  }
  std::size_t done = 0;
  int spins = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd_, data.data() + done, data.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR) && ++spins < 100) {
      pollfd p{fd_, POLLOUT, 0};
      ::poll(&p, 1, 10);
      continue;
    }
    error_ = "write to " + path_ + " failed: " + (n < 0 ? std::strerror(errno) : "output stuck");
    return false;
  }
  return true;
}

bool SerialPort::read_available(std::string& out, int timeout_ms) {
  if (fd_ < 0) {
    error_ = "serial port not open";
    return false;
  }
  pollfd p{fd_, POLLIN, 0};
  const int r = ::poll(&p, 1, timeout_ms);
  if (r < 0) {
    if (errno == EINTR) return true;
    error_ = std::string("poll on ") + path_ + " failed: " + std::strerror(errno);
    return false;
  }
  if (r == 0) return true;
  const bool hung_up = (p.revents & (POLLHUP | POLLERR)) != 0;
  char buf[512];
  bool got = false;
  while (true) {
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n > 0) {
      out.append(buf, static_cast<std::size_t>(n));
      got = true;
      continue;
    }
    // Readable but nothing to read is end-of-file: the other end (pty master, USB device) is gone.
    if (n == 0 || hung_up) {
      if (got && !hung_up) return true;
      error_ = "serial port " + path_ + " hung up";
      return false;
    }
    if (errno == EAGAIN || errno == EINTR) return true;
    error_ = "read from " + path_ + " failed: " + std::strerror(errno);
    return false;
  }
}

}  // namespace ipt::actuator
