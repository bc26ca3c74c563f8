#pragma once
// Internal RAII and strict-typing helpers over the HDF5 C API. Every helper names the HDF5
// path in its error messages. Callers hold h5_mutex() for the whole file operation.

#include <hdf5.h>

#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "fsrl/export.h"

namespace fsrl::h5 {

// The one lock of the process's libhdf5 calls (libhdf5 is built without thread safety). Defined
// in the runtime library (h5_lock.cc) and exported from it, so that every copy of these helpers
// (the runtime's, the trainer's) takes the same lock.
FSRL_API std::mutex& h5_mutex();

// Holds the HDF5 lock for one file operation and silences HDF5's own error printing on this
// thread (errors become fsrl::Error messages instead).
class Session {
 public:
  Session() : lock_(h5_mutex()) { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

 private:
  std::lock_guard<std::mutex> lock_;
};

// Writes an HDF5 file so that `path` holds either its old content or the complete new one:
// `fill` writes into a temporary file beside it (under a Session), which is flushed, fsynced
// and renamed over `path`, and the folder fsynced. @throws Error; the temporary file is removed.
void write_atomically(const std::string& path, const std::function<void(hid_t file)>& fill);

// Removes the temporary files write_atomically leaves in `folder` when its process is killed
// mid-write (".NAME.tmp-PID-N"); only for a folder no other process is writing to. Returns how
// many. A missing folder has none.
int remove_stale_temporaries(const std::string& folder);

// Owns one HDF5 identifier and closes it with the right H5*close.
class Id {
 public:
  Id() = default;
  explicit Id(hid_t id) : id_(id) {}
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id(Id&& o) noexcept : id_(o.id_) { o.id_ = H5I_INVALID_HID; }
  Id& operator=(Id&& o) noexcept;
  ~Id() { reset(); }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();

 private:
  hid_t id_ = H5I_INVALID_HID;
};

// Throws Error("<where>: <what>") if id < 0.
Id check(hid_t id, const std::string& where, const std::string& what);
void check_status(herr_t status, const std::string& where, const std::string& what);

// --- writing ---
Id create_group(hid_t parent, const std::string& name);  // without timestamps
void write_string_attr(hid_t obj, const std::string& name, const std::string& value);
void write_i32_attr(hid_t obj, const std::string& name, std::int32_t value);
void write_i64_attr(hid_t obj, const std::string& name, std::int64_t value);
void write_f64_attr(hid_t obj, const std::string& name, double value);
void write_strings(hid_t group, const std::string& name, const std::vector<std::string>& values);
void write_f64(hid_t group, const std::string& name, const std::vector<double>& values,
               const std::vector<hsize_t>& dims);
void write_f32(hid_t group, const std::string& name, const std::vector<float>& values,
               const std::vector<hsize_t>& dims);
void write_i32(hid_t group, const std::string& name, const std::vector<std::int32_t>& values,
               const std::vector<hsize_t>& dims);

// --- strict reading ---
// Names of the links in a group, refusing soft, external and user-defined links.
std::vector<std::string> link_names(hid_t group, const std::string& path);
// Names of the attributes of an object.
std::vector<std::string> attribute_names(hid_t obj, const std::string& path);
// Throws unless the set of names equals `expected` exactly, naming the missing or extra one.
void expect_exactly(const std::vector<std::string>& found, const std::vector<std::string>& expected,
                    const std::string& path, const char* what);

Id open_group(hid_t parent, const std::string& name, const std::string& path);

enum class Scalar { kString, kInt, kFloat };
// The class of an attribute that provenance may hold; throws for anything else.
Scalar attribute_kind(hid_t obj, const std::string& name, const std::string& path);
std::string read_string_attr(hid_t obj, const std::string& name, const std::string& path);
std::int64_t read_int_attr(hid_t obj, const std::string& name, const std::string& path);
double read_f64_attr(hid_t obj, const std::string& name, const std::string& path);

// Datasets: shape is checked against `dims` (0 in `dims` means "any, at most limit rows")
// before anything is allocated; layout must be contiguous or compact with no filters and no
// external storage.
std::vector<hsize_t> dataset_dims(hid_t group, const std::string& name, const std::string& path,
                                  int rank);
std::vector<std::string> read_strings(hid_t group, const std::string& name,
                                      const std::string& path, hsize_t count);
std::vector<double> read_f64(hid_t group, const std::string& name, const std::string& path,
                             const std::vector<hsize_t>& dims);
std::vector<float> read_f32(hid_t group, const std::string& name, const std::string& path,
                            const std::vector<hsize_t>& dims);
std::vector<std::int32_t> read_i32(hid_t group, const std::string& name, const std::string& path,
                                   const std::vector<hsize_t>& dims);

}  // namespace fsrl::h5
