// Replays the fuzzing corpus kept in fuzz/regressions/<harness>/ (seeds and every input a
// fuzzer once found to crash or hang) through the same harness bodies the fuzzers run: each
// must be parsed or rejected with a psmc::Error, never crash or throw anything else.
#define PSMC_FUZZ_NO_MAIN
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "../fuzz/fuzz_actuators.cpp"
#include "../fuzz/fuzz_csv.cpp"
#include "../fuzz/fuzz_params.cpp"
#include "../fuzz/fuzz_scenario.cpp"
#include "../fuzz/fuzz_set.cpp"
#include "../fuzz/fuzz_urdf.cpp"

namespace {

// Every file of fuzz/regressions/<dir>, replayed through harness; returns the count.
template <class Harness>
int replay(const std::string& dir, Harness harness) {
  const std::filesystem::path root = std::filesystem::path(PSMC_SOURCE_DIR) / "fuzz" / "regressions" / dir;
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(root)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NO_THROW(harness(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size())) << entry.path();
    ++n;
  }
  return n;
}

}  // namespace

TEST(FuzzRegressions, Urdf) { EXPECT_GE(replay("urdf", fuzz_urdf), 1); }
TEST(FuzzRegressions, Actuators) { EXPECT_GE(replay("actuators", fuzz_actuators), 1); }
TEST(FuzzRegressions, ControllerParams) { EXPECT_GE(replay("params", fuzz_params), 1); }
TEST(FuzzRegressions, Scenario) { EXPECT_GE(replay("scenario", fuzz_scenario), 1); }
TEST(FuzzRegressions, SetOverrides) { EXPECT_GE(replay("set", fuzz_set), 1); }
TEST(FuzzRegressions, CsvReference) { EXPECT_GE(replay("csv", fuzz_csv), 1); }

TEST(FuzzRegressions, SeedsAreAccepted) {
  // the seeds are valid inputs: the harness path that parses them must not throw at all
  const std::string dir = std::string(PSMC_SOURCE_DIR) + "/scenarios";
  EXPECT_NO_THROW(psmc::io::load_scenario(dir + "/step.yaml"));
  EXPECT_NO_THROW(psmc::io::load_default_robot());
}

// ---- findings of the fuzz campaign (docs/hardening.md), each as a direct check --------------

// Expects parse(text) to throw an InputError that names `file` and contains `words`.
template <class Parse>
void expect_input_error(Parse parse, const std::string& text, const std::string& file, const std::string& words) {
  try {
    parse(text);
    ADD_FAILURE() << "accepted: " << text;
  } catch (const psmc::InputError& e) {
    EXPECT_EQ(e.file, file) << text;
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an InputError for " << text << ": " << e.what();
  }
}

TEST(FuzzFindings, AKeyThatIsAListOrAMappingIsAnInputError) {
  // fuzz_params found `? :` (a mapping as a key): yaml-cpp's bad conversion escaped as an
  // "internal error" without the file; every reader's only_keys now rejects it by name
  const psmc::Model model = psmc::io::load_default_robot();
  auto params = [&](const std::string& text) {
    psmc::io::parse_controller_params(psmc::io::load_yaml_string(text, "p.yaml"), model, psmc::default_params(model));
  };
  auto scenario = [&](const std::string& text) {
    psmc::io::parse_scenario(text, "s.yaml", std::string(PSMC_SOURCE_DIR) + "/scenarios");
  };
  for (const std::string text : {"? :\n", "[a, b]: 1\n", "{kind: pd}: 1\n", "kind: pd\n? [lambda]\n: 1\n"})
    expect_input_error(params, text, "p.yaml", "as a key");
  auto actuators = [&](const std::string& text) {
    psmc::Model m = model;
    psmc::io::parse_actuators(m, text, "a.yaml");
  };
  expect_input_error(actuators, "{[]}", "a.yaml", "got a list as a key");  // fuzz_actuators, minimised
  expect_input_error(actuators, "{}:", "a.yaml", "got a mapping as a key");
  expect_input_error(scenario, "duration: 1\n[a, b]: 1\n", "s.yaml", "expected a key name, got a list as a key");
  expect_input_error(scenario, "duration: 1\ncontroller: {{kind: pd}: 1}\n", "s.yaml", "got a mapping as a key");
}

