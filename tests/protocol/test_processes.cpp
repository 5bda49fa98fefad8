// The protocol between real processes (mock_fem and mock_sph): a long happy path over ipc, tcp
// and tcp with CURVE; refusals that name the field; a partner that never connects, goes silent,
// is slow, or is killed with SIGKILL; every malformed message. Each run must end within its
// deadline with exit code 3, leaving no process and no socket file behind.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "cosim/coupling/interface_data.hpp"
#include "mock_partner.hpp"
#include "test_paths.hpp"

namespace cosim::coupling {
namespace {

using std::chrono::milliseconds;
using testing::ChildProcess;
namespace fs = std::filesystem;

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Beside the test binary when there (a device bundle), else where the build put them.
const std::string mock_fem_path = testing::sibling_executable(COSIM_MOCK_FEM);
const std::string mock_sph_path = testing::sibling_executable(COSIM_MOCK_SPH);
const std::string keygen_path = testing::sibling_executable(COSIM_KEYGEN);
const char* const mock_fem = mock_fem_path.c_str();
const char* const mock_sph = mock_sph_path.c_str();
const char* const keygen = keygen_path.c_str();

// A scratch folder per test, removed at the end.
class Processes : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "-" + info->name();
    for (char& c : name)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '-';
    dir_ = fs::temp_directory_path() / ("cosim-" + std::to_string(::getpid()) + "-" + name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    fs::permissions(dir_, fs::perms::owner_all);  // a private folder whatever the umask
    socket_file_ = (dir_ / "c.sock").string();
    ipc_ = "ipc://" + socket_file_;
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::vector<std::string> common(const std::string& endpoint, const char* connect_deadline = "3",
                                  const char* receive_deadline = "1") const {
    return {"--endpoint",
            endpoint,
            "--connect-deadline",
            connect_deadline,
            "--receive-deadline",
            receive_deadline,
            "--heartbeat-timeout",
            "1",
            "--nodes",
            "2000"};
  }
  std::unique_ptr<ChildProcess> start(const char* program, std::vector<std::string> arguments,
                                      const std::vector<std::string>& extra, const char* log) {
    arguments.insert(arguments.end(), extra.begin(), extra.end());
    auto child = std::make_unique<ChildProcess>(program, arguments, (dir_ / log).string());
    EXPECT_TRUE(child->started()) << program;
    return child;
  }
  std::unique_ptr<ChildProcess> fem(const std::vector<std::string>& extra = {}) {
    return start(mock_fem, common(ipc_), extra, "fem.log");
  }
  std::unique_ptr<ChildProcess> sph(const std::vector<std::string>& extra = {}) {
    return start(mock_sph, common(ipc_), extra, "sph.log");
  }
  // Both must end within `limit`; then no process is left (reaped) and no socket file.
  static void expect_ends(ChildProcess& child, milliseconds limit, int code, const char* who) {
    ASSERT_TRUE(child.wait_for(limit)) << who << " still running after " << limit.count() << " ms";
    EXPECT_EQ(child.exit_code(), code) << who << " said:\n" << child.output();
  }
  void expect_no_socket_file() const {
    EXPECT_FALSE(fs::exists(fs::symlink_status(socket_file_))) << socket_file_ << " left behind";
  }
  static void expect_said(const ChildProcess& child, const std::string& text, const char* who) {
    EXPECT_NE(child.output().find(text), std::string::npos)
        << who << " should say \"" << text << "\", said:\n"
        << child.output();
  }

  fs::path dir_;
  std::string socket_file_, ipc_;
};

int free_tcp_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address);
  socklen_t length = sizeof address;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  ::close(fd);
  return ntohs(address.sin_port);
}

// The windows.csv of mock_sph, against values computed here from the prescribed loads.
void expect_windows_file(const fs::path& file, std::size_t windows) {
  std::ifstream in(file);
  ASSERT_TRUE(in) << file;
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("window_index,start_time [s],heat_into_tool [J/m]", 0), 0u) << line;
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    std::uint64_t k = 0;
    double start = 0, heat = 0, energy = 0, temperature = 0;
    ASSERT_EQ(
        std::sscanf(line.c_str(), "%lu,%lf,%lf,%lf,%lf", &k, &start, &heat, &energy, &temperature),
        5);
    EXPECT_EQ(k, rows);
    const WorkpieceToTool loads = mock::prescribed_loads(k, 2000, 1e-5);
    double friction = 0;
    for (std::size_t s = 0; s < 2000; ++s)
      friction += loads.friction_heat_a[s] + loads.friction_heat_b[s];
    const double wanted =
        loads.heat_out_of_workpiece + loads.friction_heat_to_tool + loads.length * friction;
    EXPECT_NEAR(heat, wanted, 1e-12 * wanted) << "window " << k;
    EXPECT_NEAR(start, static_cast<double>(k) * 1e-5, 1e-20);
    ++rows;
  }
  if (windows != 0) {
    EXPECT_EQ(rows, windows);
  }
}

