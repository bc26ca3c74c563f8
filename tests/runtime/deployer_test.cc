// The deployer as a library component (fsrl/deployer.h, and fsrl_deployer_* in fsrl.h): what
// `serve` guarantees, for robot code that embeds the runtime. Drops are deployed while a thread
// decides; bad drops are refused, counted and logged as one clean line; with trusted keys only
// signed files deploy, and a signature arriving after its file deploys it.
#include "fsrl/deployer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include "fsrl/error.h"
#include "fsrl/fsrl.h"
#include "fsrl/model_file.h"
#include "fsrl/signature.h"
#include "test_util.h"

namespace fsrl {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;

std::string built_plugin(const std::string& kernel) {
  return std::string(FSRL_BUILD_PLUGIN_DIR) + "/" + BasisPlugin::file_name(kernel);
}

// Polls until `pred(status)` holds (at most 30 s).
template <typename Pred>
DeploymentStatus wait_status(const Deployer& d, Pred&& pred) {
  DeploymentStatus s = d.status();
  for (int i = 0; i < 600 && !pred(s); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    s = d.status();
  }
  return s;
}

// Collects log lines (called from the watcher thread).
struct Log {
  std::mutex mutex;
  std::vector<std::string> lines;
  std::function<void(LogLevel, const std::string&)> sink() {
    return [this](LogLevel, const std::string& line) {
      std::lock_guard<std::mutex> lock(mutex);
      lines.push_back(line);
    };
  }
  std::string all() {
    std::lock_guard<std::mutex> lock(mutex);
    std::string s;
    for (const auto& l : lines) s += l + "\n";
    return s;
  }
};

TEST(DeployerTest, DeploysDropsWhileAThreadDecidesAndRefusesBadOnes) {
  test::DeploySetup setup;
  const test::TempDir& dir = setup.dir;
  const fs::path &models = setup.models, &plugins = setup.plugins;
  const Model& b = setup.b;
  std::ofstream(dir.file("bad.h5")) << "not an HDF5 file";
  Log log;
  DeployerOptions options;
  options.models_dir = models.string();
  options.plugins_dir = plugins.string();
  options.log = log.sink();
  Deployer deployer(dir.file("a.h5"), options);
  EXPECT_EQ(deployer.status().version, 1u);
  EXPECT_THAT(log.all(), HasSubstr("serving "));

  // A deciding thread for the whole test: every decision succeeds, versions never go back.
  std::atomic<bool> stop{false};
  std::atomic<long> decisions{0}, failures{0}, went_back{0};
  std::thread decider([&] {
    auto reader = deployer.slot().reader();
    const std::vector<double> state = {400, 10, -20, 1};
    std::uint64_t last = 0;
    while (!stop) {
      const DecideStatus st = deployer.slot().decide(reader, state, [&](const Policy&, const Workspace&, std::uint64_t v) {
        if (v < last) ++went_back;
        last = v;
      });
      ++(st == DecideStatus::kOk ? decisions : failures);
    }
  });

  test::drop(dir.file("bad.h5"), models, "bad.h5");
  auto s = wait_status(deployer, [](const DeploymentStatus& x) { return x.refused >= 1; });
  EXPECT_EQ(s.refused, 1);
  EXPECT_EQ(s.version, 1u);
  EXPECT_THAT(s.last_refusal, HasSubstr("not a model file"));
  EXPECT_THAT(s.last_refusal, HasSubstr("bad.h5"));
  EXPECT_THAT(s.last_refusal, Not(HasSubstr(StagedFile::private_folder())));  // named as dropped

  test::drop(dir.file("b.h5"), models, "b.h5");
  s = wait_status(deployer, [](const DeploymentStatus& x) { return x.version >= 2; });
  EXPECT_EQ(s.version, 2u);
  EXPECT_EQ(s.model, (models / "b.h5").string());
  EXPECT_EQ(s.accepted, 1);
  {
    auto reader = deployer.slot().reader();
    std::vector<std::int32_t> got;
    deployer.slot().decide(reader, std::vector<double>{400, 10, -20, 1},
                           [&](const Policy&, const Workspace& ws, std::uint64_t) {
                             got.assign(ws.actions().begin(), ws.actions().end());
                           });
    const auto pb = Policy::create(b, test::build_plugin("cosine"));
    Workspace ws(*pb);
    ASSERT_EQ(decide(*pb, std::vector<double>{400, 10, -20, 1}, ws), DecideStatus::kOk);
    EXPECT_EQ(got, std::vector<std::int32_t>(ws.actions().begin(), ws.actions().end()));
  }

  // A crashing plugin under the model's kernel name: refused; the plugin of another kernel:
  // refused without a mismatch allowed; then the real cosine plugin: version 3.
  test::drop(test::test_plugin_path("crash"), plugins, "libfsrl_basis_cosine.so");
  s = wait_status(deployer, [](const DeploymentStatus& x) { return x.refused >= 2; });
  EXPECT_THAT(s.last_refusal, HasSubstr("validator crashed with signal 11"));
  test::drop(built_plugin("triangular"), plugins, "libfsrl_basis_triangular.so");
  s = wait_status(deployer, [](const DeploymentStatus& x) { return x.refused >= 3; });
  EXPECT_THAT(s.last_refusal, HasSubstr("is not the deployed model's kernel 'cosine'"));
  test::drop(built_plugin("cosine"), plugins, "libfsrl_basis_cosine.so");
  s = wait_status(deployer, [](const DeploymentStatus& x) { return x.version >= 3; });
  EXPECT_EQ(s.version, 3u);
  EXPECT_EQ(s.plugin, (plugins / "libfsrl_basis_cosine.so").string());
  EXPECT_EQ(s.model, (models / "b.h5").string());  // the plugin rebound the model held

  stop = true;
  decider.join();
  EXPECT_GT(decisions.load(), 0);
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(went_back.load(), 0);
  const std::string lines = log.all();
  EXPECT_THAT(lines, HasSubstr("refused model " + (models / "bad.h5").string()));
  EXPECT_THAT(lines, HasSubstr("deployed plugin " + (plugins / "libfsrl_basis_cosine.so").string() +
                               " (kernel 'cosine', version 3)"));
}

TEST(DeployerTest, DirectDeploysReportWhyAndHostileNamesStayOneLine) {
  test::TempDir dir;
  write_model_file(dir.file("a.h5"), test::valid_model("cosine", 1));
  const std::string evil = dir.file("evil\n2026-01-01 [info] deployed\xff.h5");
  std::ofstream(evil) << "junk";
  Log log;
  DeployerOptions options;
  options.log = log.sink();
  Deployer deployer(dir.file("a.h5"), options);
  std::string why;
  EXPECT_FALSE(deployer.deploy_model(evil, &why));
  EXPECT_THAT(why, HasSubstr("evil\\n2026-01-01 [info] deployed\\xff.h5"));
  EXPECT_FALSE(deployer.deploy_plugin(dir.file("a.h5"), &why));
  EXPECT_THAT(why, HasSubstr("not a plugin file name"));
  EXPECT_FALSE(deployer.deploy_model(dir.file("missing.h5"), &why));
  EXPECT_THAT(why, HasSubstr("cannot open"));
  const auto s = deployer.status();
  EXPECT_EQ(s.refused, 3);
  EXPECT_EQ(s.version, 1u);
  for (const std::string& line : log.lines) EXPECT_EQ(line.find('\n'), std::string::npos) << line;
  EXPECT_TRUE(deployer.deploy_model(dir.file("a.h5"), &why));
  EXPECT_EQ(deployer.status().version, 2u);
}

TEST(DeployerTest, ALogCallbackThatThrowsChangesNothing) {
  test::TempDir dir;
  write_model_file(dir.file("a.h5"), test::valid_model("cosine", 1));
  DeployerOptions options;
  options.log = [](LogLevel, const std::string&) { throw std::runtime_error("logger broke"); };
  Deployer deployer(dir.file("a.h5"), options);
  EXPECT_FALSE(deployer.deploy_model(dir.file("missing.h5")));
  EXPECT_TRUE(deployer.deploy_model(dir.file("a.h5")));
  EXPECT_EQ(deployer.status().version, 2u);
}

TEST(DeployerTest, StartingFailsWithTheReason) {
  test::TempDir dir;
  EXPECT_THROW(
      {
        try {
          Deployer d(dir.file("missing.h5"), {});
        } catch (const Error& e) {
          EXPECT_THAT(e.what(), HasSubstr("missing.h5"));
          throw;
        }
      },
      Error);
  write_model_file(dir.file("a.h5"), test::valid_model("cosine", 1));
  DeployerOptions options;
  options.models_dir = dir.file("no-such-folder");
  try {
    Deployer d(dir.file("a.h5"), options);
    ADD_FAILURE() << "an unwatchable folder was accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot watch"));
    EXPECT_THAT(e.what(), HasSubstr("no-such-folder"));
  }
}

