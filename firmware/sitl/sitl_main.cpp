// Firmware SITL: the real Vehicle (the whole core) on a POSIX HAL.
//
//   asv_sitl --pty-link /tmp/asv-companion [--world-port 14600] [--lockstep]
//            [--params params.txt] [--signing-key key.hex] [--strict-timing]
//
// In real time on a shared host, preemption can make control ticks overrun
// their MCU time budget; unless --strict-timing, the loop-stall failsafe
// (FS_STALL_N) is therefore off in real-time SITL. Lockstep time never overruns.
//
// Companion link: a pseudo-terminal; its slave side is symlinked at --pty-link
// (open it like a serial port). It survives the companion closing and
// reopening it, as a UART would.
// World: UDP on 127.0.0.1:--world-port. The world sends datagrams
//   'G' + GNSS bytes,  'S' + echosounder bytes,
//   'T' + u64 time_us [+ u64 bytes]  (lockstep clock; with the count of bytes the world has
//         written into the companion port so far, the firmware waits for all of them
//         before it polls at this time: what the world sent before a step is read at it),
//   'C' + the compass's 7 register bytes (CompassParser's layout; each block is
//         read once: a world that stops sending them is a compass gone silent)
// and receives
//   'P' + u64 time_us + u16 left_us + u16 right_us   (every PWM update)
//   'Q' + bytes                                       (bytes to the echosounder: ping requests)
//   'A' + u64 time_us + u32 sample_seq + u32 command_seq
//                                                     (lockstep: done up to this time; the last
//                                                      sample sent, the sample the last accepted
//                                                      command answered)
// Without --lockstep, time is CLOCK_MONOTONIC.
// SIGUSR1 drops the companion port and re-creates it one second later under the
// same link path, as a USB serial adapter unplugged and plugged back in does.
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <deque>
#include <fstream>
#include <map>
#include <string>

#include "Vehicle.h"

namespace {

volatile sig_atomic_t g_stop = 0;
volatile sig_atomic_t g_replug = 0;
void on_signal(int) { g_stop = 1; }
void on_replug(int) { g_replug = 1; }

uint64_t monotonic_us() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1000000ull + static_cast<uint64_t>(ts.tv_nsec) / 1000ull;
}

class FileStore : public asv::ParamStore {
 public:
  explicit FileStore(std::string path) : path_(std::move(path)) {
    std::ifstream f(path_);
    std::string name;
    float v;
    while (f >> name >> v) kv_[name] = v;
  }
  bool load(const char* name, float* value) override {
    auto it = kv_.find(name);
    if (it == kv_.end()) return false;
    *value = it->second;
    return true;
  }
  bool save(const char* name, float value) override {
    kv_[name] = value;
    if (path_.empty()) return true;
    const std::string tmp = path_ + ".tmp";
    {
      std::ofstream f(tmp);
      for (auto& [k, v] : kv_) f << k << ' ' << v << '\n';
      if (!f) return false;
    }
    return rename(tmp.c_str(), path_.c_str()) == 0;  // atomic: a crash never leaves half a file
  }
  // The signing key beside the parameters (<params>.key: 64 hex digits, a space, the timestamp), as the board keeps /signing.key.
  bool load_key(uint8_t key[32], uint64_t* timestamp) override {
    if (path_.empty()) return false;
    std::ifstream f(path_ + ".key");
    std::string hex;
    unsigned long long ts = 0;
    if (!(f >> hex >> ts) || hex.size() != 64) return false;
    for (size_t i = 0; i < 32; ++i) key[i] = static_cast<uint8_t>(std::stoul(hex.substr(2 * i, 2), nullptr, 16));
    *timestamp = ts;
    return true;
  }
  bool save_key(const uint8_t key[32], uint64_t timestamp) override {
    if (path_.empty()) return false;
    const std::string tmp = path_ + ".key.tmp";
    {
      std::ofstream f(tmp);
      char h[3];
      for (size_t i = 0; i < 32; ++i) {
        snprintf(h, sizeof h, "%02x", key[i]);
        f << h;
      }
      f << ' ' << static_cast<unsigned long long>(timestamp) << '\n';
      if (!f) return false;
    }
    return rename(tmp.c_str(), (path_ + ".key").c_str()) == 0;
  }
  bool erase_key() override { return path_.empty() || remove((path_ + ".key").c_str()) == 0 || errno == ENOENT; }

 private:
  std::string path_;
  std::map<std::string, float> kv_;
};

