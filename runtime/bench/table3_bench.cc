// Reproduces the paper's Table 3 on this machine: time per decision and model size for
// C-RL + Gaussian RBF, C-RL + FSBF, D-RL + Gaussian RBF and D-RL + FSBF on the paper's layout
// (15 x 11 x 13 cores x phaseType; 16/15/17 actions, 4080 joint actions), with random weights
// as the paper measures a random policy.
//
// FSBF rows use the runtime's decide() with the 3-sigma Gaussian plugin (as the paper's Table 3).
// Gaussian rows use honest dense baselines built from the same plugin and weights:
//  - "dense": equation 2 as written, all 4290 features (both phaseType copies; the inactive
//    copy is zero) and one Eigen float matrix-vector product over a contiguous column-major
//    [actions x 4290] matrix, then the greedy argmax;
//  - "dense, one phase": a stronger variant that knows phaseType is one-hot and multiplies only
//    the 2145 features of the state's phase with a [actions x 2145] block.
// For reference the runtime's own generic path with the full-support plugin is measured too,
// and, for the finite kernels, a fused reference loop: the same decision over the same fused
// weights with nothing but its arithmetic (the kernel inline, the 27 window products, one
// 27 x 48 accumulation in registers, the greedy actions; no plugin call, no generic window
// code), checked against the runtime's Q-values before it is timed. The ratio runtime /
// reference is what the runtime's generality costs.
//
// Run: build/bin/fsrl_bench_table3   (prints Google Benchmark results, then the table)
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "fsrl/model_tools/model_builder.h"
#include "fsrl/policy.h"
#include "fsrl/q_kernel.h"

