#pragma once
// Shared helpers of the runtime tests: temporary folders, valid models, plugins from the build.

#include <hdf5.h>

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "fsrl/basis_plugin.h"
#include "fsrl/model.h"

namespace fsrl::test {

// A fresh folder under the system temp dir, removed at destruction, or by exit_now() in a
// process that ends without running destructors.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// _exit(code) after removing every TempDir this process still holds: for a death test's child,
// which ends without destructors (else each run leaves its folders behind).
[[noreturn]] void exit_now(int code);

// A plugin built by this project (plugins/), loaded by path.
std::shared_ptr<const BasisPlugin> build_plugin(const std::string& kernel);
// Path of a test plugin variant built from tests/plugins/bad_plugin.c ("good", "nan", ...).
std::string test_plugin_path(const std::string& variant);

// The paper's D-RL layout with random weights and golden examples for `kernel`.
Model valid_model(const std::string& kernel = "epanechnikov", std::uint64_t seed = 7);

// A model format v2 layout: the own-axis Mountain Car's state (x, vx, y, vy) and a discrete
// phase; agent "fx" observes x and vx, "fy" y, vy and the phase, "all" everything; random
// weights and golden examples.
Model own_axis_model(const std::string& kernel = "epanechnikov");

// The "action_index" member of serve's JSON answer for `state` under `m` with its kernel's
// built plugin (the paper's three agents vx, vy, vtheta).
std::string expected_action_index(const Model& m, const std::vector<double>& state);

// Opens an HDF5 file read-write, runs `edit` on it, closes it.
void edit_h5(const std::string& path, const std::function<void(hid_t file)>& edit);
// Edits for edit_h5: each replaces an attribute or a dataset (removing the old one first).
void replace_f64(hid_t parent, const char* name, const std::vector<double>& v,
                 std::vector<hsize_t> dims);
void set_int_attr(hid_t obj, const char* name, std::int64_t value);
void set_string_attr(hid_t obj, const char* name, const std::string& value, bool variable = false);
// A 1-D dataset of fixed-length strings at `path` (from `file`), replaced or read.
void replace_strings(hid_t file, const char* path, const std::vector<std::string>& values);
std::vector<std::string> read_strings(hid_t file, const char* path);

// Runs a shell command; returns its exit status and captures stdout (and stderr if asked).
struct CommandResult {
  int exit_code;
  std::string output;
};
CommandResult run_command(const std::string& command);

// A child process with a pipe to its stdin and its stdout/stderr in files.
class ChildProcess {
 public:
  ChildProcess(const std::vector<std::string>& argv, const std::string& stdout_file,
               const std::string& stderr_file);
  ~ChildProcess();  // closes stdin and waits
  void write_line(const std::string& line);
  void close_stdin();
  int wait();  // exit code (-1 if killed by a signal)
  void kill(int signal);  // sends `signal` to the child (wait() afterwards)
  int signal() const;     // after wait(): the signal that ended it, or 0

 private:
  int stdin_fd_ = -1;
  int pid_ = -1;
  int status_ = -1;
};

// A deployment: a temporary folder with the watched folders models/ and plugins/ in it, and two
// valid cosine models beside them, a.h5 (seed 1) and b.h5 (seed 2), that decide differently.
struct DeploySetup {
  DeploySetup();
  TempDir dir;
  std::filesystem::path models, plugins;
  Model a, b;
};

// `m` with its first two dimensions' names (and units) swapped, the same dimensions in another
// order as a reader by name sees them, and agent 0's action values moved by 1000, so that a
// decision says which of the two models made it. Its golden examples still hold.
Model reordered(Model m);
// A state given by names, in `model`'s order of dimensions.
std::vector<double> by_names(const Model& model, const std::map<std::string, double>& named);

// Moves a copy of `from` into `folder` as `name` atomically (a temporary, then a rename), as a
// deployment should; replaces what is there.
void drop(const std::string& from, const std::filesystem::path& folder, const std::string& name);

// Reads a whole file ("" if missing).
std::string read_file(const std::string& path);
// Polls `path` until `pred(content)` holds or `timeout_ms` passes; returns the last content.
std::string wait_for_file(const std::string& path, const std::function<bool(const std::string&)>& pred,
                          int timeout_ms = 20000);

}  // namespace fsrl::test
