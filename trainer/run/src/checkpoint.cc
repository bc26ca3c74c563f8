#include "fsrl/run/checkpoint.h"

#include <filesystem>

#include "fsrl/error.h"
#include "fsrl/learning/rng.h"
#include "fsrl/h5/h5.h"

namespace fsrl::trainer {
namespace {
constexpr const char* kSchema = "fsrl.checkpoint";
constexpr std::int32_t kVersion = 1;
constexpr hsize_t kMaxRows = 10'000'000;
}  // namespace

void write_checkpoint(const std::string& path, const Checkpoint& c) {
  h5::write_atomically(path, [&](hid_t file) {
    h5::write_string_attr(file, "schema", kSchema);
    h5::write_i32_attr(file, "schema_version", kVersion);
    h5::write_string_attr(file, "scenario_hash", c.scenario_hash);
    h5::write_string_attr(file, "plugin_hash", c.plugin_hash);
    h5::write_string_attr(file, "kernel", c.kernel);
    h5::write_string_attr(file, "seed", std::to_string(c.seed));  // all 64 bits
    h5::write_i64_attr(file, "episodes", c.episodes);
    h5::write_i64_attr(file, "next_episode", c.next_episode);
    h5::write_string_attr(file, "rng_start", c.rng_start);
    h5::write_string_attr(file, "rng_explore", c.rng_explore);
    h5::write_f32(file, "weights", c.weights, {c.weights.size()});
    h5::write_strings(file, "columns", c.columns);
    const hsize_t cols = c.columns.size();
    h5::write_f64(file, "curve", c.curve, {cols ? c.curve.size() / cols : 0, cols});
    h5::write_f64(file, "recent", c.recent, {c.recent.size()});
  });
}

Checkpoint read_checkpoint(const std::string& path) {
  if (!std::filesystem::exists(path)) throw Error(path + ": no checkpoint");
  h5::Session session;
  h5::Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!file.valid()) throw Error(path + ": cannot open the checkpoint as HDF5");
  const std::string where = path;
  if (h5::read_string_attr(file.get(), "schema", where) != kSchema) {
    throw Error(path + ": not an fsrl checkpoint");
  }
  if (h5::read_int_attr(file.get(), "schema_version", where) != kVersion) {
    throw Error(path + ": checkpoint version not supported");
  }
  Checkpoint c;
  c.scenario_hash = h5::read_string_attr(file.get(), "scenario_hash", where);
  c.plugin_hash = h5::read_string_attr(file.get(), "plugin_hash", where);
  c.kernel = h5::read_string_attr(file.get(), "kernel", where);
  c.seed = seed_from_text(h5::read_string_attr(file.get(), "seed", where), path + ": seed");
  c.episodes = h5::read_int_attr(file.get(), "episodes", where);
  c.next_episode = h5::read_int_attr(file.get(), "next_episode", where);
  c.rng_start = h5::read_string_attr(file.get(), "rng_start", where);
  c.rng_explore = h5::read_string_attr(file.get(), "rng_explore", where);
  const auto wdims = h5::dataset_dims(file.get(), "weights", where, 1);
  c.weights = h5::read_f32(file.get(), "weights", where, wdims);
  const auto cdims = h5::dataset_dims(file.get(), "columns", where, 1);
  c.columns = h5::read_strings(file.get(), "columns", where, cdims[0]);
  const auto dims = h5::dataset_dims(file.get(), "curve", where, 2);
  if (dims[1] != c.columns.size() || dims[0] > kMaxRows ||
      static_cast<std::int64_t>(dims[0]) != c.next_episode) {
    throw Error(path + ": /curve: shape does not match the columns and episode counter");
  }
  c.curve = h5::read_f64(file.get(), "curve", where, dims);
  const auto rdims = h5::dataset_dims(file.get(), "recent", where, 1);
  c.recent = h5::read_f64(file.get(), "recent", where, rdims);
  return c;
}

}  // namespace fsrl::trainer