class PosixHal : public asv::Hal {
 public:
  PosixHal(int pty_master, int world_sock, bool lockstep) : pty_(pty_master), sock_(world_sock), lockstep_(lockstep) {}
  void set_pty(int fd) { pty_ = fd; }
  int pty() const { return pty_; }
  uint64_t now_us() override { return lockstep_ ? sim_time_us_ : monotonic_us(); }
  size_t companion_read(uint8_t* buf, size_t cap) override {
    pull_pty();
    return drain(rx_, buf, cap);
  }
  // Lockstep with a byte count in 'T': before this step's poll, every byte the
  // world has written to the port so far is in (a pty hands bytes over a little
  // later, later still on a loaded machine; a command read one step late would
  // move the thrusters one step late). Gives up after a second (a port that lost
  // bytes, e.g. replugged) and counts from there.
  void wait_for_companion_bytes() {
    if (rx_want_ <= rx_total_) return;
    const uint64_t deadline = monotonic_us() + 1000000;
    while (rx_total_ < rx_want_) {
      pull_pty();
      if (rx_total_ >= rx_want_) break;
      const uint64_t now = monotonic_us();
      if (now >= deadline) {
        fprintf(stderr, "asv_sitl: %llu companion bytes announced by the world never arrived\n", static_cast<unsigned long long>(rx_want_ - rx_total_));
        rx_total_ = rx_want_;
        break;
      }
      pollfd p{pty_, POLLIN, 0};
      poll(&p, 1, static_cast<int>((deadline - now) / 1000 + 1));
    }
  }
  void companion_write(const uint8_t* buf, size_t len) override {
    // A UART drops bytes nobody reads; so does a full pty.
    const ssize_t n = write(pty_, buf, len);
    (void)n;
  }
  size_t gnss_read(uint8_t* buf, size_t cap) override { return drain(gnss_, buf, cap); }
  size_t sbes_read(uint8_t* buf, size_t cap) override { return drain(sbes_, buf, cap); }
  size_t compass_read(uint8_t* regs, size_t cap) override {
    if (!compass_new_ || cap < sizeof compass_) return 0;
    compass_new_ = false;
    memcpy(regs, compass_, sizeof compass_);
    return sizeof compass_;
  }
  void sbes_write(const uint8_t* buf, size_t len) override {
    uint8_t out[256];
    out[0] = 'Q';
    len = len > sizeof out - 1 ? sizeof out - 1 : len;
    memcpy(out + 1, buf, len);
    to_world(out, len + 1);
  }
  void set_pwm(uint16_t left_us, uint16_t right_us) override {
    uint8_t out[13];
    out[0] = 'P';
    const uint64_t t = now_us();
    memcpy(out + 1, &t, 8);
    memcpy(out + 9, &left_us, 2);
    memcpy(out + 11, &right_us, 2);
    to_world(out, sizeof out);
  }
  // Datagrams from the world; returns true if the lockstep clock advanced.
  bool receive_world() {
    if (sock_ < 0) return false;
    bool advanced = false;
    uint8_t buf[2048];
    while (true) {
      sockaddr_in from{};
      socklen_t flen = sizeof from;
      const ssize_t n = recvfrom(sock_, buf, sizeof buf, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&from), &flen);
      if (n <= 0) break;
      world_ = from;
      have_world_ = true;
      if (buf[0] == 'G') gnss_.insert(gnss_.end(), buf + 1, buf + n);
      if (buf[0] == 'S') sbes_.insert(sbes_.end(), buf + 1, buf + n);
      if (buf[0] == 'C' && n >= 1 + static_cast<ssize_t>(sizeof compass_)) {
        memcpy(compass_, buf + 1, sizeof compass_);
        compass_new_ = true;
      }
      if (buf[0] == 'T' && n >= 9) {
        memcpy(&sim_time_us_, buf + 1, 8);
        if (n >= 17) memcpy(&rx_want_, buf + 9, 8);
        advanced = true;
      }
    }
    return advanced;
  }
  // 'A' + u64 time_us + u32 last sample seq + u32 sample seq the last accepted command answered.
  void ack_time(uint32_t sample_seq, uint32_t command_seq) {
    uint8_t out[17];
    out[0] = 'A';
    memcpy(out + 1, &sim_time_us_, 8);
    memcpy(out + 9, &sample_seq, 4);
    memcpy(out + 13, &command_seq, 4);
    to_world(out, sizeof out);
  }

 private:
  static size_t drain(std::deque<uint8_t>& q, uint8_t* buf, size_t cap) {
    size_t n = 0;
    while (n < cap && !q.empty()) {
      buf[n++] = q.front();
      q.pop_front();
    }
    return n;
  }
  void pull_pty() {
    uint8_t buf[256];
    while (true) {
      const ssize_t n = read(pty_, buf, sizeof buf);
      if (n <= 0) return;  // EAGAIN, or EIO while nobody has the port open
      if (rx_.size() < kRxCapacity) rx_.insert(rx_.end(), buf, buf + n);  // a full UART buffer drops what comes
      rx_total_ += static_cast<uint64_t>(n);
    }
  }
  void to_world(const uint8_t* buf, size_t len) {
    if (have_world_) sendto(sock_, buf, len, 0, reinterpret_cast<const sockaddr*>(&world_), sizeof world_);
  }
  int pty_;
  int sock_;
  bool lockstep_;
  uint64_t sim_time_us_ = 1;
  std::deque<uint8_t> gnss_, sbes_, rx_;
  static constexpr size_t kRxCapacity = 8192;
  uint64_t rx_total_ = 0, rx_want_ = 0;  // companion bytes read from the pty; announced by the world
  uint8_t compass_[asv::CompassParser::kRegisterBytes] = {};
  bool compass_new_ = false;
  sockaddr_in world_{};
  bool have_world_ = false;
};

