#include "fsrl/h5/h5.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <limits>

#include "fsrl/error.h"
#include "fsrl/model.h"

namespace fsrl::h5 {

Id& Id::operator=(Id&& o) noexcept {
  if (this != &o) {
    reset();
    id_ = o.id_;
    o.id_ = H5I_INVALID_HID;
  }
  return *this;
}

void Id::reset() {
  if (id_ < 0) return;
  switch (H5Iget_type(id_)) {
    case H5I_FILE: H5Fclose(id_); break;
    case H5I_GROUP: H5Gclose(id_); break;
    case H5I_DATASET: H5Dclose(id_); break;
    case H5I_ATTR: H5Aclose(id_); break;
    case H5I_DATATYPE: H5Tclose(id_); break;
    case H5I_DATASPACE: H5Sclose(id_); break;
    case H5I_GENPROP_LST: H5Pclose(id_); break;
    default: break;
  }
  id_ = H5I_INVALID_HID;
}

Id check(hid_t id, const std::string& where, const std::string& what) {
  if (id < 0) throw Error(where + ": " + what);
  return Id(id);
}

void check_status(herr_t status, const std::string& where, const std::string& what) {
  if (status < 0) throw Error(where + ": " + what);
}

namespace {

constexpr std::size_t kMaxLinks = 4096;
constexpr std::size_t kMaxTextAttr = 65536;

Id string_type(std::size_t len) {
  Id t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t.get(), std::max<std::size_t>(len + 1, 1));
  H5Tset_strpad(t.get(), H5T_STR_NULLTERM);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

void write_attr(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type,
                const void* data) {
  Id space(H5Screate(H5S_SCALAR));
  Id attr = check(H5Acreate2(obj, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                  name, "cannot create attribute");
  check_status(H5Awrite(attr.get(), mem_type, data), name, "cannot write attribute");
}

// `count` values in memory must fill the shape exactly (HDF5 would read past a shorter buffer).
void write_dataset(hid_t group, const std::string& name, hid_t file_type, hid_t mem_type,
                   const void* data, std::size_t count, const std::vector<hsize_t>& dims) {
  hsize_t cells = 1;
  for (const hsize_t d : dims) cells *= d;
  if (cells != count) {
    throw Error(name + ": cannot write " + std::to_string(count) + " values as " +
                std::to_string(cells) + " (the shape they were given)");
  }
  Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
  // No timestamps in object headers: the same model gives the same bytes.
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE));
  H5Pset_obj_track_times(dcpl.get(), 0);
  Id set = check(H5Dcreate2(group, name.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(),
                            H5P_DEFAULT),
                 name, "cannot create dataset");
  check_status(H5Dwrite(set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), name,
               "cannot write dataset");
}

std::string join(const std::string& path, const std::string& name) {
  return path == "/" ? "/" + name : path + "/" + name;
}

struct LinkCollector {
  std::vector<std::string> names;
  std::string bad;
};

herr_t collect_link(hid_t, const char* name, const H5L_info_t* info, void* data) {
  auto* c = static_cast<LinkCollector*>(data);
  if (info->type != H5L_TYPE_HARD) {
    c->bad = std::string(name) + (info->type == H5L_TYPE_SOFT       ? "' is a soft link"
                                  : info->type == H5L_TYPE_EXTERNAL ? "' is an external link"
                                                                    : "' is a user-defined link");
    return 1;
  }
  if (c->names.size() >= kMaxLinks) {
    c->bad = std::string(name) + "' exceeds " + std::to_string(kMaxLinks) + " links";
    return 1;
  }
  c->names.emplace_back(name);
  return 0;
}

herr_t collect_attr(hid_t, const char* name, const H5A_info_t*, void* data) {
  auto* names = static_cast<std::vector<std::string>*>(data);
  if (names->size() >= kMaxLinks) return 1;
  names->emplace_back(name);
  return 0;
}

Id open_attr(hid_t obj, const std::string& name, const std::string& path) {
  const std::string where = path + "." + name;
  if (H5Aexists(obj, name.c_str()) <= 0) throw Error(where + ": missing attribute");
  Id attr = check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), where, "cannot open attribute");
  Id space = check(H5Aget_space(attr.get()), where, "cannot read dataspace");
  if (H5Sget_simple_extent_type(space.get()) != H5S_SCALAR) {
    throw Error(where + ": attribute must be a scalar");
  }
  return attr;
}

