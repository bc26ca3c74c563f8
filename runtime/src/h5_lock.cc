// The process's HDF5 lock (h5.h), defined once, in the runtime library.
#include "fsrl/h5/h5.h"

namespace fsrl::h5 {

std::mutex& h5_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace fsrl::h5
