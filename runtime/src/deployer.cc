#include "fsrl/deployer.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/inotify.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "fsrl/error.h"
#include "fsrl/text.h"

namespace fsrl {
namespace {

namespace fs = std::filesystem;

class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

}  // namespace

bool is_plugin_file_name(const std::string& name, std::string* kernel) {
  constexpr std::string_view prefix = "libfsrl_basis_", suffix = ".so";
  if (name.size() <= prefix.size() + suffix.size() || name.rfind(prefix, 0) != 0 ||
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return false;
  }
  if (kernel) *kernel = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  return true;
}

class Deployer::Impl {
 public:
  Impl(const std::string& model_path, DeployerOptions options) : options_(std::move(options)) {
    UntrustedModel model = stage_model(model_path, options_.deploy);
    const std::string plugin = plugin_for(model.model.basis.kernel);
    slot_ = std::make_unique<PolicySlot>(bind_untrusted(model, plugin, options_.deploy),
                                         options_.max_readers);
    held_ = std::move(model);
    status_.model = model_path;
    status_.plugin = plugin;
    status_.kernel = slot_->current()->plugin().name();
    status_.version = 1;
    log(LogLevel::kInfo, "serving " + shown_text(model_path) + " (kernel '" + shown_text(status_.kernel) + "', version 1)");
    if (options_.models_dir.empty() && options_.plugins_dir.empty()) return;
    watch_fd_ = std::make_unique<Fd>(inotify_init1(IN_CLOEXEC | IN_NONBLOCK));
    if (watch_fd_->get() < 0) throw Error(std::string("cannot watch folders: inotify: ") + std::strerror(errno));
    models_wd_ = add_watch(options_.models_dir);
    plugins_wd_ = add_watch(options_.plugins_dir);
    int p[2];
    if (::pipe2(p, O_CLOEXEC) != 0) throw Error(std::string("cannot make a pipe: ") + std::strerror(errno));
    stop_read_ = std::make_unique<Fd>(p[0]);
    stop_write_ = std::make_unique<Fd>(p[1]);
    watcher_ = std::thread([this] { watch(); });
  }

  ~Impl() {
    if (watcher_.joinable()) {
      const char byte = 1;
      while (::write(stop_write_->get(), &byte, 1) < 0 && errno == EINTR) {
      }
      watcher_.join();
    }
  }

  PolicySlot& slot() { return *slot_; }

  DeploymentStatus status() const {
    std::lock_guard<std::mutex> lock(status_mutex_);
    return status_;
  }

  // A model is staged once: checked and loaded from the same private copy.
  bool deploy_model(const std::string& path, std::string* why) {
    std::lock_guard<std::mutex> serial(deploy_mutex_);
    return guarded("model " + path, why, [&] {
      UntrustedModel model = stage_model(path, options_.deploy);
      const std::string plugin = plugin_for(model.model.basis.kernel);
      auto policy = bind_untrusted(model, plugin, options_.deploy);
      publish(std::move(policy), std::move(model), path, plugin, "model " + path);
    });
  }

  // A plugin is bound to the model held (its staged copy), never to what its path holds now.
  bool deploy_plugin(const std::string& path, std::string* why) {
    std::lock_guard<std::mutex> serial(deploy_mutex_);
    return guarded("plugin " + path, why, [&] {
      std::string kernel;
      if (!is_plugin_file_name(fs::path(path).filename().string(), &kernel)) {
        throw Error("not a plugin file name (libfsrl_basis_<kernel>.so)");
      }
      const std::string kernel_now = held_.model.basis.kernel;  // held_ changes only under deploy_mutex_
      if (kernel != kernel_now && !options_.deploy.allow_kernel_mismatch) {
        throw Error("kernel '" + kernel + "' is not the deployed model's kernel '" + kernel_now +
                    "' (allow a kernel mismatch to swap it)");
      }
      auto policy = bind_untrusted(held_, path, options_.deploy);
      std::string model_path;
      {
        std::lock_guard<std::mutex> lock(status_mutex_);
        model_path = status_.model;
      }
      publish(std::move(policy), held_, model_path, path, "plugin " + path);
    });
  }

 private:
  // Runs one deploy; whatever it throws is a refusal, logged and counted.
  template <typename Deploy>
  bool guarded(const std::string& what, std::string* why_out, Deploy&& deploy) {
    std::string why;
    try {
      deploy();
      return true;
    } catch (const std::exception& e) {
      why = e.what();
    } catch (...) {
      why = "an unknown error";
    }
    try {
      refuse(what, why);
      if (why_out) *why_out = shown_text(why);
    } catch (...) {  // a message that cannot be built must not end the watcher either
    }
    return false;
  }

  int add_watch(const std::string& dir) {
    if (dir.empty()) return -1;
    const int wd = inotify_add_watch(watch_fd_->get(), dir.c_str(), IN_MOVED_TO | IN_CLOSE_WRITE);
    if (wd < 0) throw Error("cannot watch '" + shown_text(dir) + "': " + std::strerror(errno));
    return wd;
  }

  void log(LogLevel level, const std::string& line) const {
    if (!options_.log) return;
    try {
      options_.log(level, line);
    } catch (...) {
    }
  }

