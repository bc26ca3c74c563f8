#include "fsrl/signature.h"

#include <fcntl.h>
#include <sodium.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "fsrl/error.h"
#include "fsrl/text.h"

namespace fsrl {
namespace {

namespace fs = std::filesystem;

constexpr char kPublicTag[] = "fsrl-ed25519-public-v1";
constexpr char kSecretTag[] = "fsrl-ed25519-secret-v1";
constexpr char kSignatureTag[] = "fsrl-signature-v1";
constexpr char kDomain[] = "fsrl-artefact-v1";  // signed with its NUL, before the bytes

std::string quoted(const std::string& path) { return "'" + escape_text(path) + "'"; }

void init_sodium() {
  static const bool ok = sodium_init() >= 0;
  if (!ok) throw Error("libsodium cannot be initialised");
}

// A small file read once: regular, links not followed, at most `max` bytes.
std::string read_small_file(const std::string& path, std::uint64_t max) {
  std::string text, why;
  if (!read_bounded_file(path, max, false, text, why)) throw Error(quoted(path) + ": " + why);
  return text;
}

// The whitespace-separated fields of a one-line file; `what` names it in messages.
std::vector<std::string> fields_of(const std::string& text, const std::string& what) {
  if (const std::string problem = text_problem(text.substr(0, text.find_last_not_of("\n") + 1));
      !problem.empty()) {
    throw Error(what + ": not one line of clean text (" + problem + ")");
  }
  std::istringstream in(text);
  std::vector<std::string> fields;
  for (std::string f; in >> f;) fields.push_back(f);
  return fields;
}

template <std::size_t N>
std::array<std::uint8_t, N> from_hex(const std::string& hex, const std::string& what) {
  std::array<std::uint8_t, N> bin{};
  std::size_t len = 0;
  const char* end = nullptr;
  if (hex.size() != 2 * N ||
      sodium_hex2bin(bin.data(), N, hex.data(), hex.size(), nullptr, &len, &end) != 0 || len != N ||
      end != hex.data() + hex.size()) {
    throw Error(what + " must be " + std::to_string(2 * N) + " hex digits");
  }
  return bin;
}

std::string to_hex(const std::uint8_t* bin, std::size_t n) {
  std::string hex(2 * n + 1, '\0');
  sodium_bin2hex(hex.data(), hex.size(), bin, n);
  hex.pop_back();
  return hex;
}

// Ed25519ph state over the domain string and the file's bytes.
crypto_sign_state hash_file(const std::string& path, const std::string& shown) {
  crypto_sign_state state;
  crypto_sign_init(&state);
  crypto_sign_update(&state, reinterpret_cast<const unsigned char*>(kDomain), sizeof kDomain);
  const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) throw Error(shown + ": cannot open: " + std::strerror(errno));
  unsigned char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      ::close(fd);
      throw Error(shown + ": cannot read: " + std::strerror(errno));
    }
    if (n == 0) break;
    crypto_sign_update(&state, buf, static_cast<unsigned long long>(n));
  }
  ::close(fd);
  return state;
}

// Creates `path` exclusively with `mode` and writes `text`. @throws Error
void write_new_file(const std::string& path, const std::string& text, mode_t mode) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, mode);
  if (fd < 0) throw Error(quoted(path) + ": cannot create: " + std::strerror(errno));
  const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  if (::close(fd) != 0 || !ok) {
    ::unlink(path.c_str());
    throw Error(quoted(path) + ": cannot write");
  }
}

}  // namespace

std::shared_ptr<const TrustedKeys> TrustedKeys::load_folder(const std::string& folder) {
  init_sodium();
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw Error("trusted keys " + quoted(folder) + ": not a folder");
  std::vector<PublicKey> keys;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().extension() != ".pub") continue;
    const std::string path = it->path().string();
    if (keys.size() >= 4096) throw Error("trusted keys " + quoted(folder) + ": more than 4096 keys");
    const auto fields = fields_of(read_small_file(path, 1024), "key " + quoted(path));
    if (fields.size() != 2 || fields[0] != kPublicTag) {
      throw Error("key " + quoted(path) + ": expected '" + kPublicTag + " <64 hex digits>'");
    }
    keys.push_back(from_hex<32>(fields[1], "key " + quoted(path)));
  }
  if (ec) throw Error("trusted keys " + quoted(folder) + ": cannot list: " + ec.message());
  if (keys.empty()) throw Error("trusted keys " + quoted(folder) + ": no *.pub key in it");
  return std::shared_ptr<const TrustedKeys>(new TrustedKeys(folder, std::move(keys)));
}

