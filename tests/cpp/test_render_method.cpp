// The render methods are one table (prt/render_method.h): names parse back to their
// methods, values are unique, and the shader defines carry every method's value.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "prt/render_method.h"

TEST(RenderMethod, NamesParseBackAndValuesAreUnique) {
  std::set<int> values;
  std::set<std::string> names;
  for (const prt::RenderMethodName& entry : prt::kRenderMethods) {
    EXPECT_EQ(prt::parse_render_method(entry.name), entry.method) << entry.name;
    EXPECT_STREQ(prt::render_method_name(entry.method), entry.name);
    EXPECT_TRUE(values.insert(int(entry.method)).second) << "duplicate value for " << entry.name;
    EXPECT_TRUE(names.insert(entry.name).second) << "duplicate name " << entry.name;
  }
  EXPECT_FALSE(prt::parse_render_method("phong").has_value());
  EXPECT_EQ(int(prt::RenderMethod::raw), 0);
}

TEST(RenderMethod, ShaderDefinesHoldEveryValue) {
  const std::string defines = prt::render_method_glsl_defines();
  for (const prt::RenderMethodName& entry : prt::kRenderMethods) {
    const std::string line = std::string("#define ") + entry.define + " " + std::to_string(int(entry.method)) + "\n";
    EXPECT_NE(defines.find(line), std::string::npos) << line;
  }
}
