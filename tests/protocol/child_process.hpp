// Starting the mock partners as real child processes in tests: spawn with output to a file,
// wait with a time limit, kill, and read what they wrote.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace cosim::testing {

class ChildProcess {
 public:
  // Starts `program` with `arguments`; stdout and stderr go to `log_file`.
  ChildProcess(const std::string& program, const std::vector<std::string>& arguments,
               std::string log_file)
      : log_file_(std::move(log_file)), started_(std::chrono::steady_clock::now()) {
    std::vector<std::string> all{program};
    all.insert(all.end(), arguments.begin(), arguments.end());
    std::vector<char*> argv;
    for (auto& argument : all) argv.push_back(argument.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log_file_.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    if (posix_spawn(&pid_, program.c_str(), &actions, nullptr, argv.data(), environ) != 0)
      pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~ChildProcess() {
    if (running()) {
      ::kill(pid_, SIGKILL);
      wait_for(std::chrono::seconds(5));
    }
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool started() const { return pid_ > 0; }
  bool running() const { return pid_ > 0 && !exited_; }
  // Waits up to `limit` for the exit; returns false when it is still running.
  bool wait_for(std::chrono::milliseconds limit) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (!exited_) {
      int status = 0;
      const pid_t done = ::waitpid(pid_, &status, WNOHANG);
      if (done == pid_) {
        exited_ = true;
        ended_ = std::chrono::steady_clock::now();
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        break;
      }
      if (std::chrono::steady_clock::now() >= end) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return true;
  }
  void kill_hard() { ::kill(pid_, SIGKILL); }
  void stop() { ::kill(pid_, SIGSTOP); }
  int exit_code() const { return exit_code_; }
  // Seconds from start to exit.
  double lifetime() const { return std::chrono::duration<double>(ended_ - started_).count(); }
  std::chrono::steady_clock::time_point ended() const { return ended_; }
  std::string output() const {
    std::ifstream in(log_file_);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }

 private:
  std::string log_file_;
  pid_t pid_ = -1;
  bool exited_ = false;
  int exit_code_ = -1;
  std::chrono::steady_clock::time_point started_, ended_;
};

}  // namespace cosim::testing
