// Model files: round trip, atomic writes, and one test per rejection rule of the reader, each
// asserting that the message names the offending field.
#include "fsrl/model_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <future>
#include <thread>

#include "fsrl/error.h"
#include "fsrl/model_tools/model_builder.h"
#include "test_util.h"

namespace fsrl {
namespace {

using ::testing::HasSubstr;
using test::replace_f64;
using test::set_int_attr;
using test::set_string_attr;

TEST(ModelFileTest, RoundTripKeepsEverything) {
  test::TempDir dir;
  Model m = test::valid_model("cosine");
  m.provenance["scenario"] = std::string("inwalk_kick.lua");
  m.provenance["episodes"] = std::int64_t{1500};
  m.provenance["learning_rate"] = 0.1;
  write_model_file(dir.file("m.h5"), m);
  const Model r = read_model_file(dir.file("m.h5"));
  ASSERT_EQ(r.state.size(), 4u);
  EXPECT_EQ(r.state[0].name, "rho");
  EXPECT_EQ(r.state[1].unit, "deg");
  EXPECT_EQ(r.state[3].kind, StateDim::Kind::kDiscrete);
  EXPECT_EQ(r.state[2].count, 13);
  EXPECT_EQ(r.basis.kernel, "cosine");
  EXPECT_EQ(r.basis.sigma, 0.5);
  EXPECT_EQ(r.basis.width, 3.0);
  EXPECT_TRUE(r.basis.normalised);
  ASSERT_EQ(r.agents.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(r.agents[k].name, m.agents[k].name);
    EXPECT_EQ(r.agents[k].action_values, m.agents[k].action_values);
    EXPECT_EQ(r.agents[k].weights, m.agents[k].weights);  // bit for bit
  }
  EXPECT_EQ(std::get<std::string>(r.provenance.at("scenario")), "inwalk_kick.lua");
  EXPECT_EQ(std::get<std::int64_t>(r.provenance.at("episodes")), 1500);
  EXPECT_EQ(std::get<double>(r.provenance.at("learning_rate")), 0.1);
  EXPECT_EQ(r.golden.states, m.golden.states);
  EXPECT_EQ(r.golden.q_values, m.golden.q_values);
  EXPECT_EQ(r.golden.actions, m.golden.actions);
}

TEST(ModelFileTest, CentralizedModelsFitTheSameFormat) {
  test::TempDir dir;
  Model m = make_paper_model(Decomposition::kCentralized, "epanechnikov");
  add_golden_examples(m, test::build_plugin("epanechnikov"), 2, 3);
  write_model_file(dir.file("c.h5"), m);
  const Model r = read_model_file(dir.file("c.h5"));
  ASSERT_EQ(r.agents.size(), 1u);
  EXPECT_EQ(r.agents[0].num_actions(), 4080u);
  EXPECT_EQ(r.agents[0].num_outputs(), 3u);
  EXPECT_EQ(r.agents[0].outputs[2], "vtheta");
  EXPECT_EQ(r.agents[0].weights.size() * sizeof(float), 70'012'800u);  // the paper's 70 MB
}

TEST(ModelFileTest, SameModelGivesTheSameBytes) {
  test::TempDir dir;
  write_model_file(dir.file("a.h5"), test::valid_model());
  write_model_file(dir.file("b.h5"), test::valid_model());
  std::ifstream a(dir.file("a.h5"), std::ios::binary), b(dir.file("b.h5"), std::ios::binary);
  const std::string sa((std::istreambuf_iterator<char>(a)), {});
  const std::string sb((std::istreambuf_iterator<char>(b)), {});
  EXPECT_EQ(sa, sb);
}

std::vector<std::string> folder_entries(const test::TempDir& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    names.push_back(e.path().filename().string());
  }
  return names;
}

TEST(ModelFileTest, WritingIsAtomicAndLeavesNoTemporaryFile) {
  test::TempDir dir;
  write_model_file(dir.file("m.h5"), test::valid_model("cosine", 1));
  EXPECT_THAT(folder_entries(dir), testing::ElementsAre("m.h5"));
  // An invalid model is refused before anything is written: the old file survives intact.
  Model bad = test::valid_model("cosine", 2);
  bad.agents[0].weights[5] = NAN;
  EXPECT_THAT([&] { write_model_file(dir.file("m.h5"), bad); },
              testing::ThrowsMessage<Error>(HasSubstr("/agents/0/weights[5]: value nan")));
  EXPECT_THAT(folder_entries(dir), testing::ElementsAre("m.h5"));
  EXPECT_EQ(read_model_file(dir.file("m.h5")).agents[0].weights,
            test::valid_model("cosine", 1).agents[0].weights);
  // Overwriting replaces the whole file.
  write_model_file(dir.file("m.h5"), test::valid_model("cosine", 3));
  EXPECT_EQ(read_model_file(dir.file("m.h5")).agents[0].weights,
            test::valid_model("cosine", 3).agents[0].weights);
  EXPECT_THAT(folder_entries(dir), testing::ElementsAre("m.h5"));
}

TEST(ModelFileTest, WritingIntoAMissingFolderFailsCleanly) {
  EXPECT_THAT([] { write_model_file("/nonexistent-folder/m.h5", test::valid_model()); },
              testing::ThrowsMessage<Error>(HasSubstr("cannot create temporary file")));
}

TEST(ModelFileTest, ModelWithoutGoldenExamplesIsNotWritten) {
  test::TempDir dir;
  Model m = make_paper_model(Decomposition::kDecentralized, "cosine");
  EXPECT_THAT([&] { write_model_file(dir.file("m.h5"), m); },
              testing::ThrowsMessage<Error>(HasSubstr("needs at least one golden example")));
}

// ------------------------------------------------------------------------- rejection rules

void replace_i32(hid_t parent, const char* name, const std::vector<std::int32_t>& v) {
  H5Ldelete(parent, name, H5P_DEFAULT);
  const hsize_t n = v.size();
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  const hid_t set = H5Dcreate2(parent, name, H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT,
                               H5P_DEFAULT);
  H5Dwrite(set, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(set);
  H5Sclose(space);
}

void set_f32_element(hid_t file, const char* path, hsize_t row, hsize_t col, float value) {
  const hid_t set = H5Dopen2(file, path, H5P_DEFAULT);
  const hid_t space = H5Dget_space(set);
  const hsize_t start[2] = {row, col}, count[2] = {1, 1};
  H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr);
  const hid_t mem = H5Screate_simple(2, count, nullptr);
  H5Dwrite(set, H5T_NATIVE_FLOAT, mem, space, H5P_DEFAULT, &value);
  H5Sclose(mem);
  H5Sclose(space);
  H5Dclose(set);
}

void set_f64_attr(hid_t obj, const char* name, double value) {
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_DOUBLE, &value);
  H5Aclose(a);
  H5Sclose(space);
}