TEST_F(Processes, HappyPathOverIpcChecksEveryValue) {
  auto tool = fem();
  auto workpiece =
      sph({"--windows", "300", "--checkpoint-every", "100", "--out", (dir_ / "out").string()});
  expect_ends(*workpiece, milliseconds(20000), 0, "mock_sph");
  expect_ends(*tool, milliseconds(3000), 0, "mock_fem");
  expect_said(*workpiece, "300 windows of 2000 boundary nodes exchanged, every value checked",
              "mock_sph");
  expect_said(*tool, "checkpoint before window 200", "mock_fem");
  expect_said(*tool, "finished after 300 windows", "mock_fem");
  expect_windows_file(dir_ / "out" / "windows.csv", 300);
  expect_no_socket_file();
}

TEST_F(Processes, HappyPathOverTcp) {
  const std::string endpoint = "tcp://127.0.0.1:" + std::to_string(free_tcp_port());
  auto tool = start(mock_fem, common(endpoint), {}, "fem.log");
  auto workpiece = start(mock_sph, common(endpoint), {"--windows", "100"}, "sph.log");
  expect_ends(*workpiece, milliseconds(20000), 0, "mock_sph");
  expect_ends(*tool, milliseconds(3000), 0, "mock_fem");
}

// Whether this machine has the IPv6 loopback (containers may not).
bool has_ipv6_loopback() {
  const int fd = ::socket(AF_INET6, SOCK_STREAM, 0);
  if (fd < 0) return false;
  sockaddr_in6 address{};
  address.sin6_family = AF_INET6;
  address.sin6_addr = in6addr_loopback;
  const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
  ::close(fd);
  return ok;
}

// The loopback names the docs give: localhost and the IPv6 loopback, both roles.
TEST_F(Processes, HappyPathOverTcpLocalhostAndTheIpv6Loopback) {
  for (const std::string host : {"localhost", "[::1]"}) {
    if (host == "[::1]" && !has_ipv6_loopback()) {
      std::printf("no IPv6 loopback here: tcp://[::1] not tried\n");
      continue;
    }
    const std::string endpoint = "tcp://" + host + ":" + std::to_string(free_tcp_port());
    auto tool = start(mock_fem, common(endpoint), {}, "fem.log");
    auto workpiece = start(mock_sph, common(endpoint), {"--windows", "20"}, "sph.log");
    expect_ends(*workpiece, milliseconds(20000), 0, ("mock_sph " + endpoint).c_str());
    expect_ends(*tool, milliseconds(3000), 0, ("mock_fem " + endpoint).c_str());
  }
}

TEST_F(Processes, HappyPathOverTcpWithCurveAndAStrangerRefused) {
  for (const char* name : {"fem", "sph", "stranger"}) {
    ChildProcess make(keygen, {(dir_ / name).string()}, (dir_ / "keygen.log").string());
    ASSERT_TRUE(make.wait_for(milliseconds(5000)));
    ASSERT_EQ(make.exit_code(), 0) << make.output();
  }
  const auto key = [&](const char* file) { return (dir_ / file).string(); };
  const std::string endpoint = "tcp://127.0.0.1:" + std::to_string(free_tcp_port());
  auto tool = start(mock_fem, common(endpoint),
                    {"--curve-secret-key", key("fem.key"), "--curve-partner-key", key("sph.pub")},
                    "fem.log");
  // A client with keys the tool does not know is refused, and the tool keeps waiting.
  auto stranger =
      start(mock_sph, common(endpoint),
            {"--curve-secret-key", key("stranger.key"), "--curve-partner-key", key("fem.pub")},
            "stranger.log");
  expect_ends(*stranger, milliseconds(5000), 3, "stranger");
  expect_said(*stranger, "refused the connection", "stranger");
  auto workpiece = start(mock_sph, common(endpoint),
                         {"--windows", "50", "--curve-secret-key", key("sph.key"),
                          "--curve-partner-key", key("fem.pub")},
                         "sph.log");
  expect_ends(*workpiece, milliseconds(20000), 0, "mock_sph");
  expect_ends(*tool, milliseconds(3000), 0, "mock_fem");
}