// With trusted keys: an unsigned drop is refused, its signature arriving later deploys it.
TEST(DeployerTest, WithTrustedKeysASignatureDeploysItsFile) {
  test::TempDir dir;
  const fs::path models = dir.path() / "models", plugins = dir.path() / "plugins";
  fs::create_directories(models);
  fs::create_directories(plugins);
  fs::create_directories(dir.file("trusted"));
  generate_key_pair(dir.file("lab"));
  fs::copy_file(dir.file("lab.pub"), dir.file("trusted/lab.pub"));
  write_model_file(dir.file("a.h5"), test::valid_model("cosine", 1));
  write_model_file(dir.file("b.h5"), test::valid_model("cosine", 2));
  test::drop(built_plugin("cosine"), plugins, "libfsrl_basis_cosine.so");
  sign_file(dir.file("lab.key"), dir.file("a.h5"));
  sign_file(dir.file("lab.key"), dir.file("b.h5"));
  DeployerOptions options;
  options.models_dir = models.string();
  options.plugins_dir = plugins.string();
  options.deploy.trusted_keys = TrustedKeys::load_folder(dir.file("trusted"));
  try {
    Deployer d(dir.file("a.h5"), options);
    ADD_FAILURE() << "started with an unsigned plugin";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("libfsrl_basis_cosine.so': trusted keys are set"));
  }
  sign_file(dir.file("lab.key"), (plugins / "libfsrl_basis_cosine.so").string());
  Deployer deployer(dir.file("a.h5"), options);
  test::drop(dir.file("b.h5"), models, "b.h5");
  auto s = wait_status(deployer, [](const DeploymentStatus& x) { return x.refused >= 1; });
  EXPECT_THAT(s.last_refusal, HasSubstr("b.h5.sig"));
  EXPECT_EQ(s.version, 1u);
  test::drop(dir.file("b.h5.sig"), models, "b.h5.sig");
  s = wait_status(deployer, [](const DeploymentStatus& x) { return x.version >= 2; });
  EXPECT_EQ(s.version, 2u);
  EXPECT_EQ(s.model, (models / "b.h5").string());
  // A signature for other bytes: the next drop under that name is refused.
  test::drop(dir.file("a.h5"), models, "b.h5");
  s = wait_status(deployer, [](const DeploymentStatus& x) { return x.refused >= 2; });
  EXPECT_THAT(s.last_refusal, HasSubstr("does not match its bytes"));
  EXPECT_EQ(deployer.status().version, 2u);
}

