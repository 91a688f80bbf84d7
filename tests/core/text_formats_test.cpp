// The one CSV quoting and HTML escaping (lib/core): exact bytes, since per_frame.csv,
// alignment.csv and the HTML reports depend on them.
#include <gtest/gtest.h>

#include "core/csv.h"
#include "core/html_escape.h"

using hdc::core::csv_field;
using hdc::core::csv_row;
using hdc::core::html_escape;

TEST(CoreCsv, PlainFieldsUnchanged) {
  EXPECT_EQ(csv_field(""), "");
  EXPECT_EQ(csv_field("scene_01/0042"), "scene_01/0042");
  EXPECT_EQ(csv_field("a b;c"), "a b;c");
}

TEST(CoreCsv, QuotesCommaQuoteAndLineBreaks) {
  EXPECT_EQ(csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(csv_field("line\nbreak"), "\"line\nbreak\"");
  EXPECT_EQ(csv_field("cr\rhere"), "\"cr\rhere\"");
  EXPECT_EQ(csv_field("\""), "\"\"\"\"");
}

TEST(CoreCsv, RowJoinsAndTerminates) {
  EXPECT_EQ(csv_row({}), "\n");
  EXPECT_EQ(csv_row({"a", "", "b,c"}), "a,,\"b,c\"\n");
}

TEST(CoreHtml, EscapesTheFiveSpecials) {
  EXPECT_EQ(html_escape("plain text 1.5"), "plain text 1.5");
  EXPECT_EQ(html_escape("<a href=\"x\">&'</a>"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;&lt;/a&gt;");
  EXPECT_EQ(html_escape("&amp;"), "&amp;amp;");
}
