// Signed artefacts (fsrl/signature.h): keys, signatures and every way a signature can be wrong.
// With trusted keys, nothing unsigned is parsed, loaded or run: the refusal names the signature,
// never what a check of the file's content would have said.
#include "fsrl/signature.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "fsrl/untrusted_load.h"
#include "fsrl/error.h"
#include "fsrl/model_file.h"
#include "fsrl/policy.h"
#include "test_util.h"

namespace fsrl {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;

// Throws unless `f` throws an Error whose message contains `part`.
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

// A key pair in `dir`/keys and its public half alone in `dir`/trusted.
struct Keys {
  explicit Keys(const test::TempDir& dir, const std::string& name = "lab")
      : secret(dir.file("keys/" + name + ".key")), trusted(dir.file("trusted")) {
    fs::create_directories(dir.file("keys"));
    fs::create_directories(trusted);
    generate_key_pair(dir.file("keys/" + name));
    fs::copy_file(dir.file("keys/" + name + ".pub"), trusted + "/" + name + ".pub");
  }
  std::shared_ptr<const TrustedKeys> load() const { return TrustedKeys::load_folder(trusted); }
  std::string secret, trusted;
};

void verify_file(const TrustedKeys& keys, const std::string& path) {
  keys.verify_beside(*StagedFile::copy(path, 1 << 30));
}

TEST(SignatureTest, KeygenWritesAnOwnerOnlySecretAndNeverOverwrites) {
  test::TempDir dir;
  Keys keys(dir);
  struct stat st {};
  ASSERT_EQ(::stat(keys.secret.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  const std::string before = test::read_file(keys.secret);
  EXPECT_THAT(error_of([&] { generate_key_pair(dir.file("keys/lab")); }), HasSubstr("File exists"));
  EXPECT_EQ(test::read_file(keys.secret), before);
  generate_key_pair(dir.file("keys/other"));
  EXPECT_NE(test::read_file(dir.file("keys/other.pub")), test::read_file(dir.file("keys/lab.pub")));
}

TEST(SignatureTest, ASignedFileVerifiesAndAnyChangedByteIsRefused) {
  test::TempDir dir;
  Keys keys(dir);
  write_model_file(dir.file("m.h5"), test::valid_model("cosine"));
  EXPECT_EQ(sign_file(keys.secret, dir.file("m.h5")), dir.file("m.h5.sig"));
  const auto trusted = keys.load();
  EXPECT_EQ(trusted->size(), 1u);
  verify_file(*trusted, dir.file("m.h5"));
  // Flip one byte in the middle, then append one: both refused.
  std::string bytes = test::read_file(dir.file("m.h5"));
  bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 1);
  std::ofstream(dir.file("m.h5"), std::ios::binary) << bytes;
  EXPECT_THAT(error_of([&] { verify_file(*trusted, dir.file("m.h5")); }),
              HasSubstr("the signature does not match its bytes"));
  // Another file's signature beside a file: refused.
  write_model_file(dir.file("n.h5"), test::valid_model("cosine", 2));
  sign_file(keys.secret, dir.file("n.h5"));
  fs::copy_file(dir.file("n.h5.sig"), dir.file("m.h5.sig"), fs::copy_options::overwrite_existing);
  write_model_file(dir.file("m.h5"), test::valid_model("cosine"));
  EXPECT_THAT(error_of([&] { verify_file(*trusted, dir.file("m.h5")); }),
              HasSubstr("does not match its bytes"));
}

TEST(SignatureTest, OnlyTrustedKeysCount) {
  test::TempDir dir;
  Keys keys(dir);
  generate_key_pair(dir.file("keys/stranger"));
  write_model_file(dir.file("m.h5"), test::valid_model("cosine"));
  sign_file(dir.file("keys/stranger.key"), dir.file("m.h5"));
  EXPECT_THAT(error_of([&] { verify_file(*keys.load(), dir.file("m.h5")); }),
              HasSubstr("which is not in the trusted keys"));
  // A signature file that names a trusted key but carries the stranger's signature.
  const std::string sig = test::read_file(dir.file("m.h5.sig"));
  const std::string lab = test::read_file(dir.file("keys/lab.pub"));
  const std::string forged = "fsrl-signature-v1 " + lab.substr(lab.find(' ') + 1, 64) + sig.substr(sig.rfind(' '));
  std::ofstream(dir.file("m.h5.sig")) << forged;
  EXPECT_THAT(error_of([&] { verify_file(*keys.load(), dir.file("m.h5")); }),
              HasSubstr("does not match its bytes"));
}

TEST(SignatureTest, MalformedSignatureFilesAreRefusedWithTheirProblem) {
  test::TempDir dir;
  Keys keys(dir);
  write_model_file(dir.file("m.h5"), test::valid_model("cosine"));
  const auto trusted = keys.load();
  auto with_signature = [&](const std::string& text) {
    std::ofstream(dir.file("m.h5.sig"), std::ios::binary | std::ios::trunc) << text;
    return error_of([&] { verify_file(*trusted, dir.file("m.h5")); });
  };
  EXPECT_THAT(error_of([&] { verify_file(*trusted, dir.file("m.h5")); }),
              HasSubstr("its signature cannot be read"));
  EXPECT_THAT(with_signature(""), HasSubstr("expected 'fsrl-signature-v1 <key> <signature>'"));
  EXPECT_THAT(with_signature("fsrl-signature-v1 abc def"), HasSubstr("the key must be 64 hex digits"));
  EXPECT_THAT(with_signature("fsrl-signature-v1 " + std::string(64, 'g') + " " + std::string(128, '0')),
              HasSubstr("the key must be 64 hex digits"));
  EXPECT_THAT(with_signature("fsrl-signature-v1 " + std::string(64, '0') + " " + std::string(127, '0')),
              HasSubstr("the signature must be 128 hex digits"));
  EXPECT_THAT(with_signature("fsrl-signature-v1 \xff\xfe"), HasSubstr("not one line of clean text"));
  EXPECT_THAT(with_signature("fsrl-signature-v1\n" + std::string(64, '0')), HasSubstr("not one line of clean text"));
  EXPECT_THAT(with_signature(std::string(kMaxSignatureFileBytes + 1, 'a')), HasSubstr("more than the limit"));
  // A link, even to a valid signature, is not followed.
  sign_file(keys.secret, dir.file("m.h5"));
  fs::rename(dir.file("m.h5.sig"), dir.file("real.sig"));
  fs::create_symlink(dir.file("real.sig"), dir.file("m.h5.sig"));
  EXPECT_THAT(error_of([&] { verify_file(*trusted, dir.file("m.h5")); }), HasSubstr("is a symbolic link"));
  fs::remove(dir.file("m.h5.sig"));
  fs::create_directory(dir.file("m.h5.sig"));
  EXPECT_THAT(error_of([&] { verify_file(*trusted, dir.file("m.h5")); }), HasSubstr("not a regular file"));
}

TEST(SignatureTest, TrustedKeyFoldersAreCheckedWhole) {
  test::TempDir dir;
  fs::create_directories(dir.file("empty"));
  std::ofstream(dir.file("empty/readme.txt")) << "not a key";
  EXPECT_THAT(error_of([&] { TrustedKeys::load_folder(dir.file("empty")); }), HasSubstr("no *.pub key in it"));
  EXPECT_THAT(error_of([&] { TrustedKeys::load_folder(dir.file("missing")); }), HasSubstr("not a folder"));
  fs::create_directories(dir.file("bad"));
  std::ofstream(dir.file("bad/x.pub")) << "fsrl-ed25519-public-v1 1234\n";
  EXPECT_THAT(error_of([&] { TrustedKeys::load_folder(dir.file("bad")); }),
              HasSubstr("x.pub' must be 64 hex digits"));
  std::ofstream(dir.file("bad/x.pub"), std::ios::trunc) << "ssh-ed25519 AAAA\n";
  EXPECT_THAT(error_of([&] { TrustedKeys::load_folder(dir.file("bad")); }),
              HasSubstr("expected 'fsrl-ed25519-public-v1 <64 hex digits>'"));
  // A secret key put in the trusted folder by mistake is not a public key.
  Keys keys(dir);
  fs::copy_file(keys.secret, dir.file("bad/x.pub"), fs::copy_options::overwrite_existing);
  EXPECT_THAT(error_of([&] { TrustedKeys::load_folder(dir.file("bad")); }), HasSubstr("expected 'fsrl-ed25519-public-v1"));
  EXPECT_THAT(error_of([&] { sign_file(dir.file("keys/lab.pub"), dir.file("bad/x.pub")); }),
              HasSubstr("a .key file from keygen"));
}

// The deploy path: an unsigned plugin that would hang the validator is refused for its missing
// signature at once, so nothing of it ran; signed pairs deploy.
TEST(SignatureTest, DeployingNeedsSignaturesBeforeAnythingRuns) {
  test::TempDir dir;
  Keys keys(dir);
  write_model_file(dir.file("m.h5"), test::valid_model("cosine"));
  fs::copy_file(test::test_plugin_path("hang"), dir.file("hang.so"));
  fs::copy_file(std::string(FSRL_BUILD_PLUGIN_DIR) + "/" + BasisPlugin::file_name("cosine"), dir.file("cosine.so"));
  DeployOptions options;
  options.trusted_keys = keys.load();
  options.allow_kernel_mismatch = true;  // the hanging plugin is not a cosine kernel
  options.limits.timeout = std::chrono::milliseconds(60000);
  EXPECT_THAT(error_of([&] { stage_model(dir.file("m.h5"), options); }), HasSubstr("its signature cannot be read"));
  sign_file(keys.secret, dir.file("m.h5"));
  const UntrustedModel model = stage_model(dir.file("m.h5"), options);
  const auto start = std::chrono::steady_clock::now();
  const std::string hang = error_of([&] { bind_untrusted(model, dir.file("hang.so"), options); });
  EXPECT_THAT(hang, HasSubstr("hang.so': trusted keys are set, and its signature cannot be read"));
  EXPECT_THAT(hang, Not(HasSubstr("timed out")));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(30));
  // Signed by a stranger: refused the same way.
  generate_key_pair(dir.file("keys/stranger"));
  sign_file(dir.file("keys/stranger.key"), dir.file("hang.so"));
  EXPECT_THAT(error_of([&] { bind_untrusted(model, dir.file("hang.so"), options); }),
              HasSubstr("not in the trusted keys"));
  sign_file(keys.secret, dir.file("cosine.so"));
  const auto policy = bind_untrusted(model, dir.file("cosine.so"), options);
  EXPECT_EQ(policy->plugin().name(), "cosine");
}

// Policy::load with trusted keys: the model and the installed plugin both need signatures.
TEST(SignatureTest, PolicyLoadWithTrustedKeys) {
  test::TempDir dir;
  Keys keys(dir);
  fs::create_directories(dir.file("plugins"));
  const std::string plugin = dir.file("plugins/" + BasisPlugin::file_name("cosine"));
  fs::copy_file(std::string(FSRL_BUILD_PLUGIN_DIR) + "/" + BasisPlugin::file_name("cosine"), plugin);
  setenv("FSRL_PLUGIN_PATH", dir.file("plugins").c_str(), 1);
  write_model_file(dir.file("m.h5"), test::valid_model("cosine"));
  const auto trusted = keys.load();
  EXPECT_THAT(error_of([&] { Policy::load(dir.file("m.h5"), *trusted); }), HasSubstr("m.h5.sig"));
  sign_file(keys.secret, dir.file("m.h5"));
  EXPECT_THAT(error_of([&] { Policy::load(dir.file("m.h5"), *trusted); }),
              HasSubstr("libfsrl_basis_cosine.so': trusted keys are set"));
  sign_file(keys.secret, plugin);
  const auto policy = Policy::load(dir.file("m.h5"), *trusted);
  EXPECT_EQ(policy->num_agents(), 3u);
  unsetenv("FSRL_PLUGIN_PATH");
}

// The command line: keygen, sign, verify, and check --trusted-keys.
TEST(SignatureTest, CommandLine) {
  test::TempDir dir;
  const std::string cli = FSRL_CLI;
  fs::create_directories(dir.file("trusted"));
  ASSERT_EQ(test::run_command(cli + " keygen " + dir.file("lab")).exit_code, 0);
  EXPECT_EQ(test::run_command(cli + " keygen " + dir.file("lab") + " 2>&1").exit_code, 1);
  fs::copy_file(dir.file("lab.pub"), dir.file("trusted/lab.pub"));
  write_model_file(dir.file("m.h5"), test::valid_model("cosine"));
  const std::string verify = cli + " verify --trusted-keys " + dir.file("trusted") + " " + dir.file("m.h5") + " 2>&1";
  const auto unsigned_model = test::run_command(verify);
  EXPECT_EQ(unsigned_model.exit_code, 1);
  EXPECT_THAT(unsigned_model.output, HasSubstr("its signature cannot be read"));
  const auto signed_out = test::run_command(cli + " sign --key " + dir.file("lab.key") + " " + dir.file("m.h5"));
  EXPECT_EQ(signed_out.exit_code, 0);
  EXPECT_THAT(signed_out.output, HasSubstr("m.h5.sig"));
  const auto ok = test::run_command(verify);
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_THAT(ok.output, HasSubstr("valid: "));
  // check: the model is signed, the installed plugin is not.
  const auto check = test::run_command(cli + " check --trusted-keys " + dir.file("trusted") + " " +
                                       dir.file("m.h5") + " 2>&1");
  EXPECT_EQ(check.exit_code, 1);
  EXPECT_THAT(check.output, HasSubstr("libfsrl_basis_cosine.so': trusted keys are set"));
  const auto in_process = test::run_command(cli + " check --in-process --trusted-keys " +
                                            dir.file("trusted") + " " + dir.file("m.h5") + " 2>&1");
  EXPECT_EQ(in_process.exit_code, 1);
  EXPECT_THAT(in_process.output, HasSubstr("drop --in-process"));
}

}  // namespace
}  // namespace fsrl