TEST_F(Processes, KeygenHelpsRefusesToOverwriteAndWritesAPrivateSecret) {
  auto run = [&](std::vector<std::string> args) {
    auto p = std::make_unique<ChildProcess>(keygen, args, (dir_ / "keygen.log").string());
    EXPECT_TRUE(p->wait_for(milliseconds(5000)));
    return p;
  };
  auto help = run({"--help"});
  EXPECT_EQ(help->exit_code(), 0);
  EXPECT_NE(help->output().find("usage: coupling_keygen"), std::string::npos) << help->output();
  EXPECT_FALSE(fs::exists(dir_ / "--help.key"));
  EXPECT_FALSE(fs::exists("--help.key"));
  auto unknown = run({"--frobnicate", (dir_ / "x").string()});
  EXPECT_EQ(unknown->exit_code(), 2) << unknown->output();
  const std::string name = (dir_ / "pair").string();
  auto first = run({name});
  ASSERT_EQ(first->exit_code(), 0) << first->output();
  EXPECT_EQ(fs::status(name + ".key").permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write);
  const std::string secret = read_text(name + ".key");
  auto again = run({name});
  EXPECT_EQ(again->exit_code(), 2);
  EXPECT_NE(again->output().find("exists: give --force"), std::string::npos) << again->output();
  EXPECT_EQ(read_text(name + ".key"), secret) << "a refused run must leave the key as it was";
  auto forced = run({"--force", name});
  EXPECT_EQ(forced->exit_code(), 0) << forced->output();
  EXPECT_NE(read_text(name + ".key"), secret);
}

TEST_F(Processes, KeyFilesOthersCanReadOrThatAreNotFilesAreRefused) {
  for (const char* name : {"fem", "sph"}) {
    ChildProcess make(keygen, {(dir_ / name).string()}, (dir_ / "keygen.log").string());
    ASSERT_TRUE(make.wait_for(milliseconds(5000)));
    ASSERT_EQ(make.exit_code(), 0) << make.output();
  }
  const auto key = [&](const char* file) { return (dir_ / file).string(); };
  const std::string endpoint = "tcp://127.0.0.1:" + std::to_string(free_tcp_port());
  fs::permissions(key("sph.key"), fs::perms::group_read | fs::perms::others_read,
                  fs::perm_options::add);
  auto readable = start(
      mock_sph, common(endpoint),
      {"--curve-secret-key", key("sph.key"), "--curve-partner-key", key("fem.pub")}, "sph.log");
  expect_ends(*readable, milliseconds(5000), 2, "mock_sph");
  expect_said(*readable, "has mode 0644", "mock_sph");
  ASSERT_EQ(::mkfifo(key("fifo.pub").c_str(), 0600), 0);
  auto fifo = start(mock_sph, common(endpoint),
                    {"--curve-secret-key", key("fem.key"), "--curve-partner-key", key("fifo.pub")},
                    "fifo.log");
  expect_ends(*fifo, milliseconds(5000), 2, "mock_sph");
  expect_said(*fifo, "is not a regular file", "mock_sph");
}

// Binding an ipc path: a regular file there is refused and kept, a live endpoint is refused
// (no takeover), and the socket file is the owner's only (mode 0600) whatever the umask.
TEST_F(Processes, IpcBindKeepsOthersFilesRefusesALiveEndpointAndIsPrivate) {
  const std::string path = (dir_ / "taken.sock").string();
  std::ofstream(path) << "precious";
  auto over_a_file = start(mock_fem, common("ipc://" + path), {}, "fem-file.log");
  expect_ends(*over_a_file, milliseconds(5000), 2, "mock_fem over a file");
  expect_said(*over_a_file, "exists and is not a socket", "mock_fem over a file");
  EXPECT_EQ(read_text(path), "precious");
  fs::remove(path);

  const mode_t old_mask = ::umask(0);
  auto tool = start(mock_fem, common("ipc://" + path), {}, "fem.log");
  ::umask(old_mask);
  for (int i = 0; i < 200 && !fs::exists(path); ++i) std::this_thread::sleep_for(milliseconds(10));
  ASSERT_TRUE(fs::exists(path));
  std::this_thread::sleep_for(milliseconds(50));
  EXPECT_EQ(fs::status(path).permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write);
  auto second = start(mock_fem, common("ipc://" + path), {}, "fem-second.log");
  expect_ends(*second, milliseconds(5000), 3, "a second mock_fem on a live endpoint");
  expect_said(*second, "another process listens on it", "a second mock_fem");
  auto workpiece = start(mock_sph, common("ipc://" + path), {"--windows", "5"}, "sph.log");
  expect_ends(*workpiece, milliseconds(20000), 0, "mock_sph");
  expect_ends(*tool, milliseconds(3000), 0, "mock_fem");
}

