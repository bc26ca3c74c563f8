#include "fsrl/basis_plugin.h"

#include <dlfcn.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "fsrl/error.h"
#include "fsrl/staged_file.h"
#include "fsrl/text.h"
#include "format.h"
#include "library_folder.h"

namespace fsrl {
namespace {

// Largest finite support radius accepted, in centre spacings: beyond it a "finite" kernel is
// a dense one in disguise and the workspace would be sized absurdly.
constexpr double kMaxFiniteRadius = 64.0;

bool is_kernel_name(const char* s) {
  if (s == nullptr || *s == '\0' || std::strlen(s) > 64) return false;
  for (const char* c = s; *c; ++c) {
    if (!((*c >= 'a' && *c <= 'z') || (*c >= '0' && *c <= '9') || *c == '_')) return false;
  }
  return true;
}


}  // namespace

BasisPlugin::BasisPlugin(void* handle, const fsrl_basis_plugin* api, std::string path)
    : handle_(handle),
      api_(api),
      path_(std::move(path)),
      name_(api->kernel_name),
      version_(api->kernel_version) {}

BasisPlugin::~BasisPlugin() { dlclose(handle_); }

std::shared_ptr<const BasisPlugin> BasisPlugin::load(const std::string& path) {
  return load_as(path, path);
}

std::shared_ptr<const BasisPlugin> BasisPlugin::load_fresh(const std::string& path) {
  return load_staged(*StagedFile::copy(path, kMaxFileBytes));
}

std::shared_ptr<const BasisPlugin> BasisPlugin::load_staged(const StagedFile& file) {
  return load_as(file.copy_path(), file.path());  // the mapping outlives the copy
}

std::shared_ptr<const BasisPlugin> BasisPlugin::load_as(const std::string& file,
                                                        const std::string& path) {
  const std::string where = "basis plugin '" + path + "'";
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) throw Error(where + ": no such file");
  dlerror();
  void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* why = dlerror();
    throw Error(where + ": cannot load shared library: " + (why ? why : "unknown dlopen error"));
  }
  // From here on, every failure must close the handle again.
  auto fail = [&](const std::string& what) -> Error {
    dlclose(handle);
    return Error(where + ": " + what);
  };
  dlerror();
  void* sym = dlsym(handle, FSRL_BASIS_ENTRY_SYMBOL);
  if (sym == nullptr) {
    throw fail(std::string("missing entry symbol '") + FSRL_BASIS_ENTRY_SYMBOL + "'");
  }
  const auto entry = reinterpret_cast<fsrl_basis_entry_fn>(sym);
  const fsrl_basis_plugin* api = entry();
  if (api == nullptr) throw fail("entry symbol returned no descriptor");
  if (api->abi_major != FSRL_BASIS_ABI_MAJOR) {
    throw fail("ABI major version " + std::to_string(api->abi_major) + ", this host needs " +
               std::to_string(FSRL_BASIS_ABI_MAJOR));
  }
  // The frozen 1.0 size, not this host's sizeof: a plugin of any 1.x minor version passes.
  if (api->struct_size < FSRL_BASIS_PLUGIN_SIZE_1_0) {
    throw fail("descriptor struct_size " + std::to_string(api->struct_size) +
               " is smaller than the ABI 1.0 descriptor (" +
               std::to_string(FSRL_BASIS_PLUGIN_SIZE_1_0) + " bytes)");
  }
  if (api->struct_size > 4096) {
    throw fail("descriptor struct_size " + std::to_string(api->struct_size) + " is absurd");
  }
  if (!is_kernel_name(api->kernel_name)) {
    throw fail("kernel_name must be 1 to 64 of [a-z0-9_]");
  }
  if (api->kernel_version == nullptr || std::strlen(api->kernel_version) == 0 ||
      std::strlen(api->kernel_version) > 64) {
    throw fail("kernel_version must be a string of 1 to 64 characters");
  }
  if (api->support_radius == nullptr) throw fail("support_radius function is missing");
  if (api->evaluate == nullptr) throw fail("evaluate function is missing");
  std::shared_ptr<const BasisPlugin> plugin(new BasisPlugin(handle, api, path));
  plugin->validate_shape(fsrl_basis_shape{0.5, 3.0});
  return plugin;
}

double BasisPlugin::support_radius(const fsrl_basis_shape& shape) const {
  return api_->support_radius(&shape);
}