// Rewrites a dataset with a creation property list (chunking, filters, external storage).
void rewrite_f64_with(hid_t file, const char* group_path, const char* name, hid_t dcpl) {
  const hid_t g = H5Gopen2(file, group_path, H5P_DEFAULT);
  const hid_t old = H5Dopen2(g, name, H5P_DEFAULT);
  const hid_t space = H5Dget_space(old);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  std::vector<double> v(static_cast<std::size_t>(n));
  H5Dread(old, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(old);
  H5Ldelete(g, name, H5P_DEFAULT);
  const hid_t set = H5Dcreate2(g, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(set);
  H5Sclose(space);
  H5Gclose(g);
}

struct Rule {
  const char* name;
  std::function<void(hid_t file, const std::string& dir)> edit;
  const char* message;
};

class RejectionTest : public testing::TestWithParam<Rule> {};

TEST_P(RejectionTest, ReaderRefusesTheFileNamingTheField) {
  test::TempDir dir;
  const std::string path = dir.file("m.h5");
  write_model_file(path, test::valid_model());
  ASSERT_NO_THROW(read_model_file(path));  // the control: unedited, it is valid
  test::edit_h5(path, [&](hid_t f) { GetParam().edit(f, dir.path().string()); });
  EXPECT_THAT([&] { read_model_file(path); },
              testing::ThrowsMessage<Error>(
                  AllOf(HasSubstr(path + ": "), HasSubstr(GetParam().message))));
}

const std::vector<double> kNaNMin = {NAN, -70, -90, 0};

INSTANTIATE_TEST_SUITE_P(
    Rules, RejectionTest,
    testing::Values(
        Rule{"missing_group", [](hid_t f, auto&) { H5Ldelete(f, "golden", H5P_DEFAULT); },
             "/golden: missing group"},
        Rule{"extra_group",
             [](hid_t f, auto&) { H5Gclose(H5Gcreate2(f, "extra", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT)); },
             "/extra: unexpected group"},
        Rule{"missing_schema", [](hid_t f, auto&) { H5Adelete(f, "schema"); },
             "/.schema: missing attribute"},
        Rule{"wrong_schema", [](hid_t f, auto&) { set_string_attr(f, "schema", "onnx", false); },
             "/.schema: 'onnx' is not 'fsrl.policy'"},
        Rule{"unknown_version", [](hid_t f, auto&) { set_int_attr(f, "schema_version", 3); },
             "unknown schema version 3 (this runtime reads versions 1 to 2)"},
        Rule{"version_2_without_observes", [](hid_t f, auto&) { set_int_attr(f, "schema_version", 2); },
             "/agents/0/observes: missing dataset"},
        Rule{"version_as_float", [](hid_t f, auto&) { set_f64_attr(f, "schema_version", 1.0); },
             "/.schema_version: must be an integer"},
        Rule{"extra_root_attribute", [](hid_t f, auto&) { set_int_attr(f, "colour", 3); },
             "/.colour: unexpected attribute"},
        Rule{"missing_dataset", [](hid_t f, auto&) { H5Ldelete(f, "state/min", H5P_DEFAULT); },
             "/state/min: missing dataset"},
        Rule{"extra_dataset",
             [](hid_t f, auto&) {
               const hid_t g = H5Gopen2(f, "state", H5P_DEFAULT);
               replace_f64(g, "bonus", {1.0}, {1});
               H5Gclose(g);
             },
             "/state/bonus: unexpected dataset"},
        Rule{"attribute_on_dataset",
             [](hid_t f, auto&) {
               const hid_t d = H5Dopen2(f, "state/max", H5P_DEFAULT);
               set_int_attr(d, "note", 1);
               H5Dclose(d);
             },
             "/state/max.note: unexpected attribute"},
        Rule{"wrong_type_float",
             [](hid_t f, auto&) {
               const hid_t g = H5Gopen2(f, "state", H5P_DEFAULT);
               replace_i32(g, "min", {0, -70, -90, 0});
               H5Gclose(g);
             },
             "/state/min: stored type is not IEEE float64"},
        Rule{"weights_as_float64",
             [](hid_t f, auto&) {
               const hid_t g = H5Gopen2(f, "agents/1", H5P_DEFAULT);
               replace_f64(g, "weights", std::vector<double>(4290 * 15, 0.0), {4290, 15});
               H5Gclose(g);
             },
             "/agents/1/weights: stored type is not IEEE float32"},
        Rule{"wrong_shape",
             [](hid_t f, auto&) {
               const hid_t g = H5Gopen2(f, "state", H5P_DEFAULT);
               replace_f64(g, "max", {1, 2, 3}, {3});
               H5Gclose(g);
             },
             "/state/max: shape (3), expected (4)"},
        Rule{"wrong_rank",
             [](hid_t f, auto&) {
               const hid_t g = H5Gopen2(f, "golden", H5P_DEFAULT);
               replace_f64(g, "states", std::vector<double>(32, 0.0), {32});
               H5Gclose(g);
             },
             "/golden/states: must be an array of rank 2"},
        Rule{"nan_weight",
             [](hid_t f, auto&) { set_f32_element(f, "agents/2/weights", 10, 3, NAN); },
             "/agents/2/weights[173]: value nan is not finite"},
        Rule{"inf_weight",
             [](hid_t f, auto&) { set_f32_element(f, "agents/0/weights", 0, 0, -INFINITY); },
             "/agents/0/weights[0]: value -inf is not finite"},
        Rule{"nan_range",
             [](hid_t f, auto&) {
               const hid_t g = H5Gopen2(f, "state", H5P_DEFAULT);
               replace_f64(g, "min", kNaNMin, {4});
               H5Gclose(g);
             },
             "/state/min[0]: value nan is not finite"},
        Rule{"negative_count",
             [](hid_t f, auto&) {
               const hid_t g = H5Gopen2(f, "state", H5P_DEFAULT);
               replace_i32(g, "count", {-3, 11, 13, 2});
               H5Gclose(g);
             },
             "/state/count[0]: continuous dimension 'rho' has -3 cores"},
        Rule{"absurd_count",
             [](hid_t f, auto&) {
               const hid_t g = H5Gopen2(f, "state", H5P_DEFAULT);
               replace_i32(g, "count", {2000000000, 11, 13, 2});
               H5Gclose(g);
             },
             "/state/count: the product of counts exceeds 16777216 features"},
        Rule{"max_not_above_min",
             [](hid_t f, auto&) {
               const hid_t g = H5Gopen2(f, "state", H5P_DEFAULT);
               replace_f64(g, "max", {0, 70, 90, 1}, {4});
               H5Gclose(g);
             },
             "/state/max[0]: 0 is not above min 0"},
        Rule{"discrete_range",
             [](hid_t f, auto&) {
               const hid_t g = H5Gopen2(f, "state", H5P_DEFAULT);
               replace_f64(g, "max", {800, 70, 90, 5}, {4});
               H5Gclose(g);
             },
             "/state/min[3]: discrete dimension 'phaseType' must span 0 to count - 1 = 1"},
        Rule{"negative_sigma",
             [](hid_t f, auto&) {
               const hid_t g = H5Gopen2(f, "basis", H5P_DEFAULT);
               set_f64_attr(g, "sigma", -0.5);
               H5Gclose(g);
             },
             "/basis.sigma: -0.5 is not a positive finite number"},
        Rule{"nan_width",
             [](hid_t f, auto&) {
               const hid_t g = H5Gopen2(f, "basis", H5P_DEFAULT);
               set_f64_attr(g, "width", NAN);
               H5Gclose(g);
             },
             "/basis.width: nan is not a positive finite number"},
        Rule{"normalised_not_boolean",
             [](hid_t f, auto&) {
               const hid_t g = H5Gopen2(f, "basis", H5P_DEFAULT);
               set_int_attr(g, "normalised", 5);
               H5Gclose(g);
             },
             "/basis.normalised: 5 is neither 0 nor 1"},
        Rule{"soft_link",
             [](hid_t f, auto&) {
               H5Ldelete(f, "golden", H5P_DEFAULT);
               H5Lcreate_soft("/state", f, "golden", H5P_DEFAULT, H5P_DEFAULT);
             },
             "/golden' is a soft link"},
        Rule{"external_link",
             [](hid_t f, const std::string& dir) {
               H5Ldelete(f, "golden", H5P_DEFAULT);
               H5Lcreate_external((dir + "/other.h5").c_str(), "/golden", f, "golden",
                                  H5P_DEFAULT, H5P_DEFAULT);
             },
             "/golden' is an external link"},
        Rule{"variable_length_string",
             [](hid_t f, auto&) {
               const hid_t g = H5Gopen2(f, "basis", H5P_DEFAULT);
               set_string_attr(g, "kernel", "cosine", true);
               H5Gclose(g);
             },
             "/basis.kernel: variable-length strings are not allowed"},
        Rule{"chunked_filtered",
             [](hid_t f, auto&) {
               const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
               const hsize_t chunk = 2;
               H5Pset_chunk(dcpl, 1, &chunk);
               H5Pset_deflate(dcpl, 6);
               rewrite_f64_with(f, "state", "min", dcpl);
               H5Pclose(dcpl);
             },
             "/state/min: storage layout must be contiguous or compact"},
        Rule{"external_storage",
             [](hid_t f, const std::string& dir) {
               const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
               H5Pset_external(dcpl, (dir + "/raw.bin").c_str(), 0, 4 * 8);
               rewrite_f64_with(f, "state", "min", dcpl);
               H5Pclose(dcpl);
             },
             "/state/min: external storage is not allowed"},
        Rule{"unknown_kind",
             [](hid_t f, auto&) {
               const hid_t g = H5Gopen2(f, "state", H5P_DEFAULT);
               H5Ldelete(g, "kind", H5P_DEFAULT);
               const hid_t type = H5Tcopy(H5T_C_S1);
               H5Tset_size(type, 11);
               const hsize_t n = 4;
               const hid_t space = H5Screate_simple(1, &n, nullptr);
               const hid_t set = H5Dcreate2(g, "kind", type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
               const char data[44] = "continuous\0continuous\0continuous\0fuzzy";
               H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
               H5Dclose(set);
               H5Sclose(space);
               H5Tclose(type);
               H5Gclose(g);
             },
             "/state/kind[3]: 'fuzzy' is neither 'continuous' nor 'discrete'"},
        Rule{"agents_not_numbered",
             [](hid_t f, auto&) { H5Lmove(f, "agents/1", f, "agents/7", H5P_DEFAULT, H5P_DEFAULT); },
             "/agents/1: missing group"},
        Rule{"golden_action_out_of_range",
             [](hid_t f, auto&) {
               const hid_t set = H5Dopen2(f, "golden/actions", H5P_DEFAULT);
               std::vector<std::int32_t> a(24, 0);
               a[4] = 15;  // agent vy has 15 actions: 0..14
               H5Dwrite(set, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, a.data());
               H5Dclose(set);
             },
             "/golden/actions[1][1]: 15 is not an action of agent 'vy'"},
        Rule{"golden_nan_q",
             [](hid_t f, auto&) {
               const hid_t g = H5Gopen2(f, "golden", H5P_DEFAULT);
               std::vector<double> q(8 * 48, 0.0);
               q[50] = NAN;
               replace_f64(g, "q_values", q, {8, 48});
               H5Gclose(g);
             },
             "/golden/q_values[50]: value nan is not finite"},
        Rule{"provenance_wrong_type",
             [](hid_t f, auto&) {
               const hid_t g = H5Gopen2(f, "provenance", H5P_DEFAULT);
               set_string_attr(g, "seed", "seven", false);
               H5Gclose(g);
             },
             "/provenance.seed: must be an integer"},
        Rule{"non_scalar_attribute",
             [](hid_t f, auto&) {
               H5Adelete(f, "schema_version");
               const hsize_t n = 2;
               const hid_t space = H5Screate_simple(1, &n, nullptr);
               const hid_t a = H5Acreate2(f, "schema_version", H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT);
               const std::int32_t v[2] = {1, 1};
               H5Awrite(a, H5T_NATIVE_INT32, v);
               H5Aclose(a);
               H5Sclose(space);
             },
             "/.schema_version: attribute must be a scalar"}),
    [](const testing::TestParamInfo<Rule>& p) { return std::string(p.param.name); });

TEST(ModelFileTest, RefusesFilesThatAreNotModelsAtAll) {
  test::TempDir dir;
  EXPECT_THAT([&] { read_model_file(dir.file("absent.h5")); },
              testing::ThrowsMessage<Error>(HasSubstr("absent.h5: cannot open model file: no such file")));
  std::ofstream(dir.file("empty.h5")).close();
  EXPECT_THAT([&] { read_model_file(dir.file("empty.h5")); },
              testing::ThrowsMessage<Error>(HasSubstr("empty.h5: not a model file: the file is empty")));
  std::ofstream(dir.file("text.h5")) << "rho,gamma,phi\n1,2,3\n";
  EXPECT_THAT([&] { read_model_file(dir.file("text.h5")); },
              testing::ThrowsMessage<Error>(HasSubstr("text.h5: not a model file: no HDF5 signature")));
  EXPECT_THAT([&] { read_model_file(dir.path().string()); },
              testing::ThrowsMessage<Error>(HasSubstr("not a regular file")));
}

// The file is opened once and what was opened is checked and read: a FIFO or a device is
// refused at once (never a blocking open), a NUL byte in the path is refused, not cut there.
TEST(ModelFileTest, RefusesFifosDevicesAndNulPathsWithoutBlocking) {
  test::TempDir dir;
  ASSERT_EQ(::mkfifo(dir.file("fifo.h5").c_str(), 0600), 0);
  auto refused_in_time = [](const std::string& path) {
    auto f = std::async(std::launch::async, [path] {
      try {
        read_model_file(path);
      } catch (const Error& e) {
        return std::string(e.what());
      }
      return std::string("accepted");
    });
    if (f.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
      std::fprintf(stderr, "read_model_file(%s) blocks\n", path.c_str());
      std::_Exit(1);  // the thread cannot be joined
    }
    return f.get();
  };
  EXPECT_THAT(refused_in_time(dir.file("fifo.h5")), HasSubstr("fifo.h5: cannot open model file: not a regular file"));
  EXPECT_THAT(refused_in_time("/dev/zero"), HasSubstr("/dev/zero: cannot open model file: not a regular file"));
  write_model_file(dir.file("m.h5"), test::valid_model());
  std::string with_nul = dir.file("m.h5");
  with_nul.push_back('\0');
  with_nul += "ignored";
  EXPECT_THAT(refused_in_time(with_nul), HasSubstr("the path holds a NUL byte"));
}

// A FIFO and a model renamed over the same path, again and again, while it is read: each read
// gives the model or refuses the FIFO, and none blocks (checking the path, then opening it again,
// blocked forever in 3 of 3 tries).
TEST(ModelFileTest, AFifoRenamedInWhileReadingNeverBlocks) {
  test::TempDir dir;
  write_model_file(dir.file("model.src"), test::valid_model());
  std::atomic<bool> stop{false};
  std::thread swapper([&] {
    for (int i = 0; !stop; ++i) {
      const std::string tmp = dir.file("tmp" + std::to_string(i % 2));
      if (i % 2) {
        ::mkfifo(tmp.c_str(), 0600);
      } else {
        std::filesystem::copy_file(dir.file("model.src"), tmp, std::filesystem::copy_options::overwrite_existing);
      }
      std::rename(tmp.c_str(), dir.file("m.h5").c_str());
    }
  });
  while (!std::filesystem::exists(std::filesystem::symlink_status(dir.file("m.h5")))) std::this_thread::yield();
  auto reads = std::async(std::launch::async, [&] {
    int models = 0, fifos = 0, others = 0;
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(1500);
    while (std::chrono::steady_clock::now() < until || models == 0 || fifos == 0) {
      try {
        read_model_file(dir.file("m.h5"));
        ++models;
      } catch (const Error& e) {
        const bool fifo = std::string(e.what()).find("not a regular file") != std::string::npos;
        if (!fifo && others == 0) std::fprintf(stderr, "refused: %s\n", e.what());
        ++(fifo ? fifos : others);
      }
    }
    return std::array<int, 3>{models, fifos, others};
  });
  if (reads.wait_for(std::chrono::seconds(60)) != std::future_status::ready) {
    std::fprintf(stderr, "a read blocked on a FIFO renamed in\n");
    std::_Exit(1);
  }
  stop = true;
  swapper.join();
  const auto [models, fifos, others] = reads.get();
  EXPECT_GT(models, 0);
  EXPECT_GT(fifos, 0);
  EXPECT_EQ(others, 0);  // every read saw one whole file: the model or the FIFO
}

TEST(ModelFileTest, RefusesTruncatedFiles) {
  test::TempDir dir;
  write_model_file(dir.file("m.h5"), test::valid_model());
  const auto size = std::filesystem::file_size(dir.file("m.h5"));
  for (const double fraction : {0.999, 0.75, 0.5, 0.1}) {
    std::filesystem::copy_file(dir.file("m.h5"), dir.file("t.h5"),
                               std::filesystem::copy_options::overwrite_existing);
    std::filesystem::resize_file(dir.file("t.h5"), static_cast<std::uintmax_t>(static_cast<double>(size) * fraction));
    EXPECT_THROW(read_model_file(dir.file("t.h5")), Error) << fraction;
  }
}

}  // namespace
}  // namespace fsrl