// A Unix socket file made by this process at `path` with `mode`: listened on (a live endpoint)
// or closed at once (a stale one, as a killed process leaves it). Closed when it goes.
class SocketFile {
 public:
  SocketFile(const std::string& path, mode_t mode, bool listening) {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
    ok_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0 &&
          ::chmod(path.c_str(), mode) == 0 && (!listening || ::listen(fd_, 4) == 0);
    if (!listening) close();
  }
  ~SocketFile() { close(); }
  bool ok() const { return ok_; }

 private:
  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  int fd_ = -1;
  bool ok_ = false;
};

bool is_socket(const std::string& path) { return fs::is_socket(fs::symlink_status(path)); }

// The connecting side checks the socket file before ZeroMQ connects: one of ours in a private
// folder or a sticky shared one is accepted, also when it appears after the connecting side
// started (checked when it comes, within the connect deadline).
TEST_F(Processes, IpcConnectAcceptsOursAlsoWhenLate) {
  const fs::path shared = dir_ / "shared";
  fs::create_directory(shared);
  fs::permissions(shared, fs::perms::all | fs::perms::sticky_bit);
  for (const fs::path& folder : {dir_, shared}) {
    const std::string endpoint = "ipc://" + (folder / "late.sock").string();
    auto workpiece = start(mock_sph, common(endpoint), {"--windows", "5"}, "sph.log");
    std::this_thread::sleep_for(milliseconds(300));
    auto tool = start(mock_fem, common(endpoint), {}, "fem.log");
    expect_ends(*workpiece, milliseconds(10000), 0, ("mock_sph on " + endpoint).c_str());
    expect_ends(*tool, milliseconds(3000), 0, ("mock_fem on " + endpoint).c_str());
    EXPECT_FALSE(fs::exists(fs::symlink_status(folder / "late.sock")));
  }
}

// What is not a private socket of ours is refused at once by the connecting side (exit 2, the
// path and the fault named) and left as it was: a regular file, a socket others may write to
// (also when it appears late), a socket in a folder others may write in without the sticky bit;
// the binding side refuses that folder too.
TEST_F(Processes, IpcConnectRefusesWhatIsNotPrivate) {
  const std::string file = (dir_ / "file.sock").string();
  std::ofstream(file) << "precious";
  auto over_a_file = start(mock_sph, common("ipc://" + file, "5"), {}, "sph-file.log");
  expect_ends(*over_a_file, milliseconds(2500), 2, "mock_sph to a regular file");
  expect_said(*over_a_file, file + " exists and is not a socket", "mock_sph to a regular file");
  EXPECT_EQ(read_text(file), "precious");

  const std::string loose = (dir_ / "loose.sock").string();
  {
    SocketFile listener(loose, 0666, true);
    ASSERT_TRUE(listener.ok());
    auto workpiece = start(mock_sph, common("ipc://" + loose, "5"), {}, "sph-loose.log");
    expect_ends(*workpiece, milliseconds(2500), 2, "mock_sph to a socket of mode 0666");
    expect_said(*workpiece, loose + " has mode 0666: group or others may connect to it",
                "mock_sph to a socket of mode 0666");
  }
  EXPECT_TRUE(is_socket(loose));
  fs::remove(loose);
  {
    auto workpiece = start(mock_sph, common("ipc://" + loose, "5"), {}, "sph-late.log");
    std::this_thread::sleep_for(milliseconds(300));
    SocketFile listener(loose, 0666, true);
    ASSERT_TRUE(listener.ok());
    expect_ends(*workpiece, milliseconds(2500), 2, "mock_sph to a late socket of mode 0666");
    expect_said(*workpiece, "has mode 0666", "mock_sph to a late socket of mode 0666");
    EXPECT_TRUE(is_socket(loose));
  }

  const fs::path open = dir_ / "open";
  fs::create_directory(open);
  fs::permissions(open, fs::perms::all);  // 0777, no sticky bit
  const std::string inside = (open / "c.sock").string();
  SocketFile listener(inside, 0600, true);
  ASSERT_TRUE(listener.ok());
  auto workpiece = start(mock_sph, common("ipc://" + inside, "5"), {}, "sph-open.log");
  expect_ends(*workpiece, milliseconds(2500), 2, "mock_sph in a folder of mode 0777");
  expect_said(*workpiece,
              "the folder " + open.string() +
                  " has mode 0777: group or others may write in it and it has no sticky bit",
              "mock_sph in a folder of mode 0777");
  auto tool = start(mock_fem, common("ipc://" + (open / "new.sock").string(), "5"), {}, "fem.log");
  expect_ends(*tool, milliseconds(2500), 2, "mock_fem in a folder of mode 0777");
  expect_said(*tool, "has no sticky bit", "mock_fem in a folder of mode 0777");
  EXPECT_TRUE(is_socket(inside));
  EXPECT_FALSE(fs::exists(fs::symlink_status(open / "new.sock")));
}

