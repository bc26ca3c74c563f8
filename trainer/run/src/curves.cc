#include "fsrl/run/curves.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "fsrl/error.h"
#include "fsrl/learning/rng.h"
#include "fsrl/h5/h5.h"
#include "fsrl/text.h"

namespace fsrl::trainer {

int Curves::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return static_cast<int>(i);
  }
  return -1;
}

double Curves::trial_mean(std::size_t trial, int c, std::size_t first, std::size_t last) const {
  double s = 0;
  for (std::size_t e = first; e < last; ++e) s += trials[trial][e][static_cast<std::size_t>(c)];
  return s / static_cast<double>(last - first);
}

double Curves::mean(int c, std::size_t first, std::size_t last) const {
  double s = 0;
  for (std::size_t t = 0; t < trials.size(); ++t) s += trial_mean(t, c, first, last);
  return s / static_cast<double>(trials.size());
}

double Curves::standard_error(int c, std::size_t first, std::size_t last) const {
  const std::size_t n = trials.size();
  if (n < 2) return 0;
  const double m = mean(c, first, last);
  double sq = 0;
  for (std::size_t t = 0; t < n; ++t) {
    const double d = trial_mean(t, c, first, last) - m;
    sq += d * d;
  }
  return std::sqrt(sq / static_cast<double>(n - 1) / static_cast<double>(n));
}

void write_curves(const std::string& path, const Curves& c) {
  h5::write_atomically(path, [&](hid_t file) {
    h5::write_string_attr(file, "schema", "fsrl.curves");
    h5::write_i32_attr(file, "schema_version", 2);
    h5::write_string_attr(file, "scenario", c.scenario);
    h5::write_string_attr(file, "kernel", c.kernel);
    h5::write_string_attr(file, "label", c.label);
    h5::write_string_attr(file, "summary", c.summary);
    std::vector<std::string> seeds;
    for (const auto s : c.seeds) seeds.push_back(std::to_string(s));
    h5::write_strings(file, "seeds", seeds);
    h5::write_strings(file, "columns", c.columns);
    if (!c.headline_metrics.empty()) h5::write_strings(file, "headline", c.headline_metrics);
    const std::size_t episodes = c.episodes();
    for (std::size_t col = 0; col < c.columns.size(); ++col) {
      std::vector<double> data;
      for (const auto& t : c.trials) {
        for (const auto& row : t) data.push_back(row[col]);
      }
      h5::write_f64(file, c.columns[col], data, {c.trials.size(), episodes});
    }
    if (!c.random_policy.empty()) {
      if (c.random_policy.size() != c.columns.size()) {
        throw Error(path + ": the random policy's level has " + std::to_string(c.random_policy.size()) +
                    " values for " + std::to_string(c.columns.size()) + " columns");
      }
      h5::write_f64(file, "random_policy", c.random_policy, {c.columns.size()});
      h5::write_i64_attr(file, "random_policy_episodes", c.random_policy_episodes);
    }
  });
}

Curves read_curves(const std::string& path) {
  if (!std::filesystem::exists(path)) throw Error(path + ": no curves file");
  h5::Session session;
  h5::Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!file.valid()) throw Error(path + ": cannot open the curves as HDF5");
  Curves c;
  if (h5::read_string_attr(file.get(), "schema", path) != "fsrl.curves") {
    throw Error(path + ": not an fsrl curves file");
  }
  const std::int64_t version = h5::read_int_attr(file.get(), "schema_version", path);
  if (version != 1 && version != 2) throw Error(path + ": curves version not supported");
  c.scenario = h5::read_string_attr(file.get(), "scenario", path);
  c.kernel = h5::read_string_attr(file.get(), "kernel", path);
  c.label = h5::read_string_attr(file.get(), "label", path);
  if (version >= 2) c.summary = h5::read_string_attr(file.get(), "summary", path);
  const auto cols = h5::dataset_dims(file.get(), "columns", path, 1);
  c.columns = h5::read_strings(file.get(), "columns", path, cols[0]);
  const auto sdims = h5::dataset_dims(file.get(), "seeds", path, 1);
  for (const auto& s : h5::read_strings(file.get(), "seeds", path, sdims[0])) {
    c.seeds.push_back(seed_from_text(s, path + ": /seeds"));
  }
  for (std::size_t col = 0; col < c.columns.size(); ++col) {
    const auto dims = h5::dataset_dims(file.get(), c.columns[col], path, 2);
    const auto data = h5::read_f64(file.get(), c.columns[col], path, dims);
    if (col == 0 && dims[0] != c.seeds.size()) {
      throw Error(path + ": /" + c.columns[col] + ": " + std::to_string(dims[0]) + " trials but " +
                  std::to_string(c.seeds.size()) + " seeds");
    }
    if (col == 0) {
      c.trials.assign(dims[0], std::vector<std::vector<double>>(dims[1], std::vector<double>(c.columns.size())));
    } else if (dims[0] != c.trials.size() || dims[1] != c.episodes()) {
      throw Error(path + ": /" + c.columns[col] + ": shape differs from the other columns");
    }
    for (std::size_t t = 0; t < dims[0]; ++t) {
      for (std::size_t e = 0; e < dims[1]; ++e) c.trials[t][e][col] = data[t * dims[1] + e];
    }
  }
  const auto links = h5::link_names(file.get(), path);
  if (std::find(links.begin(), links.end(), "headline") != links.end()) {
    const auto dims = h5::dataset_dims(file.get(), "headline", path, 1);
    if (dims[0] > c.columns.size()) throw Error(path + ": /headline: more names than columns");
    c.headline_metrics = h5::read_strings(file.get(), "headline", path, dims[0]);
    for (const auto& name : c.headline_metrics) {
      if (c.column(name) < 0) throw Error(path + ": /headline: '" + escape_text(name) + "' is not a column");
    }
  }
  if (version >= 2 && std::find(links.begin(), links.end(), "random_policy") != links.end()) {
    const auto dims = h5::dataset_dims(file.get(), "random_policy", path, 1);
    if (dims[0] != c.columns.size()) {
      throw Error(path + ": /random_policy: " + std::to_string(dims[0]) + " values for " +
                  std::to_string(c.columns.size()) + " columns");
    }
    c.random_policy = h5::read_f64(file.get(), "random_policy", path, dims);
    c.random_policy_episodes = h5::read_int_attr(file.get(), "random_policy_episodes", path);
    if (c.random_policy_episodes < 1) throw Error(path + ": random_policy_episodes must be at least 1");
  }
  return c;
}

}  // namespace fsrl::trainer
