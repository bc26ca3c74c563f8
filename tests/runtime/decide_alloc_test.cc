// Proves that a decision allocates nothing and takes no lock: this executable interposes the C
// allocator and pthread_mutex_lock, counting calls made on the current thread while a guard is
// active (Drake's LimitMalloc idea). Controls show that the counters do see allocations and
// locks, so a zero is meaningful.
#include <dlfcn.h>
#include <malloc.h>
#include <pthread.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <mutex>
#include <vector>

#include "fsrl/fsrl.h"
#include "fsrl/model_tools/model_builder.h"
#include "fsrl/model_file.h"
#include "fsrl/policy.h"
#include "test_util.h"

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);
}

namespace {
thread_local bool g_counting = false;
thread_local long g_allocations = 0;
thread_local long g_locks = 0;
void count_allocation() {
  if (g_counting) ++g_allocations;
}
}  // namespace

extern "C" {
void* malloc(size_t n) {
  count_allocation();
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t m) {
  count_allocation();
  return __libc_calloc(n, m);
}
void* realloc(void* p, size_t n) {
  count_allocation();
  return __libc_realloc(p, n);
}
void* aligned_alloc(size_t a, size_t n) {
  count_allocation();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  count_allocation();
  *out = __libc_memalign(a, n);
  return *out ? 0 : 12;
}
void free(void* p) { __libc_free(p); }

int pthread_mutex_lock(pthread_mutex_t* m) {
  using Fn = int (*)(pthread_mutex_t*);
  static Fn real = reinterpret_cast<Fn>(dlsym(RTLD_NEXT, "pthread_mutex_lock"));
  if (g_counting) ++g_locks;
  return real(m);
}
}