// Another user's socket or folder (made here by chown to nobody, uid 65534: root only): the
// connecting side refuses it (exit 2) instead of waiting for it, and neither side removes a stale
// socket that is not ours.
TEST_F(Processes, IpcOtherUsersFilesAreRefusedAndKept) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to give a socket to another user (chown)";
  const uid_t nobody = 65534;
  const std::string squatter = (dir_ / "squatter.sock").string();
  {
    SocketFile stale(squatter, 0600, false);
    ASSERT_TRUE(stale.ok());
  }
  ASSERT_EQ(::chown(squatter.c_str(), nobody, nobody), 0);
  auto workpiece = start(mock_sph, common("ipc://" + squatter, "5"), {}, "sph.log");
  expect_ends(*workpiece, milliseconds(2500), 2, "mock_sph to another user's socket");
  expect_said(*workpiece, squatter + " is a socket of uid 65534, not of this user (uid 0)",
              "mock_sph to another user's socket");
  EXPECT_TRUE(is_socket(squatter));
  auto tool = start(mock_fem, common("ipc://" + squatter, "5"), {}, "fem.log");
  expect_ends(*tool, milliseconds(2500), 2, "mock_fem over another user's stale socket");
  expect_said(*tool, "another user's socket is not ours to replace", "mock_fem");
  EXPECT_TRUE(is_socket(squatter));

  const fs::path theirs = dir_ / "theirs";
  fs::create_directory(theirs);
  fs::permissions(theirs, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                              fs::perms::others_read | fs::perms::others_exec);
  const std::string inside = (theirs / "c.sock").string();
  SocketFile listener(inside, 0600, true);
  ASSERT_TRUE(listener.ok());
  ASSERT_EQ(::chown(theirs.c_str(), nobody, nobody), 0);
  auto in_theirs = start(mock_sph, common("ipc://" + inside, "5"), {}, "sph-theirs.log");
  expect_ends(*in_theirs, milliseconds(2500), 2, "mock_sph in another user's folder");
  expect_said(*in_theirs, "the folder " + theirs.string() + " belongs to uid 65534",
              "mock_sph in another user's folder");
  EXPECT_TRUE(is_socket(inside));
}

TEST_F(Processes, VersionMismatchBothRefuseNamingTheField) {
  auto tool = fem();
  auto workpiece = sph({"--misbehave", "wrong-version"});
  expect_ends(*workpiece, milliseconds(5000), 3, "mock_sph");
  expect_ends(*tool, milliseconds(5000), 3, "mock_fem");
  expect_said(*tool, "hello.protocol_major: expected 1", "mock_fem");
  expect_said(*workpiece, "hello.protocol_major: expected 2", "mock_sph");
  expect_no_socket_file();
}

TEST_F(Processes, SceneHashMismatchBothRefuseNamingTheField) {
  auto tool = fem({"--misbehave", "wrong-scene-hash"});
  auto workpiece = sph();
  expect_ends(*workpiece, milliseconds(5000), 3, "mock_sph");
  expect_ends(*tool, milliseconds(5000), 3, "mock_fem");
  expect_said(*tool, "hello.scene_hash", "mock_fem");
  expect_said(*workpiece, "hello.scene_hash", "mock_sph");
}