std::size_t count_of(const std::string& s, const std::string& needle) {
  std::size_t n = 0;
  for (auto at = s.find(needle); at != std::string::npos; at = s.find(needle, at + 1)) ++n;
  return n;
}

// Polls until the log holds `text` `times` times (at most 30 s).
std::string wait_log(Log& log, const std::string& text, std::size_t times = 1) {
  std::string all = log.all();
  for (int i = 0; i < 600 && count_of(all, text) < times; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    all = log.all();
  }
  return all;
}

// A key that leaves the trusted folder while serving signs nothing from then on; what it
// signed keeps serving, said loudly, until a file signed by a trusted key is deployed.
TEST(DeployerTest, AKeyRemovedWhileServingSignsNothingMore) {
  test::TempDir dir;
  const fs::path models = dir.path() / "models", trusted = dir.path() / "trusted";
  fs::create_directories(models);
  fs::create_directories(trusted);
  generate_key_pair(dir.file("old"));
  generate_key_pair(dir.file("new"));
  fs::copy_file(dir.file("old.pub"), trusted / "old.pub");
  fs::copy_file(dir.file("new.pub"), trusted / "new.pub");
  const std::string plugin = (dir.path() / "libfsrl_basis_cosine.so").string();
  fs::copy_file(built_plugin("cosine"), plugin);
  sign_file(dir.file("old.key"), plugin);
  for (int seed : {1, 2, 3}) write_model_file(dir.file("m" + std::to_string(seed) + ".h5"), test::valid_model("cosine", seed));
  sign_file(dir.file("old.key"), dir.file("m1.h5"));
  sign_file(dir.file("old.key"), dir.file("m2.h5"));
  sign_file(dir.file("new.key"), dir.file("m3.h5"));
  Log log;
  DeployerOptions options;
  options.models_dir = models.string();
  options.plugins_dir = dir.path().string();  // the signed plugin beside the models
  options.deploy.trusted_keys = TrustedKeys::load_folder(trusted.string());
  options.log = log.sink();
  Deployer deployer(dir.file("m1.h5"), options);
  EXPECT_FALSE(deployer.status().signer_retired);

  fs::remove(trusted / "old.pub");
  EXPECT_THAT(wait_log(log, "no longer in the trusted keys"),
              HasSubstr("the served model was signed by key "));
  DeploymentStatus s = wait_status(deployer, [](const DeploymentStatus& x) { return x.signer_retired; });
  EXPECT_TRUE(s.signer_retired);
  EXPECT_EQ(s.version, 1u);  // it keeps serving
  std::string why;
  EXPECT_FALSE(deployer.deploy_model(dir.file("m2.h5"), &why));  // signed by the key that left
  EXPECT_THAT(why, HasSubstr("which is not in the trusted keys"));
  EXPECT_FALSE(deployer.deploy_plugin(plugin, &why));  // not to a model whose key left
  EXPECT_THAT(why, HasSubstr("the served model was signed by key"));
  // m3's key is trusted, but the plugin it needs was signed by the key that left.
  EXPECT_FALSE(deployer.deploy_model(dir.file("m3.h5"), &why));
  EXPECT_THAT(why, HasSubstr("libfsrl_basis_cosine.so"));
  // The plugin's new signature arrives in the watched folder: the watcher tries to bind the
  // plugin to what serves, whose key left, and refuses; then m3 deploys with it.
  const long refused = deployer.status().refused;
  sign_file(dir.file("new.key"), plugin);
  s = wait_status(deployer, [&](const DeploymentStatus& x) { return x.refused > refused; });
  EXPECT_THAT(s.last_refusal, HasSubstr("the served model was signed by key"));
  EXPECT_TRUE(deployer.deploy_model(dir.file("m3.h5"), &why)) << why;
  s = deployer.status();
  EXPECT_FALSE(s.signer_retired);
  EXPECT_EQ(s.version, 2u);
  // A key added while serving is trusted at the next deploy.
  fs::copy_file(dir.file("old.pub"), trusted / "old.pub");
  sign_file(dir.file("old.key"), dir.file("m2.h5"));
  EXPECT_TRUE(deployer.deploy_model(dir.file("m2.h5"), &why)) << why;
  // An emptied folder trusts nothing: every deploy is refused, what serves keeps serving.
  fs::remove(trusted / "old.pub");
  fs::remove(trusted / "new.pub");
  EXPECT_THAT(wait_log(log, "no *.pub key in it"), HasSubstr("keeps serving until a file signed by a trusted key"));
  EXPECT_FALSE(deployer.deploy_model(dir.file("m3.h5"), &why));
  EXPECT_THAT(why, HasSubstr("no *.pub key in it"));
  EXPECT_EQ(deployer.status().version, 3u);
}

