#include "fsrl/isolated_check.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <vector>

#include "library_folder.h"

extern char** environ;

namespace fsrl {
namespace {

constexpr std::size_t kMaxOutput = 64 * 1024;


std::string describe(const std::string& model, const std::string& plugin) {
  std::string s;
  if (!model.empty()) s += "model file '" + model + "'";
  if (!plugin.empty()) s += (s.empty() ? "" : " with ") + std::string("basis plugin '") + plugin + "'";
  return s;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace

std::string validator_path() {
  if (const char* env = std::getenv("FSRL_VALIDATOR"); env != nullptr && *env != '\0') return env;
  return runtime_library_folder() + "/fsrl/fsrl-validate";
}

CheckResult check_isolated(const std::string& model_path, const std::string& plugin_path,
                           bool allow_kernel_mismatch, const IsolationLimits& limits) {
  const std::string what = describe(model_path, plugin_path);
  const std::string program = validator_path();
  if (::access(program.c_str(), X_OK) != 0) {
    return {false, "cannot check " + what + ": validator '" + program + "' is not executable"};
  }
  std::vector<std::string> args = {program, "--memory-limit", std::to_string(limits.memory_bytes)};
  if (!model_path.empty()) args.insert(args.end(), {"--model", model_path});
  if (!plugin_path.empty()) args.insert(args.end(), {"--plugin", plugin_path});
  if (allow_kernel_mismatch) args.push_back("--allow-kernel-mismatch");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return {false, "cannot check " + what + ": pipe failed"};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 2);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none, all;
  sigemptyset(&none);
  sigfillset(&all);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &all);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  pid_t pid = -1;
  const int rc = ::posix_spawn(&pid, program.c_str(), &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  ::close(fds[1]);
  if (rc != 0) {
    ::close(fds[0]);
    return {false, "cannot check " + what + ": cannot start validator: " + std::strerror(rc)};
  }

  // Collect the output until EOF or the deadline.
  std::string output;
  bool timed_out = false;
  const auto deadline = std::chrono::steady_clock::now() + limits.timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int n = ::poll(&p, 1, static_cast<int>(left.count()));
    if (n < 0 && errno == EINTR) continue;
    if (n == 0) continue;  // deadline reached; checked at the top
    char buf[4096];
    const ssize_t got = ::read(fds[0], buf, sizeof buf);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;  // EOF: the child closed its output (normally: exited)
    if (output.size() < kMaxOutput) output.append(buf, static_cast<std::size_t>(got));
  }
  ::close(fds[0]);
  int status = 0;
  if (timed_out) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
    return {false, what + ": validator timed out after " + std::to_string(limits.timeout.count()) +
                       " ms (killed)"};
  }
  // EOF came first; the child may still be exiting. Wait for it within the deadline.
  for (;;) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) return {false, what + ": lost the validator process"};
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return {false, what + ": validator timed out after " +
                         std::to_string(limits.timeout.count()) + " ms (killed)"};
    }
    ::usleep(1000);
  }
  output = trim(output);
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    return {false, what + ": validator crashed with signal " + std::to_string(sig) + " (" +
                       strsignal(sig) + ")" + (output.empty() ? "" : ": " + output)};
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return {true, {}};
  if (output.empty()) {
    output = what + ": validator failed with exit code " + std::to_string(WEXITSTATUS(status));
  }
  return {false, output};
}

}  // namespace fsrl