namespace {

using fsrl::Decomposition;

constexpr std::size_t kStates = 1024;

struct Setup {
  std::shared_ptr<const fsrl::Policy> policy;
  std::vector<double> states;  // kStates random states
};

Setup& setup(Decomposition d, const std::string& kernel) {
  static std::map<std::pair<int, std::string>, Setup> cache;
  auto& s = cache[{static_cast<int>(d), kernel}];
  if (!s.policy) {
    fsrl::Model m = fsrl::make_paper_model(d, kernel);
    fsrl::randomise_weights(m, 42, 1.0f);
    fsrl::Policy::Options opt;
    opt.verify_golden = false;
    s.policy = fsrl::Policy::create(std::move(m), fsrl::BasisPlugin::find(kernel), opt);
    s.states = fsrl::random_states(s.policy->model(), kStates, 7);
  }
  return s;
}

void BM_RuntimeDecide(benchmark::State& st, Decomposition d, std::string kernel) {
  Setup& s = setup(d, kernel);
  fsrl::Workspace ws(*s.policy);
  std::size_t i = 0;
  for (auto _ : st) {
    const auto status = fsrl::decide(*s.policy, {s.states.data() + 4 * i, 4}, ws);
    benchmark::DoNotOptimize(status);
    benchmark::DoNotOptimize(ws.actions().data());
    i = (i + 1) % kStates;
  }
}

// Dense Gaussian RBF: the full column-major [T x 4290] matrix and, per phase, [T x 2145].
struct Dense {
  Eigen::MatrixXf full;
  std::vector<Eigen::MatrixXf> w;  // one per phase value
  std::vector<std::size_t> offsets, counts;
};

Dense make_dense(const fsrl::Policy& p) {
  const fsrl::Model& m = p.model();
  const std::size_t cells = 15 * 11 * 13, phases = 2, T = p.total_actions();
  Dense d;
  d.full.resize(static_cast<Eigen::Index>(T), static_cast<Eigen::Index>(cells * phases));
  for (std::size_t f = 0; f < cells * phases; ++f) {
    for (std::size_t a = 0; a < T; ++a) {
      d.full(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(f)) =
          p.view(0).weights()[f * p.view(0).row_stride() + a];
    }
  }
  for (std::size_t ph = 0; ph < phases; ++ph) {
    Eigen::MatrixXf w(static_cast<Eigen::Index>(T), static_cast<Eigen::Index>(cells));
    for (std::size_t c = 0; c < cells; ++c) {
      const float* row = p.view(0).weights() + (c * phases + ph) * p.view(0).row_stride();
      for (std::size_t a = 0; a < T; ++a) {
        w(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(c)) = row[a];
      }
    }
    d.w.push_back(std::move(w));
  }
  for (std::size_t k = 0; k < m.agents.size(); ++k) {
    d.offsets.push_back(p.q_offset(k));
    d.counts.push_back(m.agents[k].num_actions());
  }
  return d;
}

void BM_DenseGaussian(benchmark::State& st, Decomposition dec, bool one_phase) {
  Setup& s = setup(dec, "gaussian");
  const Dense dense = make_dense(*s.policy);
  const fsrl::BasisPlugin& plugin = s.policy->plugin();
  const fsrl_basis_shape shape{0.5, 3.0};
  const auto& dims = s.policy->model().state;
  Eigen::VectorXf phi(15 * 11 * 13);
  Eigen::VectorXf phi_full(15 * 11 * 13 * 2);
  Eigen::VectorXf q(static_cast<Eigen::Index>(s.policy->total_actions()));
  double x[39], k[39];
  std::int32_t actions[3];
  std::size_t i = 0;
  for (auto _ : st) {
    const double* state = s.states.data() + 4 * i;
    // 1-D kernels over every core of each continuous dimension, normalised (equation 3).
    std::size_t off = 0;
    double* kd[3];
    for (std::size_t dim = 0; dim < 3; ++dim) {
      const auto& sd = dims[dim];
      const double pos = (state[dim] - sd.min) / sd.spacing();
      for (int c = 0; c < sd.count; ++c) x[off + static_cast<std::size_t>(c)] = pos - c;
      kd[dim] = k + off;
      off += static_cast<std::size_t>(sd.count);
    }
    plugin.evaluate(shape, x, k, off);
    double inv = 1.0;
    for (std::size_t dim = 0, o = 0; dim < 3; o += static_cast<std::size_t>(dims[dim].count), ++dim) {
      double sum = 0;
      for (int c = 0; c < dims[dim].count; ++c) sum += k[o + static_cast<std::size_t>(c)];
      inv /= sum;
    }
    const auto phase = static_cast<std::size_t>(state[3]);
    if (one_phase) {
      // The 2145 products of the state's phase block.
      Eigen::Index f = 0;
      for (int a = 0; a < 15; ++a) {
        for (int b = 0; b < 11; ++b) {
          const double ab = kd[0][a] * kd[1][b] * inv;
          for (int c = 0; c < 13; ++c) phi[f++] = static_cast<float>(ab * kd[2][c]);
        }
      }
      q.noalias() = dense.w[phase] * phi;
    } else {
      // All 4290 features, phaseType the fastest dimension (one-hot: the other copy is zero).
      Eigen::Index f = 0;
      for (int a = 0; a < 15; ++a) {
        for (int b = 0; b < 11; ++b) {
          const double ab = kd[0][a] * kd[1][b] * inv;
          for (int c = 0; c < 13; ++c) {
            const float v = static_cast<float>(ab * kd[2][c]);
            phi_full[f++] = phase == 0 ? v : 0.0f;
            phi_full[f++] = phase == 1 ? v : 0.0f;
          }
        }
      }
      q.noalias() = dense.full * phi_full;
    }
    for (std::size_t ag = 0; ag < dense.offsets.size(); ++ag) {
      Eigen::Index best;
      q.segment(static_cast<Eigen::Index>(dense.offsets[ag]),
                static_cast<Eigen::Index>(dense.counts[ag]))
          .maxCoeff(&best);
      actions[ag] = static_cast<std::int32_t>(best);
    }
    benchmark::DoNotOptimize(actions);
    i = (i + 1) % kStates;
  }
}

// The fused reference loop over the paper's D-RL layout (rho, gamma, phi continuous with
// windows of 3 cores, phaseType discrete and fastest in the feature index; 48 = 16 + 15 + 17
// actions in one fused row). `kernel(x)` is the 1-D kernel at offset x from a core, `radius`
// its support. Built for AVX2 as the runtime's own clone is (where the CPU has it), the kernel
// inlined.
typedef float Float8 __attribute__((vector_size(32)));

struct Reference {
  const fsrl::Policy* policy;
  double radius;
  double min[3], inv_spacing[3];
  int count[3];
  std::size_t stride[4];
};

Reference make_reference(const fsrl::Policy& p, double radius) {
  Reference r{&p, radius, {}, {}, {}, {}};
  const auto& dims = p.model().state;
  for (int d = 0; d < 3; ++d) {
    r.min[d] = dims[static_cast<std::size_t>(d)].min;
    r.inv_spacing[d] = 1.0 / dims[static_cast<std::size_t>(d)].spacing();
    r.count[d] = dims[static_cast<std::size_t>(d)].count;
  }
  r.stride[3] = 1;
  for (int d = 2; d >= 0; --d) {
    r.stride[d] = r.stride[d + 1] * static_cast<std::size_t>(dims[static_cast<std::size_t>(d) + 1].count);
  }
  return r;
}

// One decision: writes q (48 floats) and the three greedy actions.
template <class Kernel>
__attribute__((always_inline)) inline void reference_body(const Reference& r, const double* state, float* q,
                                                          std::int32_t* actions) {
  float k[3][3];
  std::size_t base = static_cast<std::size_t>(state[3]) * r.stride[3];
  double product = 1.0;
  for (int d = 0; d < 3; ++d) {
    const double pos = (std::clamp(state[d], r.min[d], r.min[d] + (r.count[d] - 1) / r.inv_spacing[d]) - r.min[d]) *
                       r.inv_spacing[d];
    int k0 = static_cast<int>(std::floor(pos - r.radius)) + 1;  // the lowest core with pos - k < radius
    k0 = std::clamp(k0, 0, r.count[d] - 3);
    double sum = 0;
    for (int t = 0; t < 3; ++t) {
      const double v = Kernel::at(pos - (k0 + t));
      sum += v;
      k[d][t] = static_cast<float>(v);
    }
    product *= sum;
    base += static_cast<std::size_t>(k0) * r.stride[d];
  }
  const float norm = static_cast<float>(1.0 / product);
  const float* w = r.policy->view(0).weights();
  Float8 acc[6] = {};
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      const float ab = norm * k[0][a] * k[1][b];
      for (int c = 0; c < 3; ++c) {
        const Float8 v = Float8{} + ab * k[2][c];
        const float* row = w + (base + a * r.stride[0] + b * r.stride[1] + c * r.stride[2]) * 48;
        for (int j = 0; j < 6; ++j) {
          Float8 x;
          __builtin_memcpy(&x, row + 8 * j, sizeof x);
          acc[j] += v * x;
        }
      }
    }
  }
  __builtin_memcpy(q, acc, sizeof acc);
  actions[0] = static_cast<std::int32_t>(fsrl::greedy_action(q, 16));
  actions[1] = static_cast<std::int32_t>(fsrl::greedy_action(q + 16, 15));
  actions[2] = static_cast<std::int32_t>(fsrl::greedy_action(q + 31, 17));
}