TEST(FuzzFindings, UrdfThatIsNotUtf8TextIsRejectedBeforeTheXmlParser) {
  // fuzz_urdf found a URDF ending in a UTF-8 lead byte (0xD6): TinyXML 2.6.2 steps over the
  // two-byte character and reads past the end of the text (an ASan heap-buffer-overflow
  // when what it read was copied); the reader now rejects such text and says where
  auto urdf = [](const std::string& text) { psmc::io::parse_urdf_chain(text, "r.urdf"); };
  const std::string head = "<robot name=\"r\">\n<link name=\"a\"><inertial><mass value=\"1";
  expect_input_error(urdf, head + "\xd6", "r.urdf", "line 2 has a byte that is not UTF-8 text (byte 57)");
  expect_input_error(urdf, head + "\xe2\x82", "r.urdf", "not UTF-8");        // 3-byte sequence cut short
  expect_input_error(urdf, head + "\xc0\xaf\"/>", "r.urdf", "not UTF-8");    // overlong '/'
  expect_input_error(urdf, head + "\xed\xa0\x80\"/>", "r.urdf", "not UTF-8");  // a UTF-16 surrogate
  expect_input_error(urdf, head + std::string(1, '\0') + "\"/>", "r.urdf", "a NUL byte (byte 57)");
  // well-formed multi-byte text still reaches the parser: the error is then urdfdom's, not ours
  expect_input_error(urdf, head + "\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80", "r.urdf", "not a valid URDF");
  try {
    urdf(head + "\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80");
  } catch (const psmc::InputError& e) {
    EXPECT_EQ(std::string(e.what()).find("UTF-8"), std::string::npos) << e.what();
  }
}

TEST(FuzzFindings, UrdfJointsThatDoNotFormATreeAreRejectedBeforeUrdfdom) {
  // fuzz_urdf found a joint whose child is its own parent: urdfdom links the link to itself
  // through a shared pointer and leaks it (LeakSanitizer); any loop of joints does the same
  auto urdf = [](const std::string& text) { psmc::io::parse_urdf_chain(text, "r.urdf"); };
  auto joint = [](const std::string& name, const std::string& parent, const std::string& child) {
    return "<joint name=\"" + name + "\" type=\"revolute\"><parent link=\"" + parent + "\"/><child link=\"" + child +
           "\"/><axis xyz=\"0 0 1\"/><limit effort=\"5\" velocity=\"1\"/></joint>";
  };
  const std::string links = "<link name=\"base\"/><link name=\"a\"/><link name=\"b\"/>";
  auto robot = [&](const std::string& joints) { return "<robot name=\"r\">" + links + joints + "</robot>"; };
  expect_input_error(urdf, robot(joint("j", "a", "a")), "r.urdf", "link 'a' is both its parent and its child");
  expect_input_error(urdf, robot(joint("j1", "base", "a") + joint("j2", "a", "b") + joint("j3", "b", "a")), "r.urdf",
                     "is already the child of another joint");
  expect_input_error(urdf, robot(joint("j1", "a", "b") + joint("j2", "b", "a")), "r.urdf",
                     "the joints form a loop through this link");
  try {
    urdf(robot(joint("j", "a", "a")));
  } catch (const psmc::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("<joint name=\"j\">"), std::string::npos) << e.what();
  }
  // a tree still reaches urdfdom and the chain reader
  EXPECT_NO_THROW(urdf("<robot name=\"r\"><link name=\"base\"/><link name=\"a\"><inertial><mass value=\"1\"/>"
                       "<inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/></inertial></link>" +
                       joint("j1", "base", "a") + "</robot>"));
}

TEST(FuzzFindings, WithTheDesignOffAChangedRobotNeedsItsGains) {
  // the fuzz harnesses read scenarios with the gain design off: a robot that is not compact4
  // and leaves gains out is refused by name; with every gain given it is read as usual
  const psmc::io::ScenarioReadOptions off{false};
  const std::string dir = std::string(PSMC_SOURCE_DIR) + "/scenarios";
  const std::string text = "duration: 0.1\nmodel: {K_t: [1e4, 1e4, 2e4, 2e4]}\n";
  expect_input_error([&](const std::string& t) { psmc::io::parse_scenario(t, "s.yaml", dir, {}, off); }, text,
                     "s.yaml", "give K_P, K_D, D_a and lambda");
  const psmc::Scenario sc = psmc::io::parse_scenario(
      text + "controller: {K_P: 200, K_D: 50, D_a: 20, lambda: 0.1}\n", "s.yaml", dir, {}, off);
  EXPECT_EQ(sc.controller.K_P[3], 200.0);
  EXPECT_EQ(sc.model.K_t[3], 2e4);
  // compact4 itself keeps the paper's defaults
  EXPECT_EQ(psmc::io::parse_scenario("duration: 0.1\n", "s.yaml", dir, {}, off).controller.K_P[0], 200.0);
}