// Ends the process (code 99) if the test is still running after 60 s: a deadlock fails the
// test instead of stopping the suite.
class Watchdog {
 public:
  Watchdog() : thread_([this] {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!wake_.wait_for(lock, std::chrono::seconds(60), [this] { return done_; })) test::exit_now(99);
  }) {}
  ~Watchdog() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }

 private:
  std::mutex mutex_;
  std::condition_variable wake_;
  bool done_ = false;
  std::thread thread_;
};

// The log callback is called with no lock held: one that deploys (here on every refusal, once)
// neither deadlocks nor loses a line, and its deploy's lines follow in order.
TEST(DeployerTest, ALogCallbackMayDeploy) {
  test::TempDir dir;
  write_model_file(dir.file("a.h5"), test::valid_model("cosine", 1));
  write_model_file(dir.file("b.h5"), test::valid_model("cosine", 2));
  Watchdog watchdog;
  Log log;
  Deployer* self = nullptr;
  std::atomic<int> deployed_from_callback{0};
  DeployerOptions options;
  options.log = [&](LogLevel level, const std::string& line) {
    log.sink()(level, line);
    if (self && line.rfind("refused", 0) == 0 && deployed_from_callback++ == 0) {
      EXPECT_TRUE(self->deploy_model(dir.file("b.h5")));
      EXPECT_EQ(self->status().version, 2u);
    }
  };
  Deployer deployer(dir.file("a.h5"), options);
  self = &deployer;
  EXPECT_FALSE(deployer.deploy_model(dir.file("missing.h5")));
  EXPECT_EQ(deployer.status().version, 2u);
  const std::string all = log.all();
  const auto refused = all.find("refused model"), deployed = all.find("deployed model");
  ASSERT_NE(refused, std::string::npos) << all;
  ASSERT_NE(deployed, std::string::npos) << all;
  EXPECT_LT(refused, deployed);
  EXPECT_EQ(deployed_from_callback.load(), 1);
}