struct Gaussian3Sigma {  // sigma 0.5: exp(-x^2 / (2 sigma^2)) inside 3 sigma
  static double at(double x) { return std::fabs(x) >= 1.5 ? 0.0 : std::exp(x * x * -2.0); }
};
struct Epanechnikov {  // width 3: 1 - (x / 1.5)^2 inside 1.5
  static double at(double x) {
    const double u = x * (2.0 / 3.0);
    return std::fabs(u) >= 1.0 ? 0.0 : 1.0 - u * u;
  }
};

template <class Kernel>
__attribute__((target("avx2"))) void reference_avx2(const Reference& r, const double* state, float* q,
                                                    std::int32_t* actions) {
  reference_body<Kernel>(r, state, q, actions);
}
template <class Kernel>
void reference_default(const Reference& r, const double* state, float* q, std::int32_t* actions) {
  reference_body<Kernel>(r, state, q, actions);
}
using ReferenceFn = void (*)(const Reference&, const double*, float*, std::int32_t*);
template <class Kernel>
ReferenceFn reference_for_this_cpu() {
  return __builtin_cpu_supports("avx2") ? reference_avx2<Kernel> : reference_default<Kernel>;
}

void BM_FusedReference(benchmark::State& st, std::string kernel) {
  Setup& s = setup(Decomposition::kDecentralized, kernel);
  const Reference r = make_reference(*s.policy, 1.5);
  const ReferenceFn reference_decide =
      kernel == "epanechnikov" ? reference_for_this_cpu<Epanechnikov>() : reference_for_this_cpu<Gaussian3Sigma>();
  // The reference must compute the runtime's decision: the same Q-values (to float rounding).
  fsrl::Workspace ws(*s.policy);
  alignas(32) float q[48];
  std::int32_t actions[3];
  for (std::size_t i = 0; i < kStates; ++i) {
    reference_decide(r, s.states.data() + 4 * i, q, actions);
    fsrl::decide(*s.policy, {s.states.data() + 4 * i, 4}, ws);
    for (std::size_t a = 0; a < 48; ++a) {
      if (std::fabs(q[a] - ws.q_values()[a]) > 1e-4f * (1.0f + std::fabs(q[a]))) {
        st.SkipWithError("the fused reference does not compute the runtime's Q-values");
        return;
      }
    }
  }
  std::size_t i = 0;
  for (auto _ : st) {
    reference_decide(r, s.states.data() + 4 * i, q, actions);
    benchmark::DoNotOptimize(actions);
    benchmark::DoNotOptimize(q);
    i = (i + 1) % kStates;
  }
}

