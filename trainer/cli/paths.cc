#include "paths.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sys/wait.h>

namespace fsrl::trainer::cli {
namespace {

namespace fs = std::filesystem;

fs::path program_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path(".") : exe.parent_path();
}

std::string shared_file(const std::string& name, const std::string& source) {
  const fs::path installed = program_dir() / ".." / "share" / "fsrl" / name;
  if (fs::exists(installed)) return fs::weakly_canonical(installed).string();
  return source;
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

std::string scenarios_dir() {
  if (const char* env = std::getenv("FSRL_SCRIPTS")) return env;
  return shared_file("scenarios", FSRL_SOURCE_SCRIPTS);
}

std::string find_scenario(const std::string& given) {
  std::error_code ec;
  if (fs::is_regular_file(given, ec)) return given;
  if (given.empty() || given.find('/') != std::string::npos) return {};
  for (const std::string& name : {given, given + ".lua"}) {
    const fs::path p = fs::path(scenarios_dir()) / name;
    if (fs::is_regular_file(p, ec)) return p.string();
  }
  return {};
}

bool run_plot_script(const std::string& name, const std::vector<std::string>& args) {
  const std::string script = shared_file(name, std::string(FSRL_SOURCE_PLOTS) + "/" + name);
  // Debian's interpreter has python3-matplotlib and python3-h5py; a python3 earlier on PATH
  // (a virtual environment) may not.
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  std::string cmd = python + " " + quote(script);
  for (const auto& arg : args) cmd += " " + quote(arg);
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    std::fprintf(stderr, "warning: no plot (%s exited with %d; needs python3 with matplotlib and h5py)\n",
                 script.c_str(), WIFEXITED(rc) ? WEXITSTATUS(rc) : rc);
    return false;
  }
  return true;
}

bool plot_curves(const std::vector<std::pair<std::string, std::string>>& runs,
                 const std::string& png, const std::string& title) {
  std::vector<std::string> args = {"--title", title, "-o", png};
  for (const auto& [label, path] : runs) args.push_back(label + "=" + path);
  return run_plot_script("plot_curves.py", args);
}

}  // namespace fsrl::trainer::cli
