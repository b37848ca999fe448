#include "ipt/radio/serial.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace ipt::radio {
namespace {

speed_t to_speed(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    default: throw std::invalid_argument("unsupported baud rate " + std::to_string(baud));
  }
}

void make_raw(int fd) {
  termios t{};
  if (tcgetattr(fd, &t) != 0) return;  // not a tty (e.g. a FIFO in a test): nothing to set
  cfmakeraw(&t);
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  tcsetattr(fd, TCSANOW, &t);
}

}  // namespace

PtyModem::PtyModem(const std::string& link_path) : link_path_(link_path) {
  int slave = -1;
  char name[256] = {0};
  if (openpty(&master_, &slave, name, nullptr, nullptr) != 0) {
    throw std::runtime_error(std::string("openpty failed: ") + std::strerror(errno));
  }
  make_raw(slave);
  make_raw(master_);
  fcntl(master_, F_SETFL, fcntl(master_, F_GETFL) | O_NONBLOCK);
  slave_keep_ = slave;
  slave_path_ = name;
  if (!link_path_.empty()) {
    ::unlink(link_path_.c_str());
    if (::symlink(slave_path_.c_str(), link_path_.c_str()) != 0) {
      const std::string err = std::strerror(errno);
      ::close(master_);
      ::close(slave_keep_);
      throw std::runtime_error("cannot symlink " + link_path_ + " -> " + slave_path_ + ": " + err);
    }
  }
}

PtyModem::~PtyModem() {
  if (!link_path_.empty()) ::unlink(link_path_.c_str());
  if (slave_keep_ >= 0) ::close(slave_keep_);
  if (master_ >= 0) ::close(master_);
}

int open_serial(const std::string& path, int baud) {
  const speed_t speed = to_speed(baud);
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot open serial port " + path + ": " + std::strerror(errno));
  make_raw(fd);
  termios t{};
  if (tcgetattr(fd, &t) == 0) {
    cfsetispeed(&t, speed);
    cfsetospeed(&t, speed);
    tcsetattr(fd, TCSANOW, &t);
  }
  return fd;
}

bool write_all(int fd, const std::string& data, int timeout_ms) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR) return false;
    pollfd p{fd, POLLOUT, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return false;
  }
  return true;
}

}  // namespace ipt::radio
