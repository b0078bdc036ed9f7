#include <gtest/gtest.h>

#include "orchard_common/data_file.hpp"

using orchard_common::DataFileError;
using orchard_common::DataNode;

namespace {
// Runs f, expects a DataFileError and returns it.
template <typename F>
DataFileError expectError(F f) {
  try {
    f();
  } catch (const DataFileError& e) {
    return e;
  }
  ADD_FAILURE() << "no DataFileError thrown";
  return DataFileError("", 0, "", "", "");
}
}  // namespace

TEST(DataNode, ReadsValidValues) {
  const auto n = DataNode::loadString("a: 1.5\nb: [1, 2]\nc: text\nd: 7\ne: true\n", "t.yaml");
  EXPECT_DOUBLE_EQ(n["a"].asDouble(), 1.5);
  EXPECT_DOUBLE_EQ(n["b"].asPoint2().y(), 2.0);
  EXPECT_EQ(n["c"].asString(), "text");
  EXPECT_EQ(n["d"].asInt(0, 10), 7);
  EXPECT_TRUE(n["e"].asBool());
  EXPECT_DOUBLE_EQ(n.get("missing", 3.0), 3.0);
  EXPECT_FALSE(n.optional("missing").has_value());
}

TEST(DataNode, ErrorNamesFileFieldValueAndLine) {
  const auto n = DataNode::loadString("rows:\n  - id: r1\n    spacing: -2\n", "maps/m.yaml");
  const auto e = expectError([&] { n["rows"].at(0)["spacing"].asDouble(0.1, 10.0); });
  EXPECT_EQ(e.file(), "maps/m.yaml");
  EXPECT_EQ(e.field(), "rows[0].spacing");
  EXPECT_EQ(e.value(), "'-2'");
  EXPECT_EQ(e.line(), 3);
  EXPECT_NE(std::string(e.what()).find("maps/m.yaml:3: rows[0].spacing = '-2'"), std::string::npos)
      << e.what();
}

TEST(DataNode, MissingFieldIsNamed) {
  const auto n = DataNode::loadString("a: {b: 1}\n", "x.yaml");
  const auto e = expectError([&] { n["a"]["c"]; });
  EXPECT_EQ(e.field(), "a.c");
  EXPECT_NE(e.reason().find("missing"), std::string::npos);
}

TEST(DataNode, RejectsNonNumbersAndNonFinite) {
  const auto n = DataNode::loadString("a: 1.5m\nb: .nan\nc: 2.5\nd: [1]\n", "x.yaml");
  EXPECT_EQ(expectError([&] { n["a"].asDouble(); }).field(), "a");
  EXPECT_EQ(expectError([&] { n["b"].asDouble(); }).field(), "b");
  EXPECT_EQ(expectError([&] { n["c"].asInt(); }).field(), "c");
  EXPECT_EQ(expectError([&] { n["d"].asPoint2(); }).field(), "d");
}

TEST(DataNode, UnknownFieldsAreRejected) {
  const auto n = DataNode::loadString("name: x\nnmae: y\n", "x.yaml");
  const auto e = expectError([&] { n.allowOnly({"name"}); });
  EXPECT_EQ(e.field(), "nmae");
  EXPECT_EQ(e.line(), 2);
}

TEST(DataNode, SyntaxErrorAndMissingFile) {
  const auto e = expectError([] { DataNode::loadString("a: [1, 2\n", "bad.yaml"); });
  EXPECT_EQ(e.file(), "bad.yaml");
  EXPECT_NE(e.reason().find("YAML syntax"), std::string::npos);
  const auto f = expectError([] { DataNode::loadFile("/nonexistent/x.yaml"); });
  EXPECT_EQ(f.file(), "/nonexistent/x.yaml");
  EXPECT_NE(f.reason().find("cannot open"), std::string::npos);
  EXPECT_THROW(DataNode::loadString("- 1\n- 2\n", "list.yaml"), DataFileError);
}

TEST(DataNode, SequenceBounds) {
  const auto n = DataNode::loadString("p: [[0, 0], [1, 0]]\n", "x.yaml");
  EXPECT_EQ(n["p"].asPoints2(2).size(), 2u);
  EXPECT_EQ(expectError([&] { n["p"].asPoints2(3); }).field(), "p");
  EXPECT_EQ(expectError([&] { n["p"].at(5); }).field(), "p");
}

TEST(ResolvePath, RelativeToFile) {
  EXPECT_EQ(orchard_common::resolvePath("m.yaml", "/a/b/s.yaml"), "/a/b/m.yaml");
  EXPECT_EQ(orchard_common::resolvePath("/abs.yaml", "/a/b/s.yaml"), "/abs.yaml");
}
