#include "fsrl/model_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <vector>

#include "fsrl/error.h"
#include "fsrl/policy.h"
#include "fsrl/text.h"
#include "fsrl/h5/h5.h"

namespace fsrl {
namespace {

using h5::Id;

const char* kind_name(StateDim::Kind k) {
  return k == StateDim::Kind::kContinuous ? "continuous" : "discrete";
}

// ----------------------------------------------------------------------------------- writing

void write_state(hid_t file, const Model& m) {
  Id g = h5::create_group(file, "state");
  std::vector<std::string> names, units, kinds;
  std::vector<double> mins, maxs;
  std::vector<std::int32_t> counts;
  for (const StateDim& d : m.state) {
    names.push_back(d.name);
    units.push_back(d.unit);
    kinds.push_back(kind_name(d.kind));
    mins.push_back(d.min);
    maxs.push_back(d.max);
    counts.push_back(d.count);
  }
  const hsize_t n = m.state.size();
  h5::write_strings(g.get(), "name", names);
  h5::write_strings(g.get(), "unit", units);
  h5::write_strings(g.get(), "kind", kinds);
  h5::write_f64(g.get(), "min", mins, {n});
  h5::write_f64(g.get(), "max", maxs, {n});
  h5::write_i32(g.get(), "count", counts, {n});
}

void write_basis(hid_t file, const BasisSpec& b) {
  Id g = h5::create_group(file, "basis");
  h5::write_string_attr(g.get(), "kernel", b.kernel);
  h5::write_f64_attr(g.get(), "sigma", b.sigma);
  h5::write_f64_attr(g.get(), "width", b.width);
  h5::write_i32_attr(g.get(), "normalised", b.normalised ? 1 : 0);
}

void write_agents(hid_t file, const Model& m) {
  Id g = h5::create_group(file, "agents");
  const bool v2 = m.schema_version() == 2;
  for (std::size_t k = 0; k < m.agents.size(); ++k) {
    const Agent& a = m.agents[k];
    Id ag = h5::create_group(g.get(), std::to_string(k));
    h5::write_string_attr(ag.get(), "name", a.name);
    h5::write_strings(ag.get(), "outputs", a.outputs);
    h5::write_strings(ag.get(), "output_units", a.output_units);
    h5::write_f64(ag.get(), "action_values", a.action_values, {a.num_actions(), a.num_outputs()});
    if (v2) {
      std::vector<std::string> observed;
      for (std::size_t i : m.observed(k)) observed.push_back(m.state[i].name);
      h5::write_strings(ag.get(), "observes", observed);
    }
    const hsize_t features = m.num_features(k);
    h5::write_f32(ag.get(), "weights", a.weights, {features, a.num_actions()});
  }
}

void write_provenance(hid_t file, const Model& m) {
  Id g = h5::create_group(file, "provenance");
  for (const auto& [key, value] : m.provenance) {
    if (const auto* s = std::get_if<std::string>(&value)) h5::write_string_attr(g.get(), key, *s);
    if (const auto* i = std::get_if<std::int64_t>(&value)) h5::write_i64_attr(g.get(), key, *i);
    if (const auto* d = std::get_if<double>(&value)) h5::write_f64_attr(g.get(), key, *d);
  }
}

void write_golden(hid_t file, const Model& m) {
  Id g = h5::create_group(file, "golden");
  const hsize_t rows = m.golden.count(m.state.size());
  h5::write_f64(g.get(), "states", m.golden.states, {rows, m.state.size()});
  h5::write_f64(g.get(), "q_values", m.golden.q_values, {rows, m.total_actions()});
  h5::write_i32(g.get(), "actions", m.golden.actions, {rows, m.agents.size()});
}

// ----------------------------------------------------------------------------------- reading

std::vector<StateDim> read_state(hid_t file) {
  const std::string p = "/state";
  Id g = h5::open_group(file, "state", "/");
  h5::expect_exactly(h5::link_names(g.get(), p), {"count", "kind", "max", "min", "name", "unit"},
                     p, "dataset");
  h5::expect_exactly(h5::attribute_names(g.get(), p), {}, p, "attribute");
  const hsize_t n = h5::dataset_dims(g.get(), "name", p, 1)[0];
  if (n == 0 || n > kMaxStateDims) {
    throw Error("/state/name: " + std::to_string(n) + " dimensions, expected 1 to " +
                std::to_string(kMaxStateDims));
  }
  const auto names = h5::read_strings(g.get(), "name", p, n);
  const auto units = h5::read_strings(g.get(), "unit", p, n);
  const auto kinds = h5::read_strings(g.get(), "kind", p, n);
  const auto mins = h5::read_f64(g.get(), "min", p, {n});
  const auto maxs = h5::read_f64(g.get(), "max", p, {n});
  const auto counts = h5::read_i32(g.get(), "count", p, {n});
  std::vector<StateDim> dims(static_cast<std::size_t>(n));  // n <= kMaxStateDims
  for (std::size_t i = 0; i < n; ++i) {
    StateDim& d = dims[i];
    d.name = names[i];
    d.unit = units[i];
    if (kinds[i] == "continuous") {
      d.kind = StateDim::Kind::kContinuous;
    } else if (kinds[i] == "discrete") {
      d.kind = StateDim::Kind::kDiscrete;
    } else {
      throw Error("/state/kind[" + std::to_string(i) + "]: '" + kinds[i] +
                  "' is neither 'continuous' nor 'discrete'");
    }
    d.min = mins[i];
    d.max = maxs[i];
    d.count = counts[i];
  }
  return dims;
}

BasisSpec read_basis(hid_t file) {
  const std::string p = "/basis";
  Id g = h5::open_group(file, "basis", "/");
  h5::expect_exactly(h5::link_names(g.get(), p), {}, p, "dataset");
  h5::expect_exactly(h5::attribute_names(g.get(), p), {"kernel", "normalised", "sigma", "width"},
                     p, "attribute");
  BasisSpec b;
  b.kernel = h5::read_string_attr(g.get(), "kernel", p);
  b.sigma = h5::read_f64_attr(g.get(), "sigma", p);
  b.width = h5::read_f64_attr(g.get(), "width", p);
  const std::int64_t normalised = h5::read_int_attr(g.get(), "normalised", p);
  if (normalised != 0 && normalised != 1) {
    throw Error("/basis.normalised: " + std::to_string(normalised) + " is neither 0 nor 1");
  }
  b.normalised = normalised == 1;
  return b;
}

// Version 2's /agents/<k>/observes: names of state dimensions in the state's order; all of them
// read as "every dimension" (Agent::observes empty).
std::vector<std::size_t> read_observes(hid_t agent, const std::string& ap,
                                       const std::vector<StateDim>& state) {
  const std::string p = ap + "/observes";
  const hsize_t n = h5::dataset_dims(agent, "observes", ap, 1)[0];
  if (n == 0 || n > state.size()) {
    throw Error(p + ": " + std::to_string(n) + " names, expected 1 to " +
                std::to_string(state.size()) + " (the state's dimensions)");
  }
  std::vector<std::size_t> observes;
  std::size_t next = 0;  // the first dimension a name may still match
  for (const std::string& name : h5::read_strings(agent, "observes", ap, n)) {
    std::size_t i = next;
    while (i < state.size() && state[i].name != name) ++i;
    if (i == state.size()) {
      bool known = false;
      for (const StateDim& d : state) known = known || d.name == name;
      throw Error(p + "[" + std::to_string(observes.size()) + "]: '" + escape_text(name, 64) +
                  (known ? "' is out of the state's order or listed twice"
                         : "' is not a state dimension"));
    }
    observes.push_back(i);
    next = i + 1;
  }
  if (observes.size() == state.size()) observes.clear();
  return observes;
}

std::vector<Agent> read_agents(hid_t file, const std::vector<StateDim>& state, std::int64_t version) {
  const std::string p = "/agents";
  Id g = h5::open_group(file, "agents", "/");
  h5::expect_exactly(h5::attribute_names(g.get(), p), {}, p, "attribute");
  const auto links = h5::link_names(g.get(), p);
  if (links.empty() || links.size() > kMaxAgents) {
    throw Error(p + ": " + std::to_string(links.size()) + " agents, expected 1 to " +
                std::to_string(kMaxAgents));
  }
  std::vector<std::string> expected;
  for (std::size_t k = 0; k < links.size(); ++k) expected.push_back(std::to_string(k));
  h5::expect_exactly(links, expected, p, "group");

  // Filled in a Model so that each agent's features follow Model::num_features.
  Model layout;
  layout.state = state;
  layout.agents.resize(links.size());
  std::vector<Agent>& agents = layout.agents;
  hsize_t total_weights = 0;  // each term bounded by kMaxWeights before it is added
  for (std::size_t k = 0; k < agents.size(); ++k) {
    const std::string ap = p + "/" + std::to_string(k);
    Id ag = h5::open_group(g.get(), std::to_string(k), p);
    if (version == 1) {
      h5::expect_exactly(h5::link_names(ag.get(), ap),
                         {"action_values", "output_units", "outputs", "weights"}, ap, "dataset");
    } else {
      h5::expect_exactly(h5::link_names(ag.get(), ap),
                         {"action_values", "observes", "output_units", "outputs", "weights"}, ap,
                         "dataset");
    }
    h5::expect_exactly(h5::attribute_names(ag.get(), ap), {"name"}, ap, "attribute");
    Agent& a = agents[k];
    a.name = h5::read_string_attr(ag.get(), "name", ap);
    if (version == 2) a.observes = read_observes(ag.get(), ap, state);
    const hsize_t features = layout.num_features(k);  // at most kMaxFeatures: the state is valid
    const hsize_t outputs = h5::dataset_dims(ag.get(), "outputs", ap, 1)[0];
    if (outputs == 0 || outputs > kMaxStateDims) {
      throw Error(ap + "/outputs: " + std::to_string(outputs) + " outputs, expected 1 to " +
                  std::to_string(kMaxStateDims));
    }
    a.outputs = h5::read_strings(ag.get(), "outputs", ap, outputs);
    a.output_units = h5::read_strings(ag.get(), "output_units", ap, outputs);
    const hsize_t actions = h5::dataset_dims(ag.get(), "action_values", ap, 2)[0];
    if (actions == 0 || actions > kMaxWeights / features) {
      throw Error(ap + "/action_values: " + std::to_string(actions) +
                  " actions, expected 1 to " + std::to_string(kMaxWeights / features) +
                  " for " + std::to_string(features) + " features");
    }
    total_weights += features * actions;
    if (total_weights > kMaxWeights) {
      throw Error(ap + "/weights: all agents together exceed " + std::to_string(kMaxWeights) +
                  " weights");
    }
    a.action_values = h5::read_f64(ag.get(), "action_values", ap, {actions, outputs});
  }
  // What a policy would lay out, before the weights are read: many views of few actions each
  // would pad their rows far beyond the weights themselves.
  check_fused_weight_floats(layout);
  for (std::size_t k = 0; k < agents.size(); ++k) {
    const std::string ap = p + "/" + std::to_string(k);
    Id ag = h5::open_group(g.get(), std::to_string(k), p);
    agents[k].weights = h5::read_f32(ag.get(), "weights", ap,
                                     {layout.num_features(k), agents[k].num_actions()});
  }
  return std::move(layout.agents);
}

std::map<std::string, ProvenanceValue> read_provenance(hid_t file) {
  const std::string p = "/provenance";
  Id g = h5::open_group(file, "provenance", "/");
  h5::expect_exactly(h5::link_names(g.get(), p), {}, p, "dataset");
  std::map<std::string, ProvenanceValue> out;
  for (const std::string& key : h5::attribute_names(g.get(), p)) {
    switch (h5::attribute_kind(g.get(), key, p)) {
      case h5::Scalar::kString: out[key] = h5::read_string_attr(g.get(), key, p); break;
      case h5::Scalar::kInt: out[key] = h5::read_int_attr(g.get(), key, p); break;
      case h5::Scalar::kFloat: out[key] = h5::read_f64_attr(g.get(), key, p); break;
    }
  }
  return out;
}

GoldenExamples read_golden(hid_t file, const Model& m) {
  const std::string p = "/golden";
  Id g = h5::open_group(file, "golden", "/");
  h5::expect_exactly(h5::link_names(g.get(), p), {"actions", "q_values", "states"}, p, "dataset");
  h5::expect_exactly(h5::attribute_names(g.get(), p), {}, p, "attribute");
  const hsize_t rows = h5::dataset_dims(g.get(), "states", p, 2)[0];
  if (rows == 0 || rows > kMaxGolden) {
    throw Error("/golden/states: " + std::to_string(rows) + " examples, expected 1 to " +
                std::to_string(kMaxGolden));
  }
  GoldenExamples ex;
  ex.states = h5::read_f64(g.get(), "states", p, {rows, m.state.size()});
  ex.q_values = h5::read_f64(g.get(), "q_values", p, {rows, m.total_actions()});
  ex.actions = h5::read_i32(g.get(), "actions", p, {rows, m.agents.size()});
  return ex;
}

Model read_open_file(hid_t file) {
  h5::expect_exactly(h5::link_names(file, "/"),
                     {"agents", "basis", "golden", "provenance", "state"}, "/", "group");
  h5::expect_exactly(h5::attribute_names(file, "/"), {"schema", "schema_version"}, "/",
                     "attribute");
  const std::string schema = h5::read_string_attr(file, "schema", "/");
  if (schema != kModelSchemaName) {
    throw Error("/.schema: '" + schema + "' is not '" + kModelSchemaName + "'");
  }
  const std::int64_t version = h5::read_int_attr(file, "schema_version", "/");
  if (version < 1 || version > kModelSchemaVersion) {
    throw Error("/.schema_version: unknown schema version " + std::to_string(version) +
                " (this runtime reads versions 1 to " + std::to_string(kModelSchemaVersion) + ")");
  }
  Model m;
  m.state = read_state(file);
  // The state bounds every allocation that follows: validate it before reading more.
  validate_state_space(m.state);
  m.basis = read_basis(file);
  m.agents = read_agents(file, m.state, version);
  m.provenance = read_provenance(file);
  m.golden = read_golden(file, m);
  m.validate();
  return m;
}

}  // namespace

Model read_model_file(const std::string& path) {
  if (path.find('\0') != std::string::npos) {
    throw Error(escape_text(path) + ": cannot open model file: the path holds a NUL byte");
  }
  // Opened once, without blocking (a FIFO or a device opens at once and is refused by what was
  // opened, not by a path looked at before), read once; nothing renamed in between is read.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
  if (fd < 0) {
    const int err = errno;
    throw Error(path + ": cannot open model file: " + (err == ENOENT ? std::string("no such file") : std::strerror(err)));
  }
  struct Fd {
    int fd;
    ~Fd() { ::close(fd); }
  } opened{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    throw Error(path + ": cannot open model file: not a regular file");
  }
  if (st.st_size == 0) throw Error(path + ": not a model file: the file is empty");
  if (static_cast<std::uint64_t>(st.st_size) > kMaxModelFileBytes) {
    throw Error(path + ": not a model file: " + std::to_string(st.st_size) + " bytes, more than the limit of " +
                std::to_string(kMaxModelFileBytes >> 20) + " MiB");
  }
  // Read into memory from what was opened; libhdf5 reads that image (its core driver), never
  // the path again.
  std::vector<char> image(static_cast<std::size_t>(st.st_size));
  for (std::size_t done = 0; done < image.size();) {
    const ssize_t n = ::pread(fd, image.data() + done, image.size() - done, static_cast<off_t>(done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw Error(path + ": cannot read model file: " + (n < 0 ? std::strerror(errno) : "it shrank while being read"));
    done += static_cast<std::size_t>(n);
  }
  // The superblock's signature, at 0, 512, 1024, 2048 ... (the HDF5 format's user block).
  static constexpr char kSignature[8] = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  bool signed_hdf5 = false;
  for (std::size_t at = 0; !signed_hdf5 && at + sizeof kSignature <= image.size(); at = at == 0 ? 512 : at * 2) {
    signed_hdf5 = std::memcmp(image.data() + at, kSignature, sizeof kSignature) == 0;
  }
  if (!signed_hdf5) throw Error(path + ": not a model file: no HDF5 signature (not HDF5 at all, or truncated)");
  h5::Session session;
  Id fapl(H5Pcreate(H5P_FILE_ACCESS));
  // A model file never needs another file: refuse to follow external links.
  H5Pset_elink_file_cache_size(fapl.get(), 0);
  H5Pset_fapl_core(fapl.get(), 1 << 16, false);  // in memory, never written back
  H5Pset_file_image(fapl.get(), image.data(), image.size());  // libhdf5 copies it
  // The core driver refuses an image under the name of a file that exists: a name that cannot
  // exist (below a file, not a folder); libhdf5 touches no file by it.
  Id file(H5Fopen("/dev/null/fsrl-model-image", H5F_ACC_RDONLY, fapl.get()));
  if (!file.valid()) throw Error(path + ": cannot open as HDF5 (corrupt or truncated file)");
  try {
    return read_open_file(file.get());
  } catch (const Error& e) {
    throw Error(path + ": " + e.what());
  }
}

void write_model_file(const std::string& path, const Model& model) {
  model.validate();
  if (model.golden.states.empty()) {
    throw Error(path + ": /golden/states: a model file needs at least one golden example");
  }
  h5::write_atomically(path, [&](hid_t file) {
    h5::write_string_attr(file, "schema", kModelSchemaName);
    h5::write_i32_attr(file, "schema_version", model.schema_version());
    write_state(file, model);
    write_basis(file, model.basis);
    write_agents(file, model);
    write_provenance(file, model);
    write_golden(file, model);
  });
}

}  // namespace fsrl
