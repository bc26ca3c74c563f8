#include "fsrl/deployer.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/inotify.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <deque>
#include <filesystem>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "fsrl/error.h"
#include "fsrl/signature.h"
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

// What the watcher watches: files arriving (drops), the folder itself going away, and for the
// trusted keys also files leaving. Added with IN_MASK_ADD, since two of the folders may be one
// (inotify keeps one mask per folder); the events tell what happened.
constexpr std::uint32_t kWatchMask = IN_CLOSE_WRITE | IN_MOVED_TO | IN_DELETE_SELF | IN_MOVE_SELF | IN_ONLYDIR | IN_MASK_ADD;
constexpr std::uint32_t kKeysWatchMask = kWatchMask | IN_MOVED_FROM | IN_DELETE;
// How often a folder that went away is looked for.
constexpr int kRewatchMs = 500;

class Deployer::Impl {
 public:
  Impl(const std::string& model_path, DeployerOptions options) : options_(std::move(options)) {
    const DeployOptions deploy = deploy_options();
    UntrustedModel model = stage_model(model_path, deploy);
    const std::string plugin = plugin_for(model.model.basis.kernel);
    std::optional<PublicKey> plugin_signer;
    slot_ = std::make_unique<PolicySlot>(bind_untrusted(model, plugin, deploy, &plugin_signer),
                                         options_.max_readers);
    model_signer_ = model.signer;
    plugin_signer_ = plugin_signer;
    held_ = std::move(model);
    status_.model = model_path;
    status_.plugin = plugin;
    status_.kernel = slot_->current()->plugin().name();
    status_.version = 1;
    log(LogLevel::kInfo, "serving " + shown_text(model_path) + " (kernel '" + shown_text(status_.kernel) + "', version 1)");
    folders_[kModels] = {options_.models_dir, -1, "models"};
    folders_[kPlugins] = {options_.plugins_dir, -1, "plugins"};
    if (options_.deploy.trusted_keys) folders_[kKeys] = {options_.deploy.trusted_keys->folder(), -1, "trusted keys"};
    if (folders_[kModels].dir.empty() && folders_[kPlugins].dir.empty() && folders_[kKeys].dir.empty()) {
      flush_log();
      return;
    }
    watch_fd_ = std::make_unique<Fd>(inotify_init1(IN_CLOEXEC | IN_NONBLOCK));
    if (watch_fd_->get() < 0) throw Error(std::string("cannot watch folders: inotify: ") + std::strerror(errno));
    for (Folder& f : folders_) {
      if (f.dir.empty()) continue;
      f.wd = add_watch(f);
      if (f.wd < 0) throw Error("cannot watch '" + shown_text(f.dir) + "': " + std::strerror(errno));
    }
    int p[2];
    if (::pipe2(p, O_CLOEXEC) != 0) throw Error(std::string("cannot make a pipe: ") + std::strerror(errno));
    stop_read_ = std::make_unique<Fd>(p[0]);
    stop_write_ = std::make_unique<Fd>(p[1]);
    flush_log();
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
    bool ok = false;
    {
      std::lock_guard<std::mutex> serial(deploy_mutex_);
      ok = guarded("model " + path, why, [&] {
        const DeployOptions deploy = deploy_options();
        UntrustedModel model = stage_model(path, deploy);
        const std::string plugin = plugin_for(model.model.basis.kernel);
        std::optional<PublicKey> plugin_signer;
        auto policy = bind_untrusted(model, plugin, deploy, &plugin_signer);
        const std::optional<PublicKey> model_signer = model.signer;
        publish(std::move(policy), std::move(model), path, plugin, "model " + path, model_signer, plugin_signer);
      });
    }
    flush_log();
    return ok;
  }

  // A plugin is bound to the model held (its staged copy), never to what its path holds now.
  bool deploy_plugin(const std::string& path, std::string* why) {
    bool ok = false;
    {
      std::lock_guard<std::mutex> serial(deploy_mutex_);
      ok = guarded("plugin " + path, why, [&] {
        std::string kernel;
        if (!is_plugin_file_name(fs::path(path).filename().string(), &kernel)) {
          throw Error("not a plugin file name (libfsrl_basis_<kernel>.so)");
        }
        const std::string kernel_now = held_.model.basis.kernel;  // held_ changes only under deploy_mutex_
        if (kernel != kernel_now && !options_.deploy.allow_kernel_mismatch) {
          throw Error("kernel '" + kernel + "' is not the deployed model's kernel '" + kernel_now +
                      "' (allow a kernel mismatch to swap it)");
        }
        const DeployOptions deploy = deploy_options();
        if (deploy.trusted_keys && held_.signer && !deploy.trusted_keys->trusts(*held_.signer)) {
          throw Error("the served model was signed by key " + key_prefix(*held_.signer) +
                      ", which is no longer trusted: deploy a model signed by a trusted key first");
        }
        std::optional<PublicKey> plugin_signer;
        auto policy = bind_untrusted(held_, path, deploy, &plugin_signer);
        std::string model_path;
        {
          std::lock_guard<std::mutex> lock(status_mutex_);
          model_path = status_.model;
        }
        publish(std::move(policy), held_, model_path, path, "plugin " + path, held_.signer, plugin_signer);
      });
    }
    flush_log();
    return ok;
  }

