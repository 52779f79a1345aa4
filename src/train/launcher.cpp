#include "train/launcher.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/log.h"
#include "train/signals.h"

extern char** environ;

namespace dtcl::train {

int find_free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  DTCL_CHECK(fd >= 0, ErrorKind::kRuntime, "launcher", "socket(): ", std::strerror(errno));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof(addr);
  const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
                  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0;
  ::close(fd);
  DTCL_CHECK(ok, ErrorKind::kRuntime, "launcher", "no free port on 127.0.0.1");
  return ntohs(addr.sin_port);
}

namespace {

int exit_code_of(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}

}  // namespace

namespace {

/// This process's environment without the torchrun variables, plus `extra`.
std::vector<std::string> worker_base_env(const std::vector<std::string>& extra) {
  std::vector<std::string> env;
  const char* skip[] = {
      "RANK=", "WORLD_SIZE=", "LOCAL_RANK=", "LOCAL_WORLD_SIZE=", "MASTER_ADDR=", "MASTER_PORT="};
  for (char** e = environ; *e != nullptr; ++e) {
    bool drop = false;
    for (const char* s : skip) drop = drop || std::strncmp(*e, s, std::strlen(s)) == 0;
    if (!drop) env.emplace_back(*e);
  }
  for (const auto& e : extra) env.push_back(e);
  return env;
}

/// Starts worker r = 0 .. nproc-1 with torchrun's variables for a group on
/// 127.0.0.1:port; if one cannot start, stops those already running and
/// throws.
std::vector<pid_t> spawn_workers(int nproc, int port, const std::string& executable,
                                 const std::vector<std::string>& argv,
                                 const std::vector<std::string>& base_env) {
  std::vector<pid_t> pids;
  for (int r = 0; r < nproc; ++r) {
    std::vector<std::string> env = base_env;
    env.push_back("RANK=" + std::to_string(r));
    env.push_back("LOCAL_RANK=" + std::to_string(r));
    env.push_back("WORLD_SIZE=" + std::to_string(nproc));
    env.push_back("LOCAL_WORLD_SIZE=" + std::to_string(nproc));
    env.push_back("MASTER_ADDR=127.0.0.1");
    env.push_back("MASTER_PORT=" + std::to_string(port));
    std::vector<char*> cargv, cenv;
    for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
    cargv.push_back(nullptr);
    for (const auto& a : env) cenv.push_back(const_cast<char*>(a.c_str()));
    cenv.push_back(nullptr);
    pid_t pid = 0;
    const int rc =
        ::posix_spawn(&pid, executable.c_str(), nullptr, nullptr, cargv.data(), cenv.data());
    if (rc != 0) {
      for (pid_t p : pids) ::kill(p, SIGTERM);
      for (pid_t p : pids) ::waitpid(p, nullptr, 0);
      DTCL_FAIL(ErrorKind::kRuntime, "launcher", "cannot start worker ", r, " (", executable,
                "): ", std::strerror(rc));
    }
    pids.push_back(pid);
  }
  return pids;
}

void signal_alive(const std::vector<pid_t>& pids, const std::vector<bool>& alive, int sig) {
  for (size_t r = 0; r < pids.size(); ++r) {
    if (alive[r]) ::kill(pids[r], sig);
  }
}

/// Waits for every worker: forwards a SIGINT / SIGTERM of this process,
/// stops the others when one fails (SIGTERM, then SIGKILL after 30 s), and
/// returns the first failing worker's exit code, the signal's code, or 0.
int supervise(const std::vector<pid_t>& pids) {
  const int nproc = static_cast<int>(pids.size());
  int first_failure = 0;
  std::vector<bool> alive(pids.size(), true);
  int remaining = nproc;
  bool forwarded = false;
  auto failure_time = std::chrono::steady_clock::time_point::max();
  while (remaining > 0) {
    if (StopSignals::requested() && !forwarded) {
      signal_alive(pids, alive, SIGTERM);
      forwarded = true;
    }
    // Every worker that has exited since the last look, reaped together:
    // within one 50 ms look their order is unknown, and a worker whose peer
    // was killed often dies of SIGPIPE (writing to the dead socket) before
    // the launcher looks. Such a death is a consequence, so the report
    // names another failure of the same look first.
    std::vector<std::pair<int, int>> exited;  // (rank, exit code)
    pid_t done = 0;
    int status = 0;
    while ((done = ::waitpid(-1, &status, WNOHANG)) > 0) {
      for (int r = 0; r < nproc; ++r) {
        if (pids[r] != done || !alive[r]) continue;
        alive[r] = false;
        --remaining;
        exited.emplace_back(r, exit_code_of(status));
      }
    }
    std::stable_sort(exited.begin(), exited.end(), [](const auto& a, const auto& b) {
      return (a.second == 128 + SIGPIPE) < (b.second == 128 + SIGPIPE);
    });
    for (const auto& [r, code] : exited) {
      // After a forwarded SIGTERM a worker saves and exits with 143 (or
      // 130 if the terminal's SIGINT reached it first): not a failure.
      const bool stopped = forwarded && (code == 128 + SIGTERM || code == 128 + SIGINT);
      if (code != 0 && !stopped && first_failure == 0) {
        first_failure = code;
        log::error("worker ", r, " exited with code ", code, "; stopping the other workers");
        signal_alive(pids, alive, SIGTERM);
        failure_time = std::chrono::steady_clock::now();
      } else if (code == 128 + SIGPIPE && first_failure != 0) {
        log::warn("worker ", r, " exited with code ", code,
                  " (SIGPIPE: a peer it was sending to had gone)");
      }
    }
    if (!exited.empty()) continue;
    if (done < 0 && errno == ECHILD) break;
    // Workers that ignore SIGTERM for 30 s after a failure are killed.
    if (std::chrono::steady_clock::now() - failure_time > std::chrono::seconds(30)) {
      signal_alive(pids, alive, SIGKILL);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (first_failure == 0 && forwarded) return StopSignals::exit_code();
  return first_failure;
}

}  // namespace

int launch_local_workers(int nproc, const std::string& executable,
                         const std::vector<std::string>& argv,
                         const std::vector<std::string>& extra_env) {
  DTCL_CHECK(nproc >= 1, ErrorKind::kUsage, "--nproc", "must be >= 1, got ", nproc);
  const int port = find_free_port();
  const std::vector<std::string> base_env = worker_base_env(extra_env);
  StopSignals::install();
  const std::vector<pid_t> pids = spawn_workers(nproc, port, executable, argv, base_env);
  log::info("launched ", nproc, " workers on 127.0.0.1:", port);
  return supervise(pids);
}

}  // namespace dtcl::train
