#include "test_util.h"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "fsrl/model_builder.h"

namespace fsrl::test {

TempDir::TempDir() {
  std::random_device rd;
  path_ = std::filesystem::temp_directory_path() /
          ("fsrl-test-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::shared_ptr<const BasisPlugin> build_plugin(const std::string& kernel) {
  return BasisPlugin::load(std::string(FSRL_BUILD_PLUGIN_DIR) + "/" +
                           BasisPlugin::file_name(kernel));
}

std::string test_plugin_path(const std::string& variant) {
  return std::string(FSRL_TEST_PLUGIN_DIR) + "/libbad_" + variant + ".so";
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

}  // namespace fsrl::test
