#include "core/strings.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace jr {
namespace {

using Fields = std::vector<std::string>;

TEST(Strings, SplitCsvRecordQuotedFieldsAndEmptyEnds) {
  EXPECT_EQ(SplitCsvRecord("a,b,c"), (Fields{"a", "b", "c"}));
  EXPECT_EQ(SplitCsvRecord("a,,c,"), (Fields{"a", "", "c", ""}));
  EXPECT_EQ(SplitCsvRecord(""), (Fields{""}));
  EXPECT_EQ(SplitCsvRecord("1,\"x,y\",2\r"), (Fields{"1", "x,y", "2"}));
  // A JSON object as results.csv writes it: quoted, its quotes doubled.
  EXPECT_EQ(SplitCsvRecord(R"(id,"{""a.b"":0.3,""c"":1}",ok)"),
            (Fields{"id", R"({"a.b":0.3,"c":1})", "ok"}));
  EXPECT_EQ(SplitCsvRecord(R"("say ""hi""",x)"), (Fields{R"(say "hi")", "x"}));
  // A quote inside an unquoted field is kept as it is.
  EXPECT_EQ(SplitCsvRecord(R"(5"x,y)"), (Fields{R"(5"x)", "y"}));
}

}  // namespace
}  // namespace jr