// Opens a dataset and checks that it is plainly stored: contiguous or compact, no filters, no
// external files, no virtual mapping.
Id open_dataset(hid_t group, const std::string& name, const std::string& path) {
  const std::string where = join(path, name);
  if (H5Lexists(group, name.c_str(), H5P_DEFAULT) <= 0) throw Error(where + ": missing dataset");
  H5O_info_t info;
  check_status(H5Oget_info_by_name2(group, name.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT),
               where, "cannot inspect object");
  if (info.type != H5O_TYPE_DATASET) throw Error(where + ": is not a dataset");
  Id set = check(H5Dopen2(group, name.c_str(), H5P_DEFAULT), where, "cannot open dataset");
  Id plist = check(H5Dget_create_plist(set.get()), where, "cannot read creation properties");
  const H5D_layout_t layout = H5Pget_layout(plist.get());
  if (layout != H5D_CONTIGUOUS && layout != H5D_COMPACT) {
    throw Error(where + ": storage layout must be contiguous or compact (chunked and virtual "
                        "datasets are not part of format v1)");
  }
  if (H5Pget_nfilters(plist.get()) != 0) throw Error(where + ": filters are not allowed");
  if (H5Pget_external_count(plist.get()) != 0) {
    throw Error(where + ": external storage is not allowed");
  }
  expect_exactly(attribute_names(set.get(), where), {}, where, "attribute");
  return set;
}

void expect_dims(hid_t set, const std::string& where, const std::vector<hsize_t>& dims) {
  Id space = check(H5Dget_space(set), where, "cannot read dataspace");
  if (H5Sget_simple_extent_type(space.get()) != H5S_SIMPLE) {
    throw Error(where + ": dataspace must be a simple array");
  }
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank != static_cast<int>(dims.size())) {
    throw Error(where + ": rank " + std::to_string(rank) + ", expected " +
                std::to_string(dims.size()));
  }
  std::vector<hsize_t> found(dims.size());
  H5Sget_simple_extent_dims(space.get(), found.data(), nullptr);
  if (found != dims) {
    auto shape = [](const std::vector<hsize_t>& d) {
      std::string s = "(";
      for (std::size_t i = 0; i < d.size(); ++i) s += (i ? ", " : "") + std::to_string(d[i]);
      return s + ")";
    };
    throw Error(where + ": shape " + shape(found) + ", expected " + shape(dims));
  }
}

// Requires the dataset's stored type to be exactly one of `allowed` (byte order free).
void expect_type(hid_t set, const std::string& where, std::initializer_list<hid_t> allowed,
                 const char* expected) {
  Id type = check(H5Dget_type(set), where, "cannot read datatype");
  for (hid_t t : allowed) {
    if (H5Tequal(type.get(), t) > 0) return;
  }
  throw Error(where + ": stored type is not " + expected);
}

// Before anything is allocated for a dataset's `n` values: its storage must exist (a dataset
// without storage reads as its fill value: a few bytes of file for gigabytes of memory), hold
// every value, and, when contiguous, lie within the file.
void expect_storage(hid_t set, const std::string& where, hsize_t n) {
  if (n == 0) return;
  H5D_space_status_t status{};
  check_status(H5Dget_space_status(set, &status), where, "cannot read storage status");
  if (status != H5D_SPACE_STATUS_ALLOCATED) {
    throw Error(where + ": has no stored values (it would read as its fill value)");
  }
  Id type = check(H5Dget_type(set), where, "cannot read datatype");
  const hsize_t need = n * H5Tget_size(type.get());  // n <= 2^32, a numeric or bounded string size
  const hsize_t stored = H5Dget_storage_size(set);
  if (stored < need) {
    throw Error(where + ": stores " + std::to_string(stored) + " bytes, its shape needs " +
                std::to_string(need));
  }
  const haddr_t offset = H5Dget_offset(set);  // HADDR_UNDEF for compact storage
  if (offset != HADDR_UNDEF) {
    Id file = check(H5Iget_file_id(set), where, "cannot find its file");
    hsize_t size = 0;
    check_status(H5Fget_filesize(file.get(), &size), where, "cannot read the file size");
    if (offset > size || need > size - offset) {
      throw Error(where + ": its " + std::to_string(need) + " bytes at offset " +
                  std::to_string(offset) + " lie past the end of the file (" + std::to_string(size) +
                  " bytes)");
    }
  }
}