// A watched folder that goes away is said loudly and watched again when it is back.
TEST(DeployerTest, AWatchedFolderThatGoesAwayIsSaidAndWatchedAgain) {
  test::DeploySetup setup;
  const test::TempDir& dir = setup.dir;
  const fs::path& models = setup.models;
  Log log;
  DeployerOptions options;
  options.models_dir = models.string();
  options.log = log.sink();
  Deployer deployer(dir.file("a.h5"), options);
  fs::remove_all(models);
  EXPECT_THAT(wait_log(log, "was removed or moved away"),
              HasSubstr("the watched models folder '" + models.string() + "' was removed or moved away"));
  fs::create_directories(models);
  EXPECT_THAT(wait_log(log, "watching the models folder"), HasSubstr("again"));
  test::drop(dir.file("b.h5"), models, "b.h5");
  DeploymentStatus s = wait_status(deployer, [](const DeploymentStatus& x) { return x.version >= 2; });
  EXPECT_EQ(s.version, 2u);
  // Moved away: drops into the moved folder are not taken for drops into the watched path.
  const fs::path moved = dir.path() / "moved";
  fs::rename(models, moved);
  EXPECT_EQ(count_of(wait_log(log, "was removed or moved away", 2), "was removed or moved away"), 2u);
  test::drop(dir.file("a.h5"), moved, "a.h5");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(deployer.status().version, 2u);
  EXPECT_EQ(deployer.status().refused, 0) << deployer.status().last_refusal << "\n" << log.all();
  fs::create_directories(models);
  EXPECT_EQ(count_of(wait_log(log, "watching the models folder", 2), "watching the models folder"), 2u);
  test::drop(dir.file("a.h5"), models, "a2.h5");
  s = wait_status(deployer, [](const DeploymentStatus& x) { return x.version >= 3; });
  EXPECT_EQ(s.version, 3u);
  EXPECT_EQ(s.model, (models / "a2.h5").string());
}

