// ipt-fake-grbl: a fake GRBL 1.1 controller on a real pty, for tests and the simulated mission.
//   ipt-fake-grbl --link /tmp/grbl0 [--path-file FILE] [--config fake.yaml]
// The slave side of the pty is published as a symlink (--link) and/or written to a file
// (--path-file); point ipt-actuator's grbl.port at it.
// An Arduino-based GRBL resets when its port is opened (the USB-serial chip's DTR line pulses the
// reset pin through a capacitor): with dtr_reset_on_open the fake watches the pty slave with inotify
// and powers the controller up again (boot_delay_s, MPos 0) whenever someone opens it.
#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>
#include <poll.h>
#include <sys/inotify.h>

#include <spdlog/spdlog.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "ipt/actuator/fake_grbl.hpp"
#include "ipt/common/cli.hpp"
#include "ipt/common/shutdown.hpp"
#include "ipt/common/time.hpp"

namespace {

// Owns both ends of the pty (the slave stays open so its raw settings and buffered data survive an
// actuator reconnect).
struct Pty {
  int master{-1};
  int slave{-1};
  std::string path;
  Pty() {
    char name[256] = {0};
    if (openpty(&master, &slave, name, nullptr, nullptr) != 0) {
      throw std::runtime_error(std::string("openpty failed: ") + std::strerror(errno));
    }
    path = name;
    termios tio{};
    tcgetattr(slave, &tio);
    cfmakeraw(&tio);  // no echo of our own replies, no CR/LF translation
    tcsetattr(slave, TCSANOW, &tio);
    fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
  }
  ~Pty() {
    if (master >= 0) close(master);
    if (slave >= 0) close(slave);
  }
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;
};

}  // namespace

int main(int argc, char** argv) {
  const ipt::config::Schema schema = ipt::actuator::fake_grbl_schema();
  ipt::cli::Program prog("ipt-fake-grbl", "Fake GRBL 1.1 controller speaking the serial protocol on a pty", &schema);
  std::string link_path, path_file;
  prog.app().add_option("--link", link_path, "Create this symlink to the pty slave device");
  prog.app().add_option("--path-file", path_file, "Write the pty slave device path to this file");
  return prog.run(argc, argv, [&](const ipt::cli::Context& ctx) {
    ipt::config::Config cfg = ctx.config;
    ipt::shutdown::install_handlers();
    const ipt::actuator::FakeGrblParams params = ipt::actuator::fake_grbl_params(cfg);
    Pty pty;
    // Our own open of the slave happened before the watch: only other openers are seen. The watch
    // exists before the link or path file does, so no opener can come before it.
    int watch_fd = -1;
    if (params.dtr_reset_on_open) {
      watch_fd = inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
      if (watch_fd < 0 || inotify_add_watch(watch_fd, pty.path.c_str(), IN_OPEN) < 0) {
        throw std::runtime_error("dtr_reset_on_open: cannot watch " + pty.path + " with inotify: " + std::strerror(errno));
      }
    }
    namespace fs = std::filesystem;
    if (!link_path.empty()) {
      std::error_code ec;
      fs::remove(link_path, ec);
      fs::create_symlink(pty.path, link_path);
    }
    if (!path_file.empty()) {
      // Atomic: readers never see a half-written path.
      const std::string tmp = path_file + ".tmp";
      std::ofstream(tmp) << pty.path << "\n";
      fs::rename(tmp, path_file);
    }
    spdlog::info("ipt-fake-grbl: listening on {}{}", pty.path, link_path.empty() ? "" : " (link " + link_path + ")");
    ipt::actuator::FakeGrbl grbl(params);
    spdlog::info("GRBL {} settings: $13={} $20={} $21={} $22={} $23={} $130={} $131={}{}, boot {:.2f} s{}", params.version,
                 params.report_inches ? 1 : 0, params.soft_limits ? 1 : 0, params.hard_limits ? 1 : 0,
                 params.homing_enabled ? 1 : 0, params.homing_dir_mask, params.max_travel_x_mm, params.max_travel_y_mm,
                 params.force_set_origin ? ", HOMING_FORCE_SET_ORIGIN" : "", params.boot_delay_s,
                 params.dtr_reset_on_open ? ", DTR reset on open" : "");
    grbl.power_up(ipt::time::monotonic_s());
    std::string last_state;
    char buf[512];
    while (!ipt::shutdown::requested()) {
      pollfd p[2] = {{pty.master, POLLIN, 0}, {watch_fd, POLLIN, 0}};
      ::poll(p, watch_fd >= 0 ? 2 : 1, 5);
      const double now = ipt::time::monotonic_s();
      if (watch_fd >= 0) {
        alignas(inotify_event) char ev[1024];
        bool opened = false;
        while (::read(watch_fd, ev, sizeof ev) > 0) opened = true;
        if (opened) {
          spdlog::info("port opened: DTR reset, booting for {:.2f} s", params.boot_delay_s);
          // Bytes already queued towards the host belong to the old boot; the new one starts clean.
          tcflush(pty.master, TCIOFLUSH);
          grbl.power_up(now);
        }
      }
      std::string in;
      while (true) {
        const ssize_t n = ::read(pty.master, buf, sizeof buf);
        if (n <= 0) break;
        in.append(buf, static_cast<std::size_t>(n));
      }
      if (!in.empty()) {
        spdlog::debug("rx {}", in);
        grbl.receive(in, now);
      }
      grbl.tick(now);
      const std::string out = grbl.take_output();
      if (!out.empty()) {
        spdlog::debug("tx {}", out);
        // Nobody reading and the pty buffer full: drop, like a controller with no host attached.
        if (::write(pty.master, out.data(), out.size()) < 0 && errno != EAGAIN) {
          spdlog::warn("write to pty failed: {}", std::strerror(errno));
        }
      }
      if (grbl.state() != last_state) {
        spdlog::info("state {} at MPos ({:.3f}, {:.3f}) mm, physical ({:.3f}, {:.3f}) mm, jogs {}", grbl.state(),
                     grbl.x_mm(), grbl.y_mm(), grbl.physical_x_mm(), grbl.physical_y_mm(), grbl.jogs());
        last_state = grbl.state();
      }
    }
    if (watch_fd >= 0) close(watch_fd);
    if (!link_path.empty()) {
      std::error_code ec;
      fs::remove(link_path, ec);
    }
    return 0;
  });
}