template <typename T>
std::vector<T> read_numeric(hid_t group, const std::string& name, const std::string& path,
                            const std::vector<hsize_t>& dims, hid_t mem_type,
                            std::initializer_list<hid_t> allowed, const char* expected) {
  const std::string where = join(path, name);
  Id set = open_dataset(group, name, path);
  expect_type(set.get(), where, allowed, expected);
  expect_dims(set.get(), where, dims);
  // Counted in 64 bits with overflow checked, then bounded, so that no shape can wrap a 32-bit
  // size_t (i686) or the byte count expect_storage computes from it.
  hsize_t count = 1;
  bool overflow = false;
  for (hsize_t d : dims) overflow |= __builtin_mul_overflow(count, d, &count);
  const hsize_t limit = std::min<hsize_t>(std::numeric_limits<std::size_t>::max() / sizeof(T),
                                          hsize_t{1} << 32);
  if (overflow || count > limit) {
    throw Error(where + ": " + (overflow ? std::string("more than 2^64") : std::to_string(count)) +
                " values do not fit in this machine's memory");
  }
  const auto n = static_cast<std::size_t>(count);
  expect_storage(set.get(), where, count);
  std::vector<T> out(n);
  if (n > 0) {
    check_status(H5Dread(set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), where,
                 "cannot read data (file truncated or corrupt?)");
  }
  return out;
}

}  // namespace

Id create_group(hid_t parent, const std::string& name) {
  Id gcpl(H5Pcreate(H5P_GROUP_CREATE));
  H5Pset_obj_track_times(gcpl.get(), 0);
  return check(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), name,
               "cannot create group");
}

void write_string_attr(hid_t obj, const std::string& name, const std::string& value) {
  Id t = string_type(value.size());
  std::vector<char> buf(value.size() + 1, '\0');
  std::memcpy(buf.data(), value.data(), value.size());
  write_attr(obj, name, t.get(), t.get(), buf.data());
}

void write_i32_attr(hid_t obj, const std::string& name, std::int32_t value) {
  write_attr(obj, name, H5T_STD_I32LE, H5T_NATIVE_INT32, &value);
}

void write_i64_attr(hid_t obj, const std::string& name, std::int64_t value) {
  write_attr(obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value);
}

void write_f64_attr(hid_t obj, const std::string& name, double value) {
  write_attr(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}

void write_strings(hid_t group, const std::string& name, const std::vector<std::string>& values) {
  std::size_t len = 0;
  for (const auto& s : values) len = std::max(len, s.size());
  Id t = string_type(len);
  const std::size_t stride = len + 1;
  std::vector<char> buf(values.size() * stride, '\0');
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::memcpy(buf.data() + i * stride, values[i].data(), values[i].size());
  }
  write_dataset(group, name, t.get(), t.get(), buf.data(), values.size(), {values.size()});
}

void write_f64(hid_t group, const std::string& name, const std::vector<double>& values,
               const std::vector<hsize_t>& dims) {
  write_dataset(group, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.data(), values.size(), dims);
}

void write_f32(hid_t group, const std::string& name, const std::vector<float>& values,
               const std::vector<hsize_t>& dims) {
  write_dataset(group, name, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, values.data(), values.size(), dims);
}

void write_i32(hid_t group, const std::string& name, const std::vector<std::int32_t>& values,
               const std::vector<hsize_t>& dims) {
  write_dataset(group, name, H5T_STD_I32LE, H5T_NATIVE_INT32, values.data(), values.size(), dims);
}

std::vector<std::string> link_names(hid_t group, const std::string& path) {
  LinkCollector c;
  hsize_t idx = 0;
  const herr_t status = H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_link, &c);
  if (!c.bad.empty()) throw Error(path + ": '" + join(path, c.bad));
  check_status(status, path, "cannot list members");
  return c.names;
}

std::vector<std::string> attribute_names(hid_t obj, const std::string& path) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  const herr_t status = H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_attr, &names);
  check_status(status, path, "cannot list attributes");
  if (names.size() >= kMaxLinks) throw Error(path + ": too many attributes");
  return names;
}

void expect_exactly(const std::vector<std::string>& found, const std::vector<std::string>& expected,
                    const std::string& path, const char* what) {
  for (const auto& e : expected) {
    if (std::find(found.begin(), found.end(), e) == found.end()) {
      throw Error((what[0] == 'a' ? path + "." : join(path, "")) + e + ": missing " + what);
    }
  }
  for (const auto& f : found) {
    if (std::find(expected.begin(), expected.end(), f) == expected.end()) {
      throw Error((what[0] == 'a' ? path + "." : join(path, "")) + f + ": unexpected " + what +
                  " (not part of format v1)");
    }
  }
}