TEST(DeployerCApiTest, ServesDeploysAndReportsThroughC) {
  test::TempDir dir;
  fs::create_directories(dir.file("models"));
  write_model_file(dir.file("a.h5"), test::valid_model("cosine", 1));
  write_model_file(dir.file("b.h5"), test::valid_model("cosine", 2));
  fsrl_deployer_options o;
  fsrl_deployer_options_init(&o);
  EXPECT_EQ(o.max_readers, 4u);
  EXPECT_EQ(o.check_timeout_ms, 10000);
  char err[1024];
  o.struct_size = sizeof o - 8;
  EXPECT_EQ(fsrl_deployer_create(dir.file("a.h5").c_str(), &o, err, sizeof err), nullptr);
  EXPECT_THAT(err, HasSubstr("struct_size"));
  fsrl_deployer_options_init(&o);
  EXPECT_EQ(fsrl_deployer_create(dir.file("missing.h5").c_str(), &o, err, sizeof err), nullptr);
  EXPECT_THAT(err, HasSubstr("missing.h5"));
  EXPECT_EQ(fsrl_deployer_create(nullptr, &o, err, sizeof err), nullptr);

  static std::atomic<int> lines{0};
  const std::string models = dir.file("models");
  o.models_dir = models.c_str();
  o.max_readers = 1;
  o.log = [](void* user, int level, const char* line) {
    EXPECT_EQ(user, &lines);
    EXPECT_GE(level, FSRL_LOG_INFO);
    EXPECT_NE(line, nullptr);
    ++lines;
  };
  o.log_user = &lines;
  fsrl_deployer* d = fsrl_deployer_create(dir.file("a.h5").c_str(), &o, err, sizeof err);
  ASSERT_NE(d, nullptr) << err;
  fsrl_reader* r = fsrl_deployer_reader(d, err, sizeof err);
  ASSERT_NE(r, nullptr) << err;
  EXPECT_EQ(fsrl_deployer_reader(d, err, sizeof err), nullptr);  // max_readers = 1
  EXPECT_THAT(err, HasSubstr("reader"));

  const double state[] = {400, 10, -20, 1};
  int32_t actions[3];
  std::uint64_t version = 0;
  ASSERT_EQ(fsrl_deployer_decide(d, r, state, 4, actions, 3, &version), FSRL_OK);
  EXPECT_EQ(version, 1u);
  EXPECT_EQ(fsrl_deployer_decide(d, r, state, 4, actions, 2, &version), FSRL_WRONG_AGENT_COUNT);
  EXPECT_EQ(fsrl_deployer_decide(d, r, state, 3, actions, 3, &version), FSRL_WRONG_STATE_SIZE);
  const double nan_state[] = {std::nan(""), 10, -20, 1};
  EXPECT_EQ(fsrl_deployer_decide(d, r, nan_state, 4, actions, 3, &version), FSRL_NON_FINITE_STATE);
  EXPECT_EQ(fsrl_deployer_decide(d, nullptr, state, 4, actions, 3, &version), FSRL_INVALID_ARGUMENT);

  EXPECT_EQ(fsrl_deployer_deploy(d, dir.file("missing.h5").c_str(), err, sizeof err), 0);
  EXPECT_THAT(err, HasSubstr("missing.h5"));
  EXPECT_EQ(fsrl_deployer_deploy(d, dir.file("b.h5").c_str(), err, sizeof err), 1) << err;
  ASSERT_EQ(fsrl_deployer_decide(d, r, state, 4, actions, 3, &version), FSRL_OK);
  EXPECT_EQ(version, 2u);
  // A drop into the watched folder, seen through the C status.
  fs::copy_file(dir.file("a.h5"), dir.file("models/.a.part"));
  fs::rename(dir.file("models/.a.part"), dir.file("models/a.h5"));
  fsrl_deployment_status st{};
  for (int i = 0; i < 600 && st.version < 3; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    fsrl_deployer_status(d, &st, err, sizeof err);
  }
  EXPECT_EQ(st.version, 3u);
  EXPECT_EQ(st.accepted, 2);
  EXPECT_EQ(st.refused, 1);
  EXPECT_THAT(err, HasSubstr("missing.h5"));
  EXPECT_GE(lines.load(), 4);  // serving, refused, deployed, deployed
  fsrl_reader_free(r);
  fsrl_deployer_free(d);
}