namespace fsrl {
namespace {

class Guard {
 public:
  Guard() {
    g_allocations = 0;
    g_locks = 0;
    g_counting = true;
  }
  ~Guard() { g_counting = false; }
};

TEST(DecideAllocTest, CountersSeeAllocationsAndLocks) {
  long allocations, locks;
  {
    Guard g;
    std::vector<int> v(100);
    std::mutex m;
    m.lock();
    m.unlock();
    allocations = g_allocations;
    locks = g_locks;
  }
  EXPECT_GE(allocations, 1);
  EXPECT_GE(locks, 1);
}

// 200 random decisions and one refused state (`bad`, the error path) under the counters: every
// decision as expected, and no allocation or lock among them.
void expect_decisions_allocate_nothing(const Policy& policy, std::vector<double> bad) {
  Workspace ws(policy);
  const std::size_t dims = policy.model().state.size();
  const auto states = random_states(policy.model(), 200, 3);
  long allocations, locks;
  int failures = 0;
  {
    Guard g;
    for (std::size_t r = 0; r < 200; ++r) {
      failures += decide(policy, {states.data() + dims * r, dims}, ws) != DecideStatus::kOk;
    }
    failures += decide(policy, bad, ws) == DecideStatus::kOk;
    allocations = g_allocations;
    locks = g_locks;
  }
  EXPECT_EQ(failures, 0);
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(locks, 0);
}

// Page faults (minor and major) this thread took so far.
long page_faults() {
  rusage u{};
  getrusage(RUSAGE_THREAD, &u);
  return u.ru_minflt + u.ru_majflt;
}

TEST(DecideAllocTest, PageFaultCounterSeesFaults) {
  const long page = sysconf(_SC_PAGESIZE);
  const std::size_t bytes = 64 * static_cast<std::size_t>(page);
  void* m = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(m, MAP_FAILED);
  const long before = page_faults();
  for (std::size_t at = 0; at < bytes; at += static_cast<std::size_t>(page)) static_cast<volatile char*>(m)[at] = 1;
  EXPECT_GE(page_faults() - before, 64);
  munmap(m, bytes);
}

// A policy's data is written when it is made and a workspace's when it is made, so no
// decision, not even the first of a fresh workspace, waits for the kernel to map a page.
void expect_decisions_take_no_page_fault(const Policy& policy) {
#ifdef FSRL_TESTS_UNDER_EMULATOR
  GTEST_SKIP() << "under qemu-user the thread's page faults include the translator's";
#endif
  const std::size_t dims = policy.model().state.size();
  const auto states = random_states(policy.model(), 200, 5);
  Workspace ws(policy);
  const long before = page_faults();
  int failures = 0;
  for (std::size_t r = 0; r < 200; ++r) {
    failures += decide(policy, {states.data() + dims * r, dims}, ws) != DecideStatus::kOk;
  }
  const long faults = page_faults() - before;
  EXPECT_EQ(failures, 0);
  EXPECT_EQ(faults, 0);
}

class DecideAllocKernelTest : public testing::TestWithParam<const char*> {};

TEST_P(DecideAllocKernelTest, DecisionsTakeNoPageFault) {
  expect_decisions_take_no_page_fault(
      *Policy::create(test::valid_model(GetParam()), test::build_plugin(GetParam())));
}

TEST_P(DecideAllocKernelTest, DecideAllocatesNothingAndLocksNothing) {
  const auto policy = Policy::create(test::valid_model(GetParam()), test::build_plugin(GetParam()));
  expect_decisions_allocate_nothing(*policy, {NAN, 0, 0, 0});
}

INSTANTIATE_TEST_SUITE_P(Kernels, DecideAllocKernelTest,
                         testing::Values("gaussian", "gaussian3sigma", "epanechnikov", "cosine",
                                         "triangular"));

// Agents that observe different dimensions (format v2): a view each, the state gathered per view.
TEST(DecideAllocTest, DecideOverSeveralViewsAllocatesNothing) {
  const auto policy = Policy::create(test::own_axis_model("cosine"), test::build_plugin("cosine"));
  ASSERT_EQ(policy->num_views(), 3u);
  expect_decisions_allocate_nothing(*policy, {0, 0, NAN, 0, 0});
}

TEST(DecideAllocTest, CApiDecideAllocatesNothing) {
  test::TempDir dir;
  write_model_file(dir.file("m.h5"), test::valid_model("cosine"));
  char err[256];
  fsrl_policy* p = fsrl_policy_load(dir.file("m.h5").c_str(), nullptr, err, sizeof err);
  ASSERT_NE(p, nullptr) << err;
  fsrl_workspace* w = fsrl_workspace_create(p);
  const double s[] = {100, 5, 5, 0};
  int32_t actions[3];
  long allocations, locks;
  int rc;
  size_t n;
  {
    Guard g;
    rc = fsrl_decide(p, w, s, 4, actions, 3);
    fsrl_workspace_q_values(w, p, 0, &n);
    allocations = g_allocations;
    locks = g_locks;
  }
  EXPECT_EQ(rc, FSRL_OK);
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(locks, 0);
  fsrl_workspace_free(w);
  fsrl_policy_free(p);
}

// The deployer's decision path, through C, while its watcher thread waits on the folders and
// after a deploy published a second version.
TEST(DecideAllocTest, DeployerDecideAllocatesNothing) {
  test::TempDir dir;
  std::filesystem::create_directories(dir.file("models"));
  write_model_file(dir.file("m.h5"), test::valid_model("cosine", 1));
  write_model_file(dir.file("n.h5"), test::valid_model("cosine", 2));
  fsrl_deployer_options o;
  fsrl_deployer_options_init(&o);
  const std::string models = dir.file("models");
  o.models_dir = models.c_str();
  char err[512];
  fsrl_deployer* d = fsrl_deployer_create(dir.file("m.h5").c_str(), &o, err, sizeof err);
  ASSERT_NE(d, nullptr) << err;
  fsrl_reader* r = fsrl_deployer_reader(d, err, sizeof err);
  ASSERT_NE(r, nullptr) << err;
  ASSERT_EQ(fsrl_deployer_deploy(d, dir.file("n.h5").c_str(), err, sizeof err), 1) << err;
  const double s[] = {100, 5, 5, 0}, bad[] = {NAN, 5, 5, 0};
  int32_t actions[3];
  std::uint64_t version = 0;
  long allocations, locks;
  int ok = 0;
  {
    Guard g;
    for (int i = 0; i < 100; ++i) ok += fsrl_deployer_decide(d, r, s, 4, actions, 3, &version) == FSRL_OK;
    ok += fsrl_deployer_decide(d, r, bad, 4, actions, 3, &version) == FSRL_NON_FINITE_STATE;
    allocations = g_allocations;
    locks = g_locks;
  }
  EXPECT_EQ(ok, 101);
  EXPECT_EQ(version, 2u);
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(locks, 0);
  fsrl_reader_free(r);
  fsrl_deployer_free(d);
}

}  // namespace
}  // namespace fsrl