// Collects the median of each benchmark for the summary table.
class MedianCollector : public benchmark::ConsoleReporter {
 public:
  // Colour only on a terminal (a log or a pipe gets plain text).
  MedianCollector() : ConsoleReporter(isatty(1) ? OO_Defaults : OO_Tabular) {}
  std::map<std::string, double> median_ns;
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name == "median") {
        median_ns[r.run_name.function_name] = r.GetAdjustedRealTime();
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

double model_mb(Decomposition d) {
  const fsrl::Model m = fsrl::make_paper_model(d, "gaussian");
  std::size_t bytes = 0;
  for (const auto& a : m.agents) bytes += a.weights.size() * sizeof(float);
  return static_cast<double>(bytes) / 1e6;
}

}  // namespace

int main(int argc, char** argv) {
  const int reps = 7;
  auto reg = [&](const char* name, auto fn) {
    benchmark::RegisterBenchmark(name, fn)
        ->Repetitions(reps)
        ->ReportAggregatesOnly(true)
        ->Unit(benchmark::kNanosecond);
  };
  reg("CRL_Gaussian_dense", [](benchmark::State& s) { BM_DenseGaussian(s, Decomposition::kCentralized, false); });
  reg("CRL_Gaussian_dense_one_phase", [](benchmark::State& s) { BM_DenseGaussian(s, Decomposition::kCentralized, true); });
  reg("CRL_FSBF", [](benchmark::State& s) { BM_RuntimeDecide(s, Decomposition::kCentralized, "gaussian3sigma"); });
  reg("DRL_Gaussian_dense", [](benchmark::State& s) { BM_DenseGaussian(s, Decomposition::kDecentralized, false); });
  reg("DRL_Gaussian_dense_one_phase", [](benchmark::State& s) { BM_DenseGaussian(s, Decomposition::kDecentralized, true); });
  reg("DRL_FSBF", [](benchmark::State& s) { BM_RuntimeDecide(s, Decomposition::kDecentralized, "gaussian3sigma"); });
  reg("DRL_Gaussian_runtime_path", [](benchmark::State& s) { BM_RuntimeDecide(s, Decomposition::kDecentralized, "gaussian"); });
  reg("DRL_FSBF_reference", [](benchmark::State& s) { BM_FusedReference(s, "gaussian3sigma"); });
  reg("DRL_FSBF_epanechnikov_reference", [](benchmark::State& s) { BM_FusedReference(s, "epanechnikov"); });
  for (const char* k : {"epanechnikov", "cosine", "triangular"}) {
    benchmark::RegisterBenchmark((std::string("DRL_FSBF_") + k).c_str(),
                                 [k](benchmark::State& s) { BM_RuntimeDecide(s, Decomposition::kDecentralized, k); })
        ->Repetitions(reps)->ReportAggregatesOnly(true)->Unit(benchmark::kNanosecond);
  }
  benchmark::Initialize(&argc, argv);
  MedianCollector reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  auto& m = reporter.median_ns;
  if (!m.count("CRL_Gaussian_dense") || !m.count("DRL_FSBF")) return 0;  // filtered run
  const double base = m["DRL_FSBF"];
  struct Row {
    const char* setting;
    const char* key;
    double paper_ms;
    Decomposition d;
  };
  const Row rows[] = {{"C-RL + Gaussian RBF", "CRL_Gaussian_dense", 304.72, Decomposition::kCentralized},
                      {"C-RL + FSBF", "CRL_FSBF", 11.57, Decomposition::kCentralized},
                      {"D-RL + Gaussian RBF", "DRL_Gaussian_dense", 4.42, Decomposition::kDecentralized},
                      {"D-RL + FSBF", "DRL_FSBF", 0.17, Decomposition::kDecentralized}};
  std::printf("\nTable 3 (medians of %d repetitions; FSBF = 3-sigma Gaussian; Gaussian RBF = "
              "dense over all 4290 features)\n", reps);
  std::printf("| Setting | Time per decision | Ratio to D-RL + FSBF | Paper (NAO) | Paper ratio | Model size [MB] | Paper size [MB] |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows) {
    const double ns = m[r.key];
    char t[32];
    if (ns >= 1e6) {
      std::snprintf(t, sizeof t, "%.2f ms", ns / 1e6);
    } else if (ns >= 1e3) {
      std::snprintf(t, sizeof t, "%.2f us", ns / 1e3);
    } else {
      std::snprintf(t, sizeof t, "%.0f ns", ns);
    }
    std::printf("| %s | %s | %.0f | %.2f ms | %.0f | %.2f | %s |\n", r.setting, t, ns / base,
                r.paper_ms, r.paper_ms / 0.17, model_mb(r.d),
                r.d == Decomposition::kCentralized ? "70" : "0.82");
  }
  std::printf("\nStronger dense baselines that multiply only the state's phaseType block (median): "
              "C-RL %.2f ms (ratio %.0f), D-RL %.2f us (ratio %.0f)\n",
              m["CRL_Gaussian_dense_one_phase"] / 1e6, m["CRL_Gaussian_dense_one_phase"] / base,
              m["DRL_Gaussian_dense_one_phase"] / 1e3, m["DRL_Gaussian_dense_one_phase"] / base);
  std::printf("Other D-RL kernels through the runtime (median ns): epanechnikov %.0f, cosine %.0f, "
              "triangular %.0f; full Gaussian through the runtime's generic path %.0f\n",
              m["DRL_FSBF_epanechnikov"], m["DRL_FSBF_cosine"], m["DRL_FSBF_triangular"],
              m["DRL_Gaussian_runtime_path"]);
  std::printf("Fused reference loop over the same weights (median ns): 3-sigma %.0f (runtime / reference %.2f), "
              "epanechnikov %.0f (runtime / reference %.2f)\n",
              m["DRL_FSBF_reference"], m["DRL_FSBF"] / m["DRL_FSBF_reference"], m["DRL_FSBF_epanechnikov_reference"],
              m["DRL_FSBF_epanechnikov"] / m["DRL_FSBF_epanechnikov_reference"]);
  return 0;
}
