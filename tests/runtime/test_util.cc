#include "test_util.h"

#include "fsrl/model_file.h"
#include "fsrl/policy.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstring>
#include <fstream>
#include <thread>

#include <algorithm>
#include <array>
#include <cstdio>
#include <map>
#include <mutex>
#include <random>
#include <stdexcept>

#include "fsrl/model_tools/model_builder.h"

extern char** environ;

namespace fsrl::test {

namespace {

// The folders of the TempDirs alive in this process and the process that made each, for
// exit_now() (a child forked by a death test inherits its parent's, which it must not remove).
std::mutex live_dirs_mutex;
std::map<std::filesystem::path, pid_t>& live_dirs() {
  static auto* dirs = new std::map<std::filesystem::path, pid_t>;  // never destroyed: exit_now may run late
  return *dirs;
}

}  // namespace

TempDir::TempDir() {
  std::random_device rd;
  path_ = std::filesystem::temp_directory_path() /
          ("fsrl-test-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
  std::filesystem::create_directories(path_);
  const std::lock_guard<std::mutex> lock(live_dirs_mutex);
  live_dirs().emplace(path_, ::getpid());
}

TempDir::~TempDir() {
  {
    const std::lock_guard<std::mutex> lock(live_dirs_mutex);
    live_dirs().erase(path_);
  }
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

void exit_now(int code) {
  {
    const std::lock_guard<std::mutex> lock(live_dirs_mutex);
    for (const auto& [dir, maker] : live_dirs()) {
      std::error_code ec;
      if (maker == ::getpid()) std::filesystem::remove_all(dir, ec);
    }
  }
  _exit(code);
}

std::shared_ptr<const BasisPlugin> build_plugin(const std::string& kernel) {
  return BasisPlugin::load(std::string(FSRL_BUILD_PLUGIN_DIR) + "/" +
                           BasisPlugin::file_name(kernel));
}

std::string test_plugin_path(const std::string& variant) {
  return std::string(FSRL_TEST_PLUGIN_DIR) + "/libbad_" + variant + ".so";
}

namespace {

StateDim continuous_dim(const std::string& name, double lo, double hi, int cores) {
  return {name, "", StateDim::Kind::kContinuous, lo, hi, cores};
}

Agent agent_observing(const std::string& name, std::vector<std::size_t> observes) {
  Agent a;
  a.name = name;
  a.outputs = {name};
  a.output_units = {""};
  a.action_values = {-1, 0, 1};
  a.observes = std::move(observes);
  return a;
}

}  // namespace

Model own_axis_model(const std::string& kernel) {
  Model m;
  m.state = {continuous_dim("x", -1.2, 0.6, 9), continuous_dim("vx", -0.07, 0.07, 6),
             continuous_dim("y", -1.2, 0.6, 9), continuous_dim("vy", -0.07, 0.07, 6),
             StateDim{"phase", "", StateDim::Kind::kDiscrete, 0.0, 1.0, 2}};
  m.basis = BasisSpec{kernel, 0.5, 3.0, true};
  m.agents = {agent_observing("fx", {0, 1}), agent_observing("fy", {2, 3, 4}), agent_observing("all", {})};
  for (std::size_t k = 0; k < m.agents.size(); ++k) {
    m.agents[k].weights.assign(m.num_features(k) * 3, 0.0f);
  }
  randomise_weights(m, 11, 1.0f);
  add_golden_examples(m, build_plugin(kernel), 16, 5);
  return m;
}


Model valid_model(const std::string& kernel, std::uint64_t seed) {
  Model m = make_paper_model(Decomposition::kDecentralized, kernel);
  randomise_weights(m, seed, 1.0f);
  m.provenance["seed"] = static_cast<std::int64_t>(seed);
  add_golden_examples(m, build_plugin(kernel), 8, seed + 1);
  return m;
}

void edit_h5(const std::string& path, const std::function<void(hid_t file)>& edit) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (file < 0) throw std::runtime_error("edit_h5: cannot open " + path);
  edit(file);
  H5Fclose(file);
}

void replace_f64(hid_t parent, const char* name, const std::vector<double>& v,
                 std::vector<hsize_t> dims) {
  H5Ldelete(parent, name, H5P_DEFAULT);
  const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const hid_t set = H5Dcreate2(parent, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT,
                               H5P_DEFAULT);
  H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(set);
  H5Sclose(space);
}

void set_int_attr(hid_t obj, const char* name, std::int64_t value) {
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_INT64, &value);
  H5Aclose(a);
  H5Sclose(space);
}

void replace_strings(hid_t file, const char* path, const std::vector<std::string>& values) {
  if (H5Lexists(file, path, H5P_DEFAULT) > 0) H5Ldelete(file, path, H5P_DEFAULT);
  std::size_t width = 1;
  for (const auto& v : values) width = std::max(width, v.size() + 1);
  std::vector<char> packed(width * values.size(), '\0');
  for (std::size_t i = 0; i < values.size(); ++i) values[i].copy(packed.data() + i * width, values[i].size());
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, width);
  const hsize_t n = values.size();
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  const hid_t set = H5Dcreate2(file, path, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, packed.data());
  H5Dclose(set);
  H5Sclose(space);
  H5Tclose(type);
}

