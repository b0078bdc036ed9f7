// The constraint model loader (config/tractor_model.yaml = SPEC.md Table 1) and its errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "orchard_common/data_file.hpp"
#include "orchard_localisation/constraint_model.hpp"

using orchard_common::DataFileError;
using orchard_common::DataNode;
using orchard_localisation::ConstraintModel;
using orchard_localisation::ModelVariantError;

namespace {

const std::string kModel = std::string(ORCHARD_CONFIG_DIR) + "/tractor_model.yaml";

const char* kSmall = R"(
unknowns: [x, y]
known: [z]
sensors: [s1, s2]
semantic_states: [a, b]
constraints:
  - {name: e1, variables: [x, y]}
  - {name: e2, variables: [x, z], sensor: s1, dropped_in: [a]}
  - {name: e3, variables: [y], sensor: s2, differential: true}
)";

ConstraintModel fromText(const std::string& text) {
  return ConstraintModel::fromNode(DataNode::loadString(text, "model.yaml"));
}

std::vector<std::string> namesOf(const ConstraintModel& m) {
  std::vector<std::string> out;
  for (const auto& c : m.constraints()) out.push_back(c.name);
  return out;
}

// Replaces `from` by `to` once in kSmall and expects a DataFileError whose message names
// the file, the field and the value.
void expectError(const std::string& from, const std::string& to, const std::string& field,
                 const std::string& value) {
  std::string text = kSmall;
  const auto pos = text.find(from);
  ASSERT_NE(pos, std::string::npos) << from;
  text.replace(pos, from.size(), to);
  try {
    fromText(text);
    FAIL() << "no error for " << to;
  } catch (const DataFileError& e) {
    EXPECT_EQ(e.file(), "model.yaml");
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_EQ(e.value(), "'" + value + "'") << e.what();  // valueText() quotes scalars
    EXPECT_NE(std::string(e.what()).find("model.yaml"), std::string::npos);
  }
}

}  // namespace

TEST(ConstraintModel, ShippedTractorModelIsTable1) {
  // The shipped file: Table 1 and c7 (the wheel-difference kinematics), an extension.
  const ConstraintModel full = ConstraintModel::loadFile(kModel);
  ASSERT_EQ(full.constraints().size(), 14u);
  EXPECT_EQ(full.constraints()[6].name, "c7");
  EXPECT_TRUE(full.constraints()[6].extension);
  EXPECT_EQ(full.constraints()[6].equation, "odometry_rotation_wheels");
  EXPECT_EQ(full.constraints()[6].variables, (std::vector<std::string>{"rho_b", "dL"}));
  EXPECT_THROW(full.without({"c9"}), ModelVariantError);
  const ConstraintModel m = full.withoutExtensions();
  EXPECT_EQ(m.unknowns(),
            (std::vector<std::string>{"dL", "theta", "R", "psi", "u_b", "u_g", "rho_b", "r"}));
  EXPECT_EQ(namesOf(m), (std::vector<std::string>{"c1", "c2", "c3", "c4", "c5", "c6", "m1", "m2",
                                                  "m3", "m4", "m5", "m6", "m7"}));
  EXPECT_EQ(m.sensors(), (std::vector<std::string>{"encoder", "steering", "gps", "gyro", "laser"}));
  const auto& c = m.constraints();
  EXPECT_EQ(c[6].sensor, "encoder");
  EXPECT_EQ(c[7].sensor, "steering");
  EXPECT_EQ(c[8].sensor, "gps");
  EXPECT_EQ(c[9].sensor, "gyro");
  for (int i = 10; i < 13; ++i) {
    EXPECT_EQ(c[i].sensor, "laser");
    EXPECT_NE(std::find(c[i].dropped_in.begin(), c[i].dropped_in.end(), "headland"),
              c[i].dropped_in.end());
  }
  for (int i = 0; i < 6; ++i) EXPECT_TRUE(c[i].sensor.empty()) << c[i].name;
  EXPECT_TRUE(c[3].differential);  // c4, c5 integrate
  EXPECT_TRUE(c[4].differential);
  EXPECT_FALSE(c[0].differential);
  // c2 = rotation of u_b by psi into the ground frame: u_g, u_b, psi.
  EXPECT_EQ(c[1].variables, (std::vector<std::string>{"u_g", "u_b", "psi"}));
}

TEST(ConstraintModel, VariantsDropAbsentSensorsAndStateConstraints) {
  const ConstraintModel m = fromText(kSmall);
  EXPECT_EQ(namesOf(m.variant({"s1", "s2"})), (std::vector<std::string>{"e1", "e2", "e3"}));
  EXPECT_EQ(namesOf(m.variant({"s2"})), (std::vector<std::string>{"e1", "e3"}));
  EXPECT_EQ(namesOf(m.variant({"s1", "s2"}, "a")), (std::vector<std::string>{"e1", "e3"}));
  EXPECT_EQ(namesOf(m.variant({"s1", "s2"}, "b")), (std::vector<std::string>{"e1", "e2", "e3"}));
  EXPECT_EQ(namesOf(m.variant({})), (std::vector<std::string>{"e1"}));
  EXPECT_THROW(m.variant({"s1", "gps"}), ModelVariantError);
  EXPECT_THROW(m.variant({"s1"}, "headland"), ModelVariantError);
  try {
    m.variant({"lidar"});
  } catch (const ModelVariantError& e) {
    EXPECT_NE(std::string(e.what()).find("'lidar'"), std::string::npos) << e.what();
  }
  const ConstraintModel t = ConstraintModel::loadFile(kModel).withoutExtensions();
  EXPECT_EQ(t.variant(t.sensors(), "headland").constraints().size(), 10u);  // m5-m7 out
  EXPECT_EQ(t.variant(t.sensors(), "dense_trees").constraints().size(), 13u);
  EXPECT_EQ(t.variant({"encoder", "steering"}).constraints().size(), 8u);
}

TEST(ConstraintModel, LoaderErrorsNameFileFieldAndValue) {
  expectError("[x, z], sensor: s1", "[x, w], sensor: s1", "constraints[1].variables[1]", "w");
  expectError("name: e3", "name: e1", "constraints[2].name", "e1");
  expectError("sensor: s2", "sensor: gps", "constraints[2].sensor", "gps");
  expectError("dropped_in: [a]", "dropped_in: [headland]", "constraints[1].dropped_in[0]",
              "headland");
  expectError("unknowns: [x, y]", "unknowns: [x, y, x]", "unknowns[2]", "x");
  expectError("known: [z]", "known: [y]", "known[0]", "y");
  expectError("[x, y]}", "[x, x]}", "constraints[0].variables[1]", "x");
  expectError("sensors: [s1, s2]", "sensors: [s1, s2, s1]", "sensors[2]", "s1");
  expectError("[x, y]}", "[x, y], solvable_for: [z]}", "constraints[0].solvable_for[0]", "z");
  // A misspelt key is not ignored.
  try {
    fromText(std::string(kSmall) + "sensor: [s3]\n");
    FAIL();
  } catch (const DataFileError& e) {
    EXPECT_NE(std::string(e.what()).find("sensor"), std::string::npos);
  }
  EXPECT_THROW(fromText("unknowns: [x]\nconstraints: []\n"), DataFileError);
  EXPECT_THROW(ConstraintModel::loadFile("/nonexistent/model.yaml"), DataFileError);
}