TEST_F(Processes, WrongRoleIsRefused) {
  auto tool = fem({"--misbehave", "wrong-role"});
  auto workpiece = sph();
  expect_ends(*workpiece, milliseconds(5000), 3, "mock_sph");
  expect_ends(*tool, milliseconds(5000), 3, "mock_fem");
  expect_said(*workpiece, "hello.role: expected tool, received workpiece", "mock_sph");
}

TEST_F(Processes, PartnerNeverConnects) {
  {
    auto workpiece = start(mock_sph, common(ipc_, "1"), {}, "sph.log");
    expect_ends(*workpiece, milliseconds(2500), 3, "mock_sph");
    expect_said(*workpiece, "never connected", "mock_sph");
    EXPECT_GE(workpiece->lifetime(), 0.95);
  }
  {
    auto tool = start(mock_fem, common(ipc_, "1"), {}, "fem.log");
    expect_ends(*tool, milliseconds(2500), 3, "mock_fem");
    expect_said(*tool, "never connected", "mock_fem");
  }
  expect_no_socket_file();
}

TEST_F(Processes, PartnerStopsAnswering) {
  auto tool = fem({"--misbehave", "silence", "--at", "5"});
  auto workpiece = sph({"--windows", "50"});
  expect_ends(*workpiece, milliseconds(4000), 3, "mock_sph");
  expect_said(*workpiece, "waited 1.000 s (the deadline) for the tool's result for window 5",
              "mock_sph");
  expect_said(*workpiece, "stopped answering", "mock_sph");
  expect_ends(*tool, milliseconds(3000), 3, "mock_fem");  // told by the abort
  expect_said(*tool, "gave up", "mock_fem");
  expect_no_socket_file();
}

TEST_F(Processes, SlowReplyWithinTheDeadlineIsFine) {
  auto tool = fem({"--misbehave", "slow", "--at", "2", "--delay", "0.4"});
  auto workpiece = sph({"--windows", "5"});
  expect_ends(*workpiece, milliseconds(5000), 0, "mock_sph");
  expect_ends(*tool, milliseconds(3000), 0, "mock_fem");
}

TEST_F(Processes, SlowReplyBeyondTheDeadlineIsATimeout) {
  auto tool = fem({"--misbehave", "slow", "--at", "2", "--delay", "2.5"});
  auto workpiece = sph({"--windows", "5"});
  expect_ends(*workpiece, milliseconds(3000), 3, "mock_sph");
  EXPECT_LT(workpiece->lifetime(), 2.5);
  expect_said(*workpiece, "partner timeout", "mock_sph");
  expect_ends(*tool, milliseconds(5000), 3, "mock_fem");
}

// SIGKILL of one side mid-run: the other reports it at once (well within the 1 s deadline),
// exits 3, has written its windows so far, and no socket file is left.
TEST_F(Processes, ToolKilledMidRun) {
  auto tool = fem();
  auto workpiece =
      sph({"--windows", "100000", "--step-delay", "0.002", "--out", (dir_ / "out").string()});
  std::this_thread::sleep_for(milliseconds(500));
  ASSERT_TRUE(workpiece->running());
  tool->kill_hard();
  const auto killed = std::chrono::steady_clock::now();
  expect_ends(*tool, milliseconds(2000), 128 + SIGKILL, "mock_fem");
  expect_ends(*workpiece, milliseconds(2000), 3, "mock_sph");
  EXPECT_LT(std::chrono::duration<double>(workpiece->ended() - killed).count(), 1.0);
  expect_said(*workpiece, "the connection to the partner was lost", "mock_sph");
  expect_windows_file(dir_ / "out" / "windows.csv", 0);
  expect_no_socket_file();
}

TEST_F(Processes, WorkpieceKilledMidRun) {
  auto tool = fem();
  auto workpiece = sph({"--windows", "100000", "--step-delay", "0.002"});
  std::this_thread::sleep_for(milliseconds(500));
  ASSERT_TRUE(tool->running());
  workpiece->kill_hard();
  const auto killed = std::chrono::steady_clock::now();
  expect_ends(*workpiece, milliseconds(2000), 128 + SIGKILL, "mock_sph");
  expect_ends(*tool, milliseconds(2000), 3, "mock_fem");
  EXPECT_LT(std::chrono::duration<double>(tool->ended() - killed).count(), 1.0);
  expect_said(*tool, "the connection to the partner was lost", "mock_fem");
  expect_no_socket_file();
}