  // The dropped plugin for `kernel`, if the plugins folder has one; else "" (installed).
  std::string plugin_for(const std::string& kernel) const {
    if (options_.plugins_dir.empty()) return {};
    const fs::path p = fs::path(options_.plugins_dir) / BasisPlugin::file_name(kernel);
    std::error_code ec;
    return fs::exists(p, ec) ? p.string() : std::string();
  }

  void publish(std::shared_ptr<const Policy> policy, UntrustedModel staged, const std::string& model,
               const std::string& plugin, const std::string& what) {
    const std::string kernel = policy->plugin().name();
    const std::uint64_t version = slot_->publish(std::move(policy));
    held_ = std::move(staged);
    {
      std::lock_guard<std::mutex> lock(status_mutex_);
      status_.model = model;
      status_.plugin = plugin;
      status_.kernel = kernel;
      status_.version = version;  // with the fields above in one update: a status is consistent
      ++status_.accepted;
    }
    log(LogLevel::kInfo, "deployed " + shown_text(what) + " (kernel '" + shown_text(kernel) + "', version " +
                             std::to_string(version) + ")");
  }

  void refuse(const std::string& what, const std::string& why) {
    long refused = 0;
    {
      std::lock_guard<std::mutex> lock(status_mutex_);
      refused = ++status_.refused;
      status_.last_refusal = shown_text(why);
    }
    log(LogLevel::kWarning, "refused " + shown_text(what) + ": " + shown_text(why) + " (refused so far: " +
                                std::to_string(refused) + "; still serving version " +
                                std::to_string(slot_->version()) + ")");
  }

  bool stopping() const {
    pollfd p{stop_read_->get(), POLLIN, 0};
    return ::poll(&p, 1, 0) > 0;
  }

  // The watcher thread: until the stop pipe becomes readable.
  void watch() {
    alignas(inotify_event) char buf[16 * 1024];
    const bool signed_only = options_.deploy.trusted_keys != nullptr;
    for (;;) {
      pollfd fds[2] = {{watch_fd_->get(), POLLIN, 0}, {stop_read_->get(), POLLIN, 0}};
      if (::poll(fds, 2, -1) < 0) continue;
      if (fds[1].revents != 0) break;
      std::vector<std::pair<int, std::string>> pending;
      for (;;) {
        const ssize_t n = ::read(watch_fd_->get(), buf, sizeof buf);
        if (n <= 0) break;  // EAGAIN: drained
        for (ssize_t off = 0; off < n;) {
          const auto* ev = reinterpret_cast<const inotify_event*>(buf + off);
          off += static_cast<ssize_t>(sizeof(inotify_event) + ev->len);
          if (ev->mask & IN_Q_OVERFLOW) {
            log(LogLevel::kWarning, "the folders changed faster than inotify could queue; some drops may be missed");
          }
          if (ev->len == 0) continue;
          std::string name = ev->name;
          if (name.empty() || name[0] == '.') continue;
          // A signature names its artefact: with trusted keys, its arrival deploys the artefact.
          if (signed_only && name.size() > 4 && name.compare(name.size() - 4, 4, ".sig") == 0) {
            name.resize(name.size() - 4);
            std::error_code ec;
            const std::string& dir = ev->wd == models_wd_ ? options_.models_dir : options_.plugins_dir;
            if (!fs::is_regular_file(fs::path(dir) / name, ec)) continue;
          }
          std::erase(pending, std::pair<int, std::string>(ev->wd, name));
          pending.emplace_back(ev->wd, name);
        }
      }
      for (const auto& [wd, name] : pending) {
        if (stopping()) break;
        if (wd == models_wd_ && fs::path(name).extension() == ".h5") {
          deploy_model((fs::path(options_.models_dir) / name).string(), nullptr);
        } else if (wd == plugins_wd_ && is_plugin_file_name(name)) {
          deploy_plugin((fs::path(options_.plugins_dir) / name).string(), nullptr);
        }
      }
    }
  }

  const DeployerOptions options_;
  std::unique_ptr<PolicySlot> slot_;
  std::mutex deploy_mutex_;          // one deploy at a time; guards held_
  UntrustedModel held_;              // the deployed model and its staged copy
  mutable std::mutex status_mutex_;  // guards status_
  DeploymentStatus status_;
  std::unique_ptr<Fd> watch_fd_, stop_read_, stop_write_;
  int models_wd_ = -1, plugins_wd_ = -1;
  std::thread watcher_;
};

Deployer::Deployer(const std::string& model_path, DeployerOptions options)
    : impl_(std::make_unique<Impl>(model_path, std::move(options))) {}
Deployer::~Deployer() = default;
PolicySlot& Deployer::slot() { return impl_->slot(); }
DeploymentStatus Deployer::status() const { return impl_->status(); }
bool Deployer::deploy_model(const std::string& path, std::string* why) {
  return impl_->deploy_model(path, why);
}
bool Deployer::deploy_plugin(const std::string& path, std::string* why) {
  return impl_->deploy_plugin(path, why);
}

}  // namespace fsrl
