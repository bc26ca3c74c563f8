#pragma once
/// @file
/// Signed artefacts: Ed25519 signatures (libsodium) on models and plugins, so that a robot runs
/// only what a trusted key signed. A native plugin runs its code in the serving process; no
/// check of its behaviour can make an unknown one safe, a signature from a key the operator
/// trusts can (SECURITY.md).
///
/// Files, all text:
///  - `NAME.pub`: `fsrl-ed25519-public-v1 <64 hex digits>` (the public key), one line.
///  - `NAME.key`: `fsrl-ed25519-secret-v1 <128 hex digits>`, created with mode 0600, never
///    overwritten.
///  - `FILE.sig`, beside the artefact: `fsrl-signature-v1 <public key hex> <signature hex>`.
///    The signature is Ed25519ph (libsodium's multi-part crypto_sign) over the domain string
///    `fsrl-artefact-v1` and a NUL byte, then the artefact's bytes; it binds the content, not the
///    file name. It proves who signed the bytes, not that they are the newest: an old signed
///    file stays valid until its key is removed from the trusted folder.
///
/// Thread safety: all functions may be called from any thread; TrustedKeys is immutable.
/// Not real-time safe (file I/O, hashing).

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fsrl/staged_file.h"
#include "fsrl/export.h"

namespace fsrl {

using PublicKey = std::array<std::uint8_t, 32>;

/// The public keys of a trusted folder: every `*.pub` file in it (other files are ignored).
class FSRL_API TrustedKeys {
 public:
  /// @throws Error naming the folder or the key file (unreadable, malformed, no key at all).
  static std::shared_ptr<const TrustedKeys> load_folder(const std::string& folder);

  /// Checks the staged `artefact` against `signature` (the text of a signature file): the
  /// signing key must be one of these keys and the signature must verify over the staged bytes.
  /// Returns the key that signed it.
  /// @throws Error naming the artefact (as dropped) and what is wrong.
  PublicKey verify(const StagedFile& artefact, const std::string& signature) const;

  /// Reads `artefact.path() + ".sig"` once (a regular file, links not followed, at most
  /// kMaxSignatureFileBytes) and verify()s with it; returns the key that signed it.
  /// @throws Error (also when it is missing).
  PublicKey verify_beside(const StagedFile& artefact) const;

  /// Whether `key` is one of these keys.
  bool trusts(const PublicKey& key) const;

  const std::string& folder() const { return folder_; }
  std::size_t size() const { return keys_.size(); }

 private:
  TrustedKeys(std::string folder, std::vector<PublicKey> keys)
      : folder_(std::move(folder)), keys_(std::move(keys)) {}
  std::string folder_;
  std::vector<PublicKey> keys_;
};

/// The first 16 hex digits of `key` and "...", as messages name keys.
FSRL_API std::string key_prefix(const PublicKey& key);

/// Largest signature file read (the format needs 213 bytes).
inline constexpr std::uint64_t kMaxSignatureFileBytes = 4096;

/// Writes a new key pair to `stem + ".pub"` and `stem + ".key"` (mode 0600); refuses to
/// overwrite either. @throws Error
FSRL_API void generate_key_pair(const std::string& stem);

/// Signs `file` with the secret key in `key_path` and writes `file + ".sig"` (atomically: a
/// temporary beside it, then a rename). Returns the signature file's path. @throws Error
FSRL_API std::string sign_file(const std::string& key_path, const std::string& file);

}  // namespace fsrl