Id open_group(hid_t parent, const std::string& name, const std::string& path) {
  const std::string where = join(path, name);
  if (H5Lexists(parent, name.c_str(), H5P_DEFAULT) <= 0) throw Error(where + ": missing group");
  H5O_info_t info;
  check_status(H5Oget_info_by_name2(parent, name.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT),
               where, "cannot inspect object");
  if (info.type != H5O_TYPE_GROUP) throw Error(where + ": is not a group");
  return check(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), where, "cannot open group");
}

Scalar attribute_kind(hid_t obj, const std::string& name, const std::string& path) {
  Id attr = open_attr(obj, name, path);
  Id type = check(H5Aget_type(attr.get()), path + "." + name, "cannot read datatype");
  switch (H5Tget_class(type.get())) {
    case H5T_STRING: return Scalar::kString;
    case H5T_INTEGER: return Scalar::kInt;
    case H5T_FLOAT: return Scalar::kFloat;
    default: throw Error(path + "." + name + ": must be a string, an integer or a float");
  }
}

// A fixed-length string: its bytes up to the first NUL, which may only be followed by NUL
// padding (an embedded NUL would cut the string here but not in other readers, e.g. h5py).
std::string padded_string(const char* bytes, std::size_t size, const std::string& where) {
  const std::size_t len = strnlen(bytes, size);
  for (std::size_t i = len; i < size; ++i) {
    if (bytes[i] != '\0') {
      throw Error(where + ": string has an embedded NUL at byte " + std::to_string(len));
    }
  }
  return std::string(bytes, len);
}

std::string read_string_attr(hid_t obj, const std::string& name, const std::string& path) {
  const std::string where = path + "." + name;
  Id attr = open_attr(obj, name, path);
  Id type = check(H5Aget_type(attr.get()), where, "cannot read datatype");
  if (H5Tget_class(type.get()) != H5T_STRING) throw Error(where + ": must be a string");
  if (H5Tis_variable_str(type.get()) != 0) {
    throw Error(where + ": variable-length strings are not allowed");
  }
  const std::size_t size = H5Tget_size(type.get());
  if (size == 0 || size > kMaxTextAttr) {
    throw Error(where + ": string size " + std::to_string(size) + " out of range");
  }
  std::vector<char> buf(size + 1, '\0');
  check_status(H5Aread(attr.get(), type.get(), buf.data()), where, "cannot read attribute");
  return padded_string(buf.data(), size, where);
}

std::int64_t read_int_attr(hid_t obj, const std::string& name, const std::string& path) {
  const std::string where = path + "." + name;
  Id attr = open_attr(obj, name, path);
  Id type = check(H5Aget_type(attr.get()), where, "cannot read datatype");
  if (H5Tget_class(type.get()) != H5T_INTEGER || H5Tget_size(type.get()) > 8) {
    throw Error(where + ": must be an integer");
  }
  std::int64_t v = 0;
  check_status(H5Aread(attr.get(), H5T_NATIVE_INT64, &v), where, "cannot read attribute");
  return v;
}

double read_f64_attr(hid_t obj, const std::string& name, const std::string& path) {
  const std::string where = path + "." + name;
  Id attr = open_attr(obj, name, path);
  Id type = check(H5Aget_type(attr.get()), where, "cannot read datatype");
  if (H5Tget_class(type.get()) != H5T_FLOAT) throw Error(where + ": must be a float");
  double v = 0;
  check_status(H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &v), where, "cannot read attribute");
  return v;
}

