// fsrl/text.h: what counts as clean text, and how anything else is shown.
#include "fsrl/text.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace fsrl {
namespace {

using namespace std::string_literals;

TEST(TextTest, ValidUtf8FollowsRfc3629) {
  EXPECT_TRUE(is_valid_utf8(""));
  EXPECT_TRUE(is_valid_utf8("vtheta deg/s"));
  EXPECT_TRUE(is_valid_utf8("\xc3\xa9\xe2\x82\xac\xf0\x9f\xa4\x96"));  // e-acute, euro, robot
  EXPECT_TRUE(is_valid_utf8("\xf4\x8f\xbf\xbf"));                     // U+10FFFF
  EXPECT_FALSE(is_valid_utf8("\xff"));
  EXPECT_FALSE(is_valid_utf8("\xc0\xaf"));          // overlong '/'
  EXPECT_FALSE(is_valid_utf8("\xe0\x80\xaf"));      // overlong
  EXPECT_FALSE(is_valid_utf8("\xed\xa0\x80"));      // surrogate U+D800
  EXPECT_FALSE(is_valid_utf8("\xf4\x90\x80\x80"));  // above U+10FFFF
  EXPECT_FALSE(is_valid_utf8("\xe2\x82"));          // truncated
  EXPECT_FALSE(is_valid_utf8("a\x80"));             // stray continuation
}

TEST(TextTest, ProblemsNameTheByte) {
  EXPECT_EQ(text_problem("mm/s"), "");
  EXPECT_EQ(text_problem("x\0evil"s), "byte 1 is a control character (0x00)");
  EXPECT_EQ(text_problem("a\nb"), "byte 1 is a control character (0x0a)");
  EXPECT_EQ(text_problem("ab\x7f"), "byte 2 is a control character (0x7f)");
  EXPECT_EQ(text_problem("ok\xc3"), "byte 2 is not valid UTF-8");
  EXPECT_EQ(text_problem("tab\tbed"), "byte 3 is a control character (0x09)");
}

TEST(TextTest, EscapeMakesOnePrintableLine) {
  EXPECT_EQ(escape_text("plain"), "plain");
  EXPECT_EQ(escape_text("one\n[info] forged"), "one\\n[info] forged");
  EXPECT_EQ(escape_text("\x1b[2J\x01\\"), "\\x1b[2J\\x01\\\\");
  EXPECT_EQ(escape_text("\xc3\xa9t\xc3\xa9"), "\xc3\xa9t\xc3\xa9");
  EXPECT_EQ(escape_text("bad\xff\xc3"), "bad\\xff\\xc3");
  EXPECT_EQ(escape_text("keep\ttab"), "keep\ttab");
  EXPECT_EQ(escape_text(std::string(1000, 'x'), 4), "xxxx... (996 more bytes)");
  EXPECT_EQ(escape_text("\xc3\xa9", 1), "\\xc3... (1 more bytes)");  // no half character
}

TEST(TextTest, ShownTextEscapesOnlyWhatIsNotCleanAlready) {
  EXPECT_EQ(shown_text("'a\\nb.h5': refused"), "'a\\nb.h5': refused");  // escaped once, kept
  EXPECT_EQ(shown_text("a\nb"), "a\\nb");
  EXPECT_EQ(shown_text("bad\xff"), "bad\\xff");
  EXPECT_EQ(shown_text(std::string(20, 'x'), 8), "xxxxxxxx... (12 more bytes)");
}

TEST(TextTest, XmlTextEscapesTheFiveMarkupCharacters) {
  EXPECT_EQ(xml_text("a'b\"c<d>e&f"), "a&apos;b&quot;c&lt;d&gt;e&amp;f");
  EXPECT_EQ(xml_text("plain \xc3\xa9"), "plain \xc3\xa9");  // other bytes unchanged
  EXPECT_EQ(xml_text(""), "");
}

}  // namespace
}  // namespace fsrl