void BasisPlugin::validate_shape(const fsrl_basis_shape& shape) const {
  const std::string where = "basis plugin '" + path_ + "' (kernel '" + name_ + "', sigma " +
                            format_number(shape.sigma) + ", width " + format_number(shape.width) +
                            ")";
  const double r = support_radius(shape);
  if (std::isnan(r) || r <= 0.0 || (std::isfinite(r) && r > kMaxFiniteRadius) ||
      (std::isinf(r) && r < 0.0)) {
    throw Error(where + ": support radius " + format_number(r) +
                " must be positive and at most " + format_number(kMaxFiniteRadius) +
                " centre spacings, or infinite");
  }
  // Sample symmetric points on a grid finer than any kernel detail at this scale, reaching two
  // spacings past the support (or 8 spacings for a full-support kernel).
  const double reach = std::isfinite(r) ? r + 2.0 : 8.0;
  constexpr int kPerSpacing = 64;
  const int n_half = static_cast<int>(std::ceil(reach * kPerSpacing));
  std::vector<double> x, out;
  for (int i = -n_half; i <= n_half; ++i) x.push_back(static_cast<double>(i) / kPerSpacing);
  if (std::isfinite(r)) {
    x.push_back(r);
    x.push_back(-r);
  }
  out.assign(x.size(), NAN);
  if (evaluate(shape, x.data(), out.data(), x.size()) != 0) {
    throw Error(where + ": evaluate() reported failure");
  }
  for (std::size_t i = 0; i < x.size(); ++i) {
    const std::string at = " at x = " + format_number(x[i]);
    if (!std::isfinite(out[i])) throw Error(where + ": non-finite output " + format_number(out[i]) + at);
    if (out[i] < 0.0 || out[i] > 1.0 + 1e-12) {
      throw Error(where + ": output " + format_number(out[i]) + " outside [0, 1]" + at);
    }
    if (std::abs(x[i]) >= r && out[i] != 0.0) {
      throw Error(where + ": output " + format_number(out[i]) +
                  " is not 0 outside its support (radius " + format_number(r) + ")" + at);
    }
  }
  const std::size_t centre = static_cast<std::size_t>(n_half);
  if (std::abs(out[centre] - 1.0) > 1e-12) {
    throw Error(where + ": kernel is not 1 at its centre (k(0) = " + format_number(out[centre]) +
                "); kernels must be normalised to a peak of 1");
  }
  for (int i = 1; i <= n_half; ++i) {
    const double a = out[centre + static_cast<std::size_t>(i)];
    const double b = out[centre - static_cast<std::size_t>(i)];
    if (std::abs(a - b) > 1e-12) {
      throw Error(where + ": kernel is not symmetric at x = +-" +
                  format_number(static_cast<double>(i) / kPerSpacing));
    }
  }
  if (!(out[centre + kPerSpacing / 2] > 0.0)) {
    throw Error(where + ": k(0.5) = 0: the support does not cover the space between centres");
  }
}

std::vector<std::string> BasisPlugin::search_path() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("FSRL_PLUGIN_PATH")) {
    std::string s(env);
    std::size_t start = 0;
    while (start <= s.size()) {
      const std::size_t end = s.find(':', start);
      const std::string dir = s.substr(start, end == std::string::npos ? end : end - start);
      if (!dir.empty()) dirs.push_back(dir);
      if (end == std::string::npos) break;
      start = end + 1;
    }
  }
  const std::string lib = runtime_library_folder();
  if (!lib.empty()) dirs.push_back(lib + "/fsrl/plugins");
  return dirs;
}

std::string BasisPlugin::file_name(const std::string& kernel) {
  return "libfsrl_basis_" + kernel + ".so";
}

std::string BasisPlugin::locate(const std::string& kernel) {
  if (!is_kernel_name(kernel.c_str())) {
    throw Error("basis kernel '" + kernel + "': not a kernel name (1 to 64 of [a-z0-9_])");
  }
  std::string searched;
  for (const std::string& dir : search_path()) {
    const std::filesystem::path candidate = std::filesystem::path(dir) / file_name(kernel);
    std::error_code ec;
    if (std::filesystem::exists(candidate, ec)) return candidate.string();
    searched += (searched.empty() ? "" : ", ") + dir;
  }
  throw Error("basis kernel '" + kernel + "': no " + file_name(kernel) + " in the plugin path (" +
              (searched.empty() ? std::string("empty") : searched) +
              "); set FSRL_PLUGIN_PATH to the folder that holds it");
}

std::shared_ptr<const BasisPlugin> BasisPlugin::find(const std::string& kernel) {
  const std::string path = locate(kernel);
  auto plugin = load(path);
  if (plugin->name() != kernel) {
    throw Error("basis plugin '" + path + "': file is named for kernel '" + kernel +
                "' but declares '" + plugin->name() + "'");
  }
  return plugin;
}

}  // namespace fsrl
