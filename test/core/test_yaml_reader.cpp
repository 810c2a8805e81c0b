#include <gtest/gtest.h>

#include "granular_hopper/core/yaml_reader.h"

namespace granular_hopper::core {
namespace {

std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(YamlReader, ReadsTypedValuesWithDefaults) {
  YamlReader r(ParseYaml("a: 1.5\nb: true\nc: fixed\nd: [1, 2.5]\n", "test"), "sec");
  EXPECT_EQ(r.Number("a", 0.0, Interval::Positive(), "m"), 1.5);
  EXPECT_EQ(r.Number("missing", 7.0, Interval::Positive(), "m"), 7.0);
  EXPECT_TRUE(r.Bool("b", false));
  EXPECT_EQ(r.String("c", "", {"fixed", "table"}), "fixed");
  EXPECT_EQ(r.NumberList("d", Interval::Any(), ""), (std::vector<double>{1.0, 2.5}));
  EXPECT_NO_THROW(r.RejectUnknownKeys());
}

TEST(YamlReader, UnknownKeySuggestsTheClosestKnownOne) {
  YamlReader r(ParseYaml("stifness: 3\n", "test"), "terrain.spring");
  r.Number("stiffness", 1.0, Interval::Positive(), "N/m");
  const std::string m = MessageOf([&] { r.RejectUnknownKeys(); });
  EXPECT_NE(m.find("'terrain.spring.stifness' is not a known key"), std::string::npos) << m;
  EXPECT_NE(m.find("did you mean 'stiffness'"), std::string::npos) << m;
}

TEST(YamlReader, WrongTypeAndRangeNameKeyAndValue) {
  YamlReader r(ParseYaml("k: abc\nm: -2\nflag: maybe\nmode: wobbly\n", "test"), "plate");
  EXPECT_EQ(MessageOf([&] { r.Number("k", 1.0, Interval::Positive(), "N/m"); }),
            "config 'plate.k' is 'abc'; expected a number");
  EXPECT_EQ(MessageOf([&] { r.Number("m", 1.0, Interval::Positive(), "kg"); }),
            "config 'plate.m' = -2 kg is out of range: expected (0, inf) kg");
  EXPECT_NE(MessageOf([&] { r.Bool("flag", true); }).find("expected true or false"), std::string::npos);
  EXPECT_NE(MessageOf([&] {
              r.String("mode", "fixed", {"fixed", "table"});
            }).find("expected one of: fixed, table"),
            std::string::npos);
  EXPECT_NE(MessageOf([&] { r.Number("absent", Interval::Positive(), "s"); }).find("is missing"), std::string::npos);
}

TEST(YamlReader, NonMappingSectionIsAnError) {
  EXPECT_THROW(YamlReader(ParseYaml("[1, 2]", "test"), "plate"), ConfigError);
}

TEST(YamlParse, SyntaxErrorNamesSourceAndLine) {
  const std::string m = MessageOf([] { ParseYaml("a: 1\nb: [1, 2\n", "'x.yaml'"); });
  EXPECT_NE(m.find("'x.yaml'"), std::string::npos) << m;
  EXPECT_NE(m.find("line"), std::string::npos) << m;
  EXPECT_THROW(LoadYamlFile("/nonexistent/file.yaml"), ConfigError);
}

TEST(YamlParse, AnEmptyConfigIsAnErrorNotAllDefaults) {
  for (const char* text : {"", "   \n", "# only a comment\n"}) {
    const std::string m = MessageOf([&] { ParseYaml(text, "'empty.yaml'"); });
    EXPECT_NE(m.find("'empty.yaml' holds no YAML"), std::string::npos) << m;
  }
}

TEST(YamlParse, AKeyWrittenTwiceIsNamedWithItsPathAndLine) {
  const std::string m = MessageOf([] { ParseYaml("plate:\n  mass: 1\n  length: 0.1\n  mass: 2\n", "'d.yaml'"); });
  EXPECT_NE(m.find("'plate.mass' is written twice in 'd.yaml' (line 4)"), std::string::npos) << m;
  // The same key in two sections is two keys.
  EXPECT_EQ(MessageOf([] { ParseYaml("a: {k: 1}\nb: {k: 2}\n", "t"); }), "");
  const std::string in_list = MessageOf([] { ParseYaml("terms:\n  - {name: x, name: y}\n", "t"); });
  EXPECT_NE(in_list.find("'terms[0].name' is written twice"), std::string::npos) << in_list;
}

TEST(YamlParse, ADirectoryGivenAsTheConfigIsNamed) {
  const std::string m = MessageOf([] { LoadYamlFile("/tmp"); });
  EXPECT_NE(m.find("'/tmp' is a directory; expected a YAML file"), std::string::npos) << m;
}

}  // namespace
}  // namespace granular_hopper::core