std::vector<std::string> read_strings(hid_t file, const char* path) {
  const hid_t set = H5Dopen2(file, path, H5P_DEFAULT);
  const hid_t type = H5Dget_type(set);
  const std::size_t width = H5Tget_size(type);
  const hid_t space = H5Dget_space(set);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
  std::vector<char> packed(width * n);
  H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, packed.data());
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n; ++i) out.emplace_back(packed.data() + i * width, strnlen(packed.data() + i * width, width));
  H5Sclose(space);
  H5Tclose(type);
  H5Dclose(set);
  return out;
}

void set_string_attr(hid_t obj, const char* name, const std::string& value, bool variable) {
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, variable ? H5T_VARIABLE : value.size() + 1);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  const char* p = value.c_str();
  if (variable) {
    H5Awrite(a, type, &p);
  } else {
    H5Awrite(a, type, p);
  }
  H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
}

CommandResult run_command(const std::string& command) {
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) throw std::runtime_error("popen failed: " + command);
  std::string out;
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int status = ::pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const std::string& stdout_file,
                           const std::string& stderr_file) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[0], 0);
  posix_spawn_file_actions_addopen(&actions, 1, stdout_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> args = argv;
  std::vector<char*> raw;
  for (auto& a : args) raw.push_back(a.data());
  raw.push_back(nullptr);
  pid_t pid;
  const int rc = ::posix_spawn(&pid, raw[0], &actions, nullptr, raw.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[0]);
  if (rc != 0) throw std::runtime_error("posix_spawn failed: " + argv[0]);
  pid_ = pid;
  stdin_fd_ = fds[1];
}

ChildProcess::~ChildProcess() { wait(); }

void ChildProcess::write_line(const std::string& line) {
  const std::string data = line + "\n";
  if (::write(stdin_fd_, data.data(), data.size()) != static_cast<ssize_t>(data.size())) {
    throw std::runtime_error("write to child failed");
  }
}

void ChildProcess::close_stdin() {
  if (stdin_fd_ >= 0) ::close(stdin_fd_);
  stdin_fd_ = -1;
}

int ChildProcess::wait() {
  close_stdin();
  if (pid_ > 0) {
    ::waitpid(pid_, &status_, 0);
    pid_ = -1;
  }
  return WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
}

void ChildProcess::kill(int signal) {
  if (pid_ > 0) ::kill(pid_, signal);
}

int ChildProcess::signal() const { return WIFSIGNALED(status_) ? WTERMSIG(status_) : 0; }

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

std::string wait_for_file(const std::string& path,
                          const std::function<bool(const std::string&)>& pred, int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  std::string content;
  while (std::chrono::steady_clock::now() < deadline) {
    content = read_file(path);
    if (pred(content)) return content;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return content;
}

}  // namespace fsrl::test

namespace fsrl::test {

std::string expected_action_index(const Model& m, const std::vector<double>& state) {
  const auto policy = Policy::create(m, build_plugin(m.basis.kernel));
  Workspace ws(*policy);
  if (decide(*policy, state, ws) != DecideStatus::kOk) return "(the state is refused)";
  return "\"action_index\":{\"vtheta\":" + std::to_string(ws.actions()[2]) +
         ",\"vx\":" + std::to_string(ws.actions()[0]) + ",\"vy\":" + std::to_string(ws.actions()[1]) + "}";
}

DeploySetup::DeploySetup()
    : models(dir.path() / "models"), plugins(dir.path() / "plugins"),
      a(valid_model("cosine", 1)), b(valid_model("cosine", 2)) {
  std::filesystem::create_directories(models);
  std::filesystem::create_directories(plugins);
  write_model_file(dir.file("a.h5"), a);
  write_model_file(dir.file("b.h5"), b);
}

Model reordered(Model m) {
  std::swap(m.state[0].name, m.state[1].name);
  std::swap(m.state[0].unit, m.state[1].unit);
  for (double& v : m.agents[0].action_values) v += 1000.0;
  return m;
}

std::vector<double> by_names(const Model& model, const std::map<std::string, double>& named) {
  std::vector<double> s;
  for (const StateDim& d : model.state) s.push_back(named.at(d.name));
  return s;
}

void drop(const std::string& from, const std::filesystem::path& folder, const std::string& name) {
  const auto part = folder / ("." + name + ".part");
  std::filesystem::copy_file(from, part, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::rename(part, folder / name);
}

}  // namespace fsrl::test
