#include "fsrl/isolated_check.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <vector>

#include "fsrl/text.h"
#include "library_folder.h"

extern char** environ;

namespace fsrl {
namespace {

constexpr std::size_t kMaxOutput = 64 * 1024;
constexpr int kVerdictFd = 3;  // the validator's verdict pipe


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
  const std::string what = describe(escape_text(model_path), escape_text(plugin_path));
  const std::string program = validator_path();
  if (::access(program.c_str(), X_OK) != 0) {
    return {false, "cannot check " + what + ": validator '" + escape_text(program) + "' is not executable"};
  }
  // The verdict names this run: a token from the kernel's random source.
  unsigned char raw[16] = {0};
  if (::getentropy(raw, sizeof raw) != 0) return {false, "cannot check " + what + ": no entropy"};
  char token[2 * sizeof raw + 1];
  for (std::size_t i = 0; i < sizeof raw; ++i) std::snprintf(token + 2 * i, 3, "%02x", raw[i]);
  std::vector<std::string> args = {program, "--memory-limit", std::to_string(limits.memory_bytes),
                                   "--verdict-fd", std::to_string(kVerdictFd), "--token", token,
                                   "--max-decision-cost", std::to_string(limits.max_decision_cost)};
  if (!model_path.empty()) args.insert(args.end(), {"--model", model_path});
  if (!plugin_path.empty()) args.insert(args.end(), {"--plugin", plugin_path});
  if (allow_kernel_mismatch) args.push_back("--allow-kernel-mismatch");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  int out[2], verdict[2];
  if (::pipe2(out, O_CLOEXEC) != 0) return {false, "cannot check " + what + ": pipe failed"};
  if (::pipe2(verdict, O_CLOEXEC) != 0) {
    ::close(out[0]);
    ::close(out[1]);
    return {false, "cannot check " + what + ": pipe failed"};
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out[1], 1);
  posix_spawn_file_actions_adddup2(&actions, out[1], 2);
  posix_spawn_file_actions_adddup2(&actions, verdict[1], kVerdictFd);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none, all;
  sigemptyset(&none);
  sigfillset(&all);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &all);
  posix_spawnattr_setpgroup(&attr, 0);  // its own process group: killed as a whole
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETPGROUP);
  pid_t pid = -1;
  const int rc = ::posix_spawn(&pid, program.c_str(), &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  ::close(out[1]);
  ::close(verdict[1]);
  if (rc != 0) {
    ::close(out[0]);
    ::close(verdict[0]);
    return {false, "cannot check " + what + ": cannot start validator: " + std::strerror(rc)};
  }

  // Until the child has exited or the deadline: collect its verdict and (as data) its output.
  // Whatever its process group left behind (a plugin that forked) is killed with it.
  std::string output, said;
  int status = 0;
  bool exited = false;
  const auto deadline = std::chrono::steady_clock::now() + limits.timeout;
  auto drain = [](int fd, std::string& into) {
    char buf[4096];
    for (;;) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 0) <= 0 || !(p.revents & (POLLIN | POLLHUP))) return;
      const ssize_t got = ::read(fd, buf, sizeof buf);
      if (got <= 0) return;
      if (into.size() < kMaxOutput) into.append(buf, static_cast<std::size_t>(got));
    }
  };
  while (!exited && std::chrono::steady_clock::now() < deadline) {
    pollfd p[2] = {{out[0], POLLIN, 0}, {verdict[0], POLLIN, 0}};
    if (::poll(p, 2, 5) < 0 && errno != EINTR) break;
    drain(out[0], output);
    drain(verdict[0], said);
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) exited = true;
    if (r < 0 && errno != EINTR) break;
  }
  ::kill(-pid, SIGKILL);  // the group: the validator if it is still running, and any grandchild
  if (!exited) ::waitpid(pid, &status, 0);
  drain(out[0], output);
  drain(verdict[0], said);
  ::close(out[0]);
  ::close(verdict[0]);
  const std::string printed = output.empty() ? "" : " (it printed: " + escape_text(trim(output), 200) + ")";
  if (!exited) {
    return {false, what + ": validator timed out after " + std::to_string(limits.timeout.count()) +
                       " ms (killed)" + printed};
  }
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    return {false, what + ": validator crashed with signal " + std::to_string(sig) + " (" +
                       strsignal(sig) + ")" + printed};
  }
  // The verdict: one line "ok TOKEN" or "invalid TOKEN MESSAGE", then the exit code that agrees.
  const std::string ok = std::string("ok ") + token + "\n";
  const std::string invalid = std::string("invalid ") + token + " ";
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (said == ok && code == 0) return {true, {}};
  if (said.rfind(invalid, 0) == 0 && code == 1) {
    return {false, escape_text(trim(said.substr(invalid.size())), 4096)};
  }
  return {false, what + ": validator exited with code " + std::to_string(code) +
                     (said.empty() ? " without a verdict" : " with a verdict that is not this run's") +
                     " (refused: only an explicit verdict passes)" + printed};
}

}  // namespace fsrl