// The C callback may call fsrl_deployer_deploy (it used to deadlock on the deploy lock).
TEST(DeployerCApiTest, ALogCallbackMayDeploy) {
  Watchdog watchdog;
  test::TempDir dir;
  write_model_file(dir.file("a.h5"), test::valid_model("cosine", 1));
  write_model_file(dir.file("b.h5"), test::valid_model("cosine", 2));
  struct Context {
    fsrl_deployer* deployer = nullptr;
    std::string next;
    int result = -1;
  } context;
  context.next = dir.file("b.h5");
  fsrl_deployer_options o;
  fsrl_deployer_options_init(&o);
  o.log = [](void* user, int, const char* line) {
    auto* c = static_cast<Context*>(user);
    if (c->deployer && c->result < 0 && std::string(line).rfind("refused", 0) == 0) {
      char err[512];
      c->result = fsrl_deployer_deploy(c->deployer, c->next.c_str(), err, sizeof err);
    }
  };
  o.log_user = &context;
  char err[1024];
  context.deployer = fsrl_deployer_create(dir.file("a.h5").c_str(), &o, err, sizeof err);
  ASSERT_NE(context.deployer, nullptr) << err;
  EXPECT_EQ(fsrl_deployer_deploy(context.deployer, dir.file("missing.h5").c_str(), err, sizeof err), 0);
  EXPECT_EQ(context.result, 1);
  fsrl_deployment_status st{};
  fsrl_deployer_status(context.deployer, &st, err, sizeof err);
  EXPECT_EQ(st.version, 2u);
  fsrl_deployer_free(context.deployer);
}

TEST(DeployerCApiTest, SignedLoad) {
  test::TempDir dir;
  char err[1024];
  fs::create_directories(dir.file("trusted"));
  generate_key_pair(dir.file("lab"));
  fs::copy_file(dir.file("lab.pub"), dir.file("trusted/lab.pub"));
  write_model_file(dir.file("a.h5"), test::valid_model("cosine", 1));
  EXPECT_EQ(fsrl_policy_load_signed(dir.file("a.h5").c_str(), dir.file("trusted").c_str(), err, sizeof err), nullptr);
  EXPECT_THAT(err, HasSubstr("a.h5.sig"));
  EXPECT_EQ(fsrl_policy_load_signed(dir.file("a.h5").c_str(), nullptr, err, sizeof err), nullptr);
  EXPECT_THAT(err, HasSubstr("NULL"));
  sign_file(dir.file("lab.key"), dir.file("a.h5"));
  EXPECT_EQ(fsrl_policy_load_signed(dir.file("a.h5").c_str(), dir.file("trusted").c_str(), err, sizeof err), nullptr);
  EXPECT_THAT(err, HasSubstr("libfsrl_basis_cosine.so': trusted keys are set"));
}

}  // namespace
}  // namespace fsrl