// A frozen partner (SIGSTOP: its ZeroMQ thread stops too) is found by the ZeroMQ heartbeats
// (1 s here) long before the receive deadline (10 s here).
TEST_F(Processes, FrozenPartnerIsFoundByHeartbeats) {
  auto tool = start(mock_fem, common(ipc_, "3", "10"), {}, "fem.log");
  auto workpiece = sph({"--windows", "100000", "--step-delay", "0.002"});
  std::this_thread::sleep_for(milliseconds(400));
  ASSERT_TRUE(workpiece->running());
  workpiece->stop();
  const auto frozen = std::chrono::steady_clock::now();
  expect_ends(*tool, milliseconds(5000), 3, "mock_fem");
  const double seconds = std::chrono::duration<double>(tool->ended() - frozen).count();
  EXPECT_GT(seconds, 0.5);
  EXPECT_LT(seconds, 4.0);
  expect_said(*tool, "stopped answering ZeroMQ heartbeats", "mock_fem");
  workpiece->kill_hard();
  expect_ends(*workpiece, milliseconds(2000), 128 + SIGKILL, "mock_sph");
  expect_no_socket_file();
}

// Every malformed message, from either side: the receiver refuses it naming what is wrong.
struct Malformed {
  const char* misbehaviour;
  bool tool_misbehaves;
  const char* expected_text;
};

void PrintTo(const Malformed& c, std::ostream* out) {
  *out << c.misbehaviour << (c.tool_misbehaves ? " from the tool" : " from the workpiece");
}

class MalformedMessages : public Processes, public ::testing::WithParamInterface<Malformed> {};

TEST_P(MalformedMessages, AreRefusedWithExitCode3) {
  const Malformed& c = GetParam();
  const std::vector<std::string> bad{"--misbehave", c.misbehaviour, "--at", "3"};
  auto tool = fem(c.tool_misbehaves ? bad : std::vector<std::string>{});
  auto workpiece = sph(c.tool_misbehaves ? std::vector<std::string>{"--windows", "10"} : bad);
  ChildProcess& good = c.tool_misbehaves ? *workpiece : *tool;
  ChildProcess& bad_side = c.tool_misbehaves ? *tool : *workpiece;
  const char* good_name = c.tool_misbehaves ? "mock_sph" : "mock_fem";
  expect_ends(good, milliseconds(3000), 3, good_name);
  expect_said(good, c.expected_text, good_name);
  expect_ends(bad_side, milliseconds(3000),
              c.misbehaviour == std::string("die") ? 128 + SIGKILL : 3, "the misbehaving mock");
  expect_no_socket_file();
}

const Malformed malformed_cases[] = {
    {"truncated", true, "FlatBuffers Verifier"},
    {"truncated", false, "FlatBuffers Verifier"},
    {"corrupt", true, "FlatBuffers Verifier"},
    {"corrupt", false, "FlatBuffers Verifier"},
    {"bad-identifier", true, "buffer.file_identifier: expected \"CSM1\", received \"XXXX\""},
    {"bad-identifier", false, "buffer.file_identifier"},
    {"wrong-length", true, "result.boundary_temperature.length: expected 2000, received 1999"},
    {"wrong-length", false, "window.contact_matrix_bb.length: expected 2000, received 1999"},
    {"nan", true, "result.boundary_temperature[3]: expected a finite number > 0, received nan"},
    {"nan", false, "window.weighted_temperature_a[3]: expected a finite number, received nan"},
    {"skip-window", true, "result.window_index: expected 3, received 4"},
    {"skip-window", false, "window.window_index: expected 3, received 4"},
    {"wrong-kind", true, "message kind: expected ToolToWorkpiece, received Hello"},
    {"wrong-kind", false, "message kind: expected WorkpieceToTool or Control, received Hello"},
    {"die", true, "the connection to the partner was lost"},
    {"die", false, "the connection to the partner was lost"},
};

INSTANTIATE_TEST_SUITE_P(Protocol, MalformedMessages, ::testing::ValuesIn(malformed_cases),
                         [](const auto& info) {
                           std::string name =
                               std::string(info.param.misbehaviour) +
                               (info.param.tool_misbehaves ? "_from_tool" : "_from_workpiece");
                           for (char& c : name)
                             if (c == '-') c = '_';
                           return name;
                         });

}  // namespace
}  // namespace cosim::coupling