std::vector<hsize_t> dataset_dims(hid_t group, const std::string& name, const std::string& path,
                                  int rank) {
  const std::string where = join(path, name);
  Id set = open_dataset(group, name, path);
  Id space = check(H5Dget_space(set.get()), where, "cannot read dataspace");
  if (H5Sget_simple_extent_type(space.get()) != H5S_SIMPLE ||
      H5Sget_simple_extent_ndims(space.get()) != rank) {
    throw Error(where + ": must be an array of rank " + std::to_string(rank));
  }
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

std::vector<std::string> read_strings(hid_t group, const std::string& name,
                                      const std::string& path, hsize_t count) {
  const std::string where = join(path, name);
  Id set = open_dataset(group, name, path);
  Id type = check(H5Dget_type(set.get()), where, "cannot read datatype");
  if (H5Tget_class(type.get()) != H5T_STRING) throw Error(where + ": must hold strings");
  if (H5Tis_variable_str(type.get()) != 0) {
    throw Error(where + ": variable-length strings are not allowed");
  }
  const std::size_t size = H5Tget_size(type.get());
  if (size == 0 || size > kMaxStringLength + 1) {
    throw Error(where + ": string size " + std::to_string(size) + " out of range 1.." +
                std::to_string(kMaxStringLength + 1));
  }
  expect_dims(set.get(), where, {count});
  expect_storage(set.get(), where, count);
  std::vector<char> buf(static_cast<std::size_t>(count) * size + 1, '\0');
  if (count > 0) {
    check_status(H5Dread(set.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), where,
                 "cannot read data (file truncated or corrupt?)");
  }
  std::vector<std::string> out;
  for (std::size_t i = 0; i < count; ++i) {
    out.push_back(padded_string(buf.data() + i * size, size, where + "[" + std::to_string(i) + "]"));
  }
  return out;
}

std::vector<double> read_f64(hid_t group, const std::string& name, const std::string& path,
                             const std::vector<hsize_t>& dims) {
  return read_numeric<double>(group, name, path, dims, H5T_NATIVE_DOUBLE,
                              {H5T_IEEE_F64LE, H5T_IEEE_F64BE}, "IEEE float64");
}

std::vector<float> read_f32(hid_t group, const std::string& name, const std::string& path,
                            const std::vector<hsize_t>& dims) {
  return read_numeric<float>(group, name, path, dims, H5T_NATIVE_FLOAT,
                             {H5T_IEEE_F32LE, H5T_IEEE_F32BE}, "IEEE float32");
}

std::vector<std::int32_t> read_i32(hid_t group, const std::string& name, const std::string& path,
                                   const std::vector<hsize_t>& dims) {
  return read_numeric<std::int32_t>(group, name, path, dims, H5T_NATIVE_INT32,
                                    {H5T_STD_I32LE, H5T_STD_I32BE}, "int32");
}

namespace {

void fsync_path(const std::string& path, int flags, const std::string& what) {
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0) throw Error(path + ": cannot open " + what + " for fsync: " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) throw Error(path + ": fsync of " + what + " failed: " + std::strerror(err));
}

}  // namespace

namespace {
constexpr const char* kTemporaryMark = ".tmp-";
}  // namespace

void write_atomically(const std::string& path, const std::function<void(hid_t file)>& fill) {
  namespace fs = std::filesystem;
  const fs::path target = fs::absolute(path);
  const fs::path dir = target.parent_path();
  static std::atomic<unsigned> counter{0};
  const fs::path tmp = dir / ("." + target.filename().string() + kTemporaryMark +
                              std::to_string(::getpid()) + "-" + std::to_string(counter++));
  try {
    {
      Session session;
      Id file(H5Fcreate(tmp.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT));
      if (!file.valid()) throw Error(tmp.string() + ": cannot create temporary file");
      fill(file.get());
      check_status(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), tmp.string(), "flush failed");
    }
    fsync_path(tmp.string(), O_RDONLY, "temporary file");
    if (std::rename(tmp.c_str(), target.c_str()) != 0) {
      throw Error(target.string() + ": rename from temporary file failed: " +
                  std::strerror(errno));
    }
    fsync_path(dir.string(), O_RDONLY | O_DIRECTORY, "folder");
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

int remove_stale_temporaries(const std::string& folder) {
  namespace fs = std::filesystem;
  std::error_code ec;
  int removed = 0;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const std::size_t mark = name.rfind(kTemporaryMark);
    if (name.size() < 2 || name[0] != '.' || mark == std::string::npos) continue;
    const std::string tail = name.substr(mark + std::char_traits<char>::length(kTemporaryMark));
    const std::size_t dash = tail.find('-');
    auto digits = [](const std::string& s) { return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos; };
    if (dash == std::string::npos || !digits(tail.substr(0, dash)) || !digits(tail.substr(dash + 1))) continue;
    std::error_code rm;
    if (it->is_regular_file(rm) && fs::remove(it->path(), rm)) ++removed;
  }
  return removed;
}

}  // namespace fsrl::h5
