// libFuzzer target for the model-file reader: any byte string is written to a file and read;
// the reader must either return a model that validates or throw fsrl::Error, never crash, hang
// or leak (AddressSanitizer + UBSan are on). Run: see docs/hot-swap.md, "Fuzzing".
#include <fcntl.h>
#include <unistd.h>

#include <cstdint>
#include <string>

#include "fsrl/error.h"
#include "fsrl/model_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // A file on tmpfs (HDF5 opens files by path), rewritten for every input.
  static const std::string path = "/dev/shm/fsrl-fuzz-" + std::to_string(getpid()) + ".h5";
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  if (fd < 0) return 0;
  const bool written = write(fd, data, size) == static_cast<ssize_t>(size);
  close(fd);
  if (!written) return 0;
  try {
    const fsrl::Model m = fsrl::read_model_file(path);
    m.validate();  // whatever the reader returns must be valid
  } catch (const fsrl::Error&) {
  }
  return 0;
}