 private:
  enum { kModels = 0, kPlugins = 1, kKeys = 2 };
  struct Folder {
    std::string dir;  // empty: not watched
    int wd = -1;      // -1: not watched now (gone)
    const char* what = "";
  };

  // The deploy options with the trusted keys as their folder holds them now: a key removed
  // from it is no longer trusted from the next deploy on, one added is. @throws Error (the
  // folder cannot be read or holds no key: every deploy is refused until it does).
  DeployOptions deploy_options() const {
    DeployOptions o = options_.deploy;
    if (o.trusted_keys) o.trusted_keys = TrustedKeys::load_folder(o.trusted_keys->folder());
    return o;
  }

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

  // Queues a line; flush_log() hands it to the callback with no lock held.
  void log(LogLevel level, std::string line) {
    if (!options_.log) return;
    std::lock_guard<std::mutex> lock(log_mutex_);
    log_queue_.emplace_back(level, std::move(line));
  }

  // Calls the log callback for every queued line, one thread at a time and with no lock of the
  // deployer held, so a callback may call deploy_model() or status(): a line queued meanwhile
  // (by another thread, or by a deploy the callback itself started) is called by the thread
  // that is calling already, in order.
  void flush_log() {
    if (!options_.log) return;
    {
      std::lock_guard<std::mutex> lock(log_mutex_);
      if (log_flushing_) return;
      log_flushing_ = true;
    }
    for (;;) {
      std::pair<LogLevel, std::string> next;
      {
        std::lock_guard<std::mutex> lock(log_mutex_);
        if (log_queue_.empty()) {
          log_flushing_ = false;
          return;
        }
        next = std::move(log_queue_.front());
        log_queue_.pop_front();
      }
      try {
        options_.log(next.first, next.second);
      } catch (...) {
      }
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
               const std::string& plugin, const std::string& what, std::optional<PublicKey> model_signer,
               std::optional<PublicKey> plugin_signer) {
    const std::string kernel = policy->plugin().name();
    const std::uint64_t version = slot_->publish(std::move(policy));
    held_ = std::move(staged);
    model_signer_ = model_signer;
    plugin_signer_ = plugin_signer;
    {
      std::lock_guard<std::mutex> lock(status_mutex_);
      status_.model = model;
      status_.plugin = plugin;
      status_.kernel = kernel;
      status_.version = version;  // with the fields above in one update: a status is consistent
      status_.signer_retired = false;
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

  // The trusted keys folder changed: is what serves still signed by a trusted key? Said once
  // per change of the answer. What serves keeps serving either way (a robot must not stop
  // deciding); deploys check the folder as it is.
  void review_keys() {
    {
      std::lock_guard<std::mutex> serial(deploy_mutex_);
      std::string problem;
      try {
        const auto keys = TrustedKeys::load_folder(folders_[kKeys].dir);
        for (const auto& [signer, what] : {std::pair{model_signer_, "model"}, std::pair{plugin_signer_, "plugin"}}) {
          if (signer && !keys->trusts(*signer) && problem.empty()) {
            problem = std::string("the served ") + what + " was signed by key " + key_prefix(*signer) +
                      ", which is no longer in the trusted keys '" + shown_text(folders_[kKeys].dir) + "'";
          }
        }
      } catch (const std::exception& e) {
        problem = shown_text(e.what());
      }
      std::uint64_t version = 0;
      bool was = false;
      {
        std::lock_guard<std::mutex> lock(status_mutex_);
        was = status_.signer_retired;
        status_.signer_retired = !problem.empty();
        version = status_.version;
      }
      if (!problem.empty() && (!was || problem != last_key_problem_)) {
        log(LogLevel::kError, problem + ": version " + std::to_string(version) +
                                  " keeps serving until a file signed by a trusted key is deployed; every "
                                  "deploy needs a key the folder holds now");
      } else if (problem.empty() && was) {
        log(LogLevel::kInfo, "the served version " + std::to_string(version) + " is signed by trusted keys again");
      }
      last_key_problem_ = problem;
    }
    flush_log();
  }

  bool stopping() const {
    pollfd p{stop_read_->get(), POLLIN, 0};
    return ::poll(&p, 1, 0) > 0;
  }

  // A watched folder went away (removed, or moved: its watch would follow it elsewhere).
  void lost(int wd) {
    if (wd < 0) return;
    bool keys = false;
    for (Folder& f : folders_) {
      if (f.wd != wd) continue;
      f.wd = -1;
      keys = keys || &f == &folders_[kKeys];
      log(LogLevel::kError, std::string("the watched ") + f.what + " folder '" + shown_text(f.dir) +
                                "' was removed or moved away: nothing dropped there is seen until it is "
                                "back (looking for it every " + std::to_string(kRewatchMs) +
                                " ms); still serving version " + std::to_string(slot_->version()));
    }
    inotify_rm_watch(watch_fd_->get(), wd);  // a moved folder's watch would follow it
    flush_log();
    if (keys) review_keys();
  }

  // Watches again each folder that went away and is back.
  void rewatch() {
    for (Folder& f : folders_) {
      if (f.dir.empty() || f.wd >= 0) continue;
      f.wd = add_watch(f);
      if (f.wd < 0) continue;
      log(LogLevel::kInfo, std::string("watching the ") + f.what + " folder '" + shown_text(f.dir) +
                               "' again; files already in it are not deployed (drop them again)");
      flush_log();
      if (&f == &folders_[kKeys]) review_keys();
    }
  }

  int add_watch(const Folder& f) {
    return inotify_add_watch(watch_fd_->get(), f.dir.c_str(), &f == &folders_[kKeys] ? kKeysWatchMask : kWatchMask);
  }

  bool missing() const {
    for (const Folder& f : folders_) {
      if (!f.dir.empty() && f.wd < 0) return true;
    }
    return false;
  }

  // The watcher thread: until the stop pipe becomes readable.
  void watch() {
    alignas(inotify_event) char buf[16 * 1024];
    const bool signed_only = options_.deploy.trusted_keys != nullptr;
    for (;;) {
      pollfd fds[2] = {{watch_fd_->get(), POLLIN, 0}, {stop_read_->get(), POLLIN, 0}};
      if (::poll(fds, 2, missing() ? kRewatchMs : -1) < 0) continue;
      if (fds[1].revents != 0) break;
      rewatch();
      std::vector<std::pair<int, std::string>> pending;
      std::vector<int> gone;
      bool keys_changed = false;
      for (;;) {
        const ssize_t n = ::read(watch_fd_->get(), buf, sizeof buf);
        if (n <= 0) break;  // EAGAIN: drained
        for (ssize_t off = 0; off < n;) {
          const auto* ev = reinterpret_cast<const inotify_event*>(buf + off);
          off += static_cast<ssize_t>(sizeof(inotify_event) + ev->len);
          if (ev->mask & IN_Q_OVERFLOW) {
            log(LogLevel::kWarning, "the folders changed faster than inotify could queue; some drops may be missed");
            keys_changed = signed_only;
          }
          if (ev->mask & (IN_DELETE_SELF | IN_MOVE_SELF | IN_IGNORED)) {
            gone.push_back(ev->wd);
            continue;
          }
          if (ev->len == 0) continue;
          std::string name = ev->name;
          if (name.empty() || name[0] == '.') continue;
          if (ev->wd == folders_[kKeys].wd && fs::path(name).extension() == ".pub") keys_changed = true;
          if (!(ev->mask & (IN_CLOSE_WRITE | IN_MOVED_TO))) continue;  // a file leaving deploys nothing
          // A signature names its artefact: with trusted keys, its arrival deploys the artefact.
          if (signed_only && name.size() > 4 && name.compare(name.size() - 4, 4, ".sig") == 0) {
            name.resize(name.size() - 4);
            std::error_code ec;
            const std::string& dir = ev->wd == folders_[kModels].wd ? options_.models_dir : options_.plugins_dir;
            if (!fs::is_regular_file(fs::path(dir) / name, ec)) continue;
          }
          std::erase(pending, std::pair<int, std::string>(ev->wd, name));
          pending.emplace_back(ev->wd, name);
        }
      }
      flush_log();
      for (const auto& [wd, name] : pending) {
        if (stopping()) break;
        if (wd == folders_[kModels].wd && fs::path(name).extension() == ".h5") {
          deploy_model((fs::path(options_.models_dir) / name).string(), nullptr);
        } else if (wd == folders_[kPlugins].wd && is_plugin_file_name(name)) {
          deploy_plugin((fs::path(options_.plugins_dir) / name).string(), nullptr);
        }
      }
      for (const int wd : gone) lost(wd);
      if (keys_changed) review_keys();
    }
  }

  const DeployerOptions options_;
  std::unique_ptr<PolicySlot> slot_;
  std::mutex deploy_mutex_;          // one deploy at a time; guards held_, the signers, last_key_problem_
  UntrustedModel held_;              // the deployed model and its staged copy
  std::optional<PublicKey> model_signer_, plugin_signer_;  // of what serves, with trusted keys
  std::string last_key_problem_;
  mutable std::mutex status_mutex_;  // guards status_
  DeploymentStatus status_;
  std::mutex log_mutex_;             // guards log_queue_, log_flushing_; never held while calling out
  std::deque<std::pair<LogLevel, std::string>> log_queue_;
  bool log_flushing_ = false;
  std::unique_ptr<Fd> watch_fd_, stop_read_, stop_write_;
  Folder folders_[3];                // models, plugins, trusted keys; the watcher's own after start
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