int g_slave = -1;  // held open so the master never sees a hangup between companion sessions

int open_pty(const char* link) {
  int master, slave;
  char name[256];
  termios tio{};
  cfmakeraw(&tio);
  if (openpty(&master, &slave, name, &tio, nullptr) != 0) {
    perror("openpty");
    return -1;
  }
  // Keep the slave open ourselves so the master never sees a hangup when the
  // companion closes its end (it may reopen it, as with a real serial port).
  fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
  g_slave = slave;
  unlink(link);
  if (symlink(name, link) != 0) {
    perror("symlink");
    return -1;
  }
  printf("companion link: %s -> %s\n", link, name);
  fflush(stdout);
  return master;
}

int open_world(int port) {
  const int s = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (bind(s, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    perror("bind world port");
    return -1;
  }
  printf("world port: udp 127.0.0.1:%d\n", port);
  fflush(stdout);
  return s;
}

bool read_key(const char* path, uint8_t key[32]) {
  std::ifstream f(path);
  std::string hex;
  f >> hex;
  if (hex.size() != 64) return false;
  for (int i = 0; i < 32; ++i) key[i] = static_cast<uint8_t>(std::stoi(hex.substr(2 * i, 2), nullptr, 16));
  return true;
}

void usage() {
  fprintf(stderr, "usage: asv_sitl --pty-link PATH [--world-port PORT] [--lockstep] [--params FILE] [--signing-key FILE] [--strict-timing]\n");
}

}  // namespace

int main(int argc, char** argv) {
  const char* link = nullptr;
  const char* params = "";
  const char* key_path = nullptr;
  int world_port = 14600;
  bool lockstep = false;
  bool strict_timing = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto next = [&]() -> const char* {
      if (i + 1 >= argc) {
        usage();
        exit(2);
      }
      return argv[++i];
    };
    if (a == "--pty-link") link = next();
    else if (a == "--world-port") world_port = atoi(next());
    else if (a == "--lockstep") lockstep = true;
    else if (a == "--strict-timing") strict_timing = true;
    else if (a == "--params") params = next();
    else if (a == "--signing-key") key_path = next();
    else {
      usage();
      return 2;
    }
  }
  if (!link) {
    usage();
    return 2;
  }
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  signal(SIGPIPE, SIG_IGN);
  signal(SIGUSR1, on_replug);
  const int pty = open_pty(link);
  const int sock = open_world(world_port);
  if (pty < 0 || sock < 0) return 1;
  PosixHal hal(pty, sock, lockstep);
  FileStore store(params);
  if (!lockstep && !strict_timing) store.save("FS_STALL_N", 0.0f);
  asv::Vehicle vehicle(hal, store);
  vehicle.init();
  if (key_path) {
    uint8_t key[32];
    if (!read_key(key_path, key)) {
      fprintf(stderr, "%s: expected 64 hex characters (a 32-byte key)\n", key_path);
      return 2;
    }
    vehicle.set_signing_key(key, 0);
    printf("signing: on\n");
    fflush(stdout);
  }
  pollfd fds[2] = {{pty, POLLIN, 0}, {sock, POLLIN, 0}};
  while (!g_stop) {
    if (g_replug) {
      g_replug = 0;
      close(hal.pty());
      close(g_slave);
      unlink(link);
      printf("companion link: unplugged\n");
      fflush(stdout);
      const uint64_t back = monotonic_us() + 1000000;
      while (monotonic_us() < back && !g_stop) {  // the firmware keeps running meanwhile
        hal.receive_world();
        vehicle.poll();
        usleep(1000);
      }
      const int fd = open_pty(link);
      if (fd < 0) return 1;
      hal.set_pty(fd);
      fds[0].fd = fd;
    }
    poll(fds, 2, 1);  // wake on data, or every millisecond
    const bool advanced = hal.receive_world();
    if (lockstep) {
      if (advanced) {
        hal.wait_for_companion_bytes();
        vehicle.poll();
        hal.ack_time(vehicle.sample_seq(), vehicle.command_seq());
      }
    } else {
      vehicle.poll();
    }
  }
  unlink(link);
  printf("asv_sitl: stopped\n");
  return 0;
}
