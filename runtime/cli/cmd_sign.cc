// fsrl-runtime keygen / sign / verify: Ed25519 signatures on models and plugins
// (fsrl/signature.h, SECURITY.md).
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "fsrl/error.h"
#include "fsrl/signature.h"
#include "fsrl/text.h"

namespace fsrl::cli {

void add_signing(CLI::App& app, int& exit_code) {
  auto* keygen = app.add_subcommand(
      "keygen", "Make a signing key pair: STEM.key (secret, mode 0600: keep it off the robot) and "
                "STEM.pub (copy it into the robot's trusted-keys folder). Never overwrites.");
  auto stem = std::make_shared<std::string>();
  keygen->add_option("stem", *stem, "path without extension, e.g. keys/lab")->required();
  keygen->callback([=, &exit_code] {
    try {
      generate_key_pair(*stem);
      std::printf("wrote %s.key and %s.pub\n", escape_text(*stem).c_str(), escape_text(*stem).c_str());
      exit_code = kExitOk;
    } catch (const Error& e) {
      print_error("keygen", e.what());
      exit_code = kExitInvalid;
    }
  });

  auto* sign = app.add_subcommand(
      "sign", "Sign models or plugins: writes FILE.sig beside each FILE (deploy the .sig with it).");
  auto key = std::make_shared<std::string>();
  auto files = std::make_shared<std::vector<std::string>>();
  sign->add_option("--key", *key, "secret key file (from keygen)")->required();
  sign->add_option("files", *files, "files to sign")->required();
  sign->callback([=, &exit_code] {
    exit_code = kExitOk;
    for (const std::string& f : *files) {
      try {
        std::printf("signed %s -> %s\n", escape_text(f).c_str(), escape_text(sign_file(*key, f)).c_str());
      } catch (const Error& e) {
        print_error("sign", e.what());
        exit_code = kExitInvalid;
      }
    }
  });

  auto* verify = app.add_subcommand(
      "verify", "Check the signatures FILE.sig of files against a trusted-keys folder. Exit code 0: "
                "all valid, 1: not.");
  auto keys = std::make_shared<std::string>();
  auto checked = std::make_shared<std::vector<std::string>>();
  verify->add_option("--trusted-keys", *keys, "folder of public keys (*.pub)")->required();
  verify->add_option("files", *checked, "signed files")->required();
  verify->callback([=, &exit_code] {
    try {
      const auto trusted = TrustedKeys::load_folder(*keys);
      exit_code = kExitOk;
      for (const std::string& f : *checked) {
        try {
          trusted->verify_beside(*StagedFile::copy(f, std::uint64_t{1} << 40));
          std::printf("valid: %s\n", escape_text(f).c_str());
        } catch (const Error& e) {
          print_error("invalid", e.what());
          exit_code = kExitInvalid;
        }
      }
    } catch (const Error& e) {
      print_error("verify", e.what());
      exit_code = kExitInvalid;
    }
  });
}

}  // namespace fsrl::cli