std::string key_prefix(const PublicKey& key) { return to_hex(key.data(), key.size()).substr(0, 16) + "..."; }

bool TrustedKeys::trusts(const PublicKey& key) const {
  bool trusted = false;
  for (const PublicKey& k : keys_) trusted = trusted || sodium_memcmp(k.data(), key.data(), k.size()) == 0;
  return trusted;
}

PublicKey TrustedKeys::verify(const StagedFile& artefact, const std::string& signature) const {
  const std::string what = quoted(artefact.path());
  const auto fields = fields_of(signature, what + ": signature");
  if (fields.size() != 3 || fields[0] != kSignatureTag) {
    throw Error(what + ": signature: expected '" + kSignatureTag + " <key> <signature>'");
  }
  const auto key = from_hex<32>(fields[1], what + ": signature: the key");
  const auto sig = from_hex<crypto_sign_BYTES>(fields[2], what + ": signature: the signature");
  if (!trusts(key)) {
    throw Error(what + ": signed by key " + key_prefix(key) + ", which is not in the trusted keys " +
                quoted(folder_));
  }
  crypto_sign_state state = hash_file(artefact.copy_path(), what);
  if (crypto_sign_final_verify(&state, sig.data(), key.data()) != 0) {
    throw Error(what + ": the signature does not match its bytes (changed after signing, or signed for another file)");
  }
  return key;
}

PublicKey TrustedKeys::verify_beside(const StagedFile& artefact) const {
  const std::string sig_path = artefact.path() + ".sig";
  std::string text;
  try {
    text = read_small_file(sig_path, kMaxSignatureFileBytes);
  } catch (const Error& e) {
    throw Error(quoted(artefact.path()) + ": trusted keys are set, and its signature cannot be read: " +
                e.what());
  }
  return verify(artefact, text);
}

void generate_key_pair(const std::string& stem) {
  init_sodium();
  unsigned char pk[crypto_sign_PUBLICKEYBYTES], sk[crypto_sign_SECRETKEYBYTES];
  crypto_sign_keypair(pk, sk);
  const std::string secret = std::string(kSecretTag) + " " + to_hex(sk, sizeof sk) + "\n";
  sodium_memzero(sk, sizeof sk);
  write_new_file(stem + ".key", secret, 0600);
  try {
    write_new_file(stem + ".pub", std::string(kPublicTag) + " " + to_hex(pk, sizeof pk) + "\n", 0644);
  } catch (...) {
    ::unlink((stem + ".key").c_str());
    throw;
  }
}

std::string sign_file(const std::string& key_path, const std::string& file) {
  init_sodium();
  const auto fields = fields_of(read_small_file(key_path, 1024), "key " + quoted(key_path));
  if (fields.size() != 2 || fields[0] != kSecretTag) {
    throw Error("key " + quoted(key_path) + ": expected '" + kSecretTag + " <128 hex digits>' (a .key file from keygen)");
  }
  auto sk = from_hex<crypto_sign_SECRETKEYBYTES>(fields[1], "key " + quoted(key_path));
  // The copy that is hashed is the copy that is signed, whatever happens to `file` meanwhile.
  const auto staged = StagedFile::copy(file, std::uint64_t{1} << 40);
  crypto_sign_state state = hash_file(staged->copy_path(), quoted(file));
  unsigned char sig[crypto_sign_BYTES];
  crypto_sign_final_create(&state, sig, nullptr, sk.data());
  unsigned char pk[crypto_sign_PUBLICKEYBYTES];
  crypto_sign_ed25519_sk_to_pk(pk, sk.data());
  sodium_memzero(sk.data(), sk.size());
  const std::string out = file + ".sig";
  const std::string tmp = (fs::path(file).parent_path() / ("." + fs::path(file).filename().string() + ".sig.tmp")).string();
  ::unlink(tmp.c_str());
  write_new_file(tmp, std::string(kSignatureTag) + " " + to_hex(pk, sizeof pk) + " " + to_hex(sig, sizeof sig) + "\n", 0644);
  if (::rename(tmp.c_str(), out.c_str()) != 0) {
    ::unlink(tmp.c_str());
    throw Error(quoted(out) + ": cannot write: " + std::strerror(errno));
  }
  return out;
}

}  // namespace fsrl
