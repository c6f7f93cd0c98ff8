// Tests of the readers' shared JSON parse (depth limit, duplicate keys) and of the text escaping
// used in messages and provenance (sysid/file_io.h, sysid/text.h).
#include "sysid/file_io.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "sysid/error.h"
#include "sysid/text.h"
#include "util/test_util.h"

namespace sysid {
namespace file_io_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

std::string ParseErrorOf(const std::string& text) {
  try {
    ParseJson(text, "f.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// Issue 16: ~150,000 nested arrays inside "provenance" crashed (stack overflow) in nlohmann's
// recursive copy; the parse itself must refuse them, at the first bracket past the limit.
TEST(FileIoTest, DeeplyNestedJsonIsRefusedAtTheLevelPastTheLimit) {
  const std::string deep = "{\"provenance\": " + std::string(150000, '[') +
                           std::string(150000, ']') + "}";
  const std::string e = ParseErrorOf(deep);
  // Level 1 is the object at column 1; level kMaxJsonDepth + 1 is the bracket at column
  // 16 + kMaxJsonDepth - 1 (the first '[' is at column 16, level 2).
  const std::string want = "f.json:1:" + std::to_string(16 + kMaxJsonDepth - 1) +
                           ": invalid JSON: values nested deeper than " +
                           std::to_string(kMaxJsonDepth) + " levels";
  EXPECT_EQ(e.rfind(want, 0), 0u) << e;
  // Exactly at the limit it parses.
  const int arrays = kMaxJsonDepth - 1;
  EXPECT_EQ(ParseErrorOf("{\"p\":" + std::string(arrays, '[') + std::string(arrays, ']') + "}"),
            "");
  EXPECT_NE(ParseErrorOf("{\"p\":" + std::string(arrays + 1, '[') + std::string(arrays + 1, ']') +
                         "}"),
            "");
  // Objects count like arrays.
  std::string objects;
  for (int k = 0; k < kMaxJsonDepth + 1; ++k) objects += "{\"a\":";
  objects += "1" + std::string(kMaxJsonDepth + 1, '}');
  EXPECT_NE(ParseErrorOf(objects).find("nested deeper"), std::string::npos);
}

// Issue 16: two "gamma" or two "sample_rate_hz" were accepted and the last one won.
TEST(FileIoTest, DuplicateKeyIsRefusedWhereItStands) {
  const std::string e = ParseErrorOf("{\"sample_rate_hz\": 1,\n \"x\": {\"gamma\": 1, \"gamma\": 2}}");
  EXPECT_EQ(e,
            "f.json:2:20: invalid JSON: key \"gamma\" appears twice in one object (only one may "
            "be given: remove the other)");
  // The same key in two different objects is fine, and so are equal keys in sibling objects.
  EXPECT_EQ(ParseErrorOf("{\"a\": {\"k\": 1}, \"b\": {\"k\": 2}, \"h\": [{\"k\": 1}, {\"k\": 2}]}"),
            "");
  // Escapes are decoded before comparing: "k" and "\u006b" are one key.
  EXPECT_EQ(ParseErrorOf("{\"k\": 1, \"\\u006b\": 2}").rfind("f.json:1:10: invalid JSON: key \"k\" appears twice", 0), 0u);
  // A key with escaped quotes is located at its opening quote.
  EXPECT_EQ(ParseErrorOf("{\"a\\\"b\": 1, \"a\\\"b\": 2}").rfind("f.json:1:13: invalid JSON: key \"a\"b\"", 0), 0u)
      << ParseErrorOf("{\"a\\\"b\": 1, \"a\\\"b\": 2}");
}

TEST(FileIoTest, SyntaxErrorsKeepTheirLocation) {
  const std::string e = ParseErrorOf("{\n  \"a\": [1, 2,]\n}");
  EXPECT_EQ(e.rfind("f.json:2:14: invalid JSON: syntax error", 0), 0u) << e;
}

// Issue 16: a symbolic link given as an output became a regular file.
TEST(FileIoTest, WriteFileAtomicReplacesALinksTargetAndKeepsTheLink) {
  flapkit_test::TempDir dir;
  flapkit_test::WriteText(dir.File("target.txt"), "old");
  ::chmod(dir.File("target.txt").c_str(), 0640);
  std::filesystem::create_symlink("target.txt", dir.File("link.txt"));
  WriteFileAtomic(dir.File("link.txt"), "new");
  EXPECT_TRUE(std::filesystem::is_symlink(dir.File("link.txt")));
  EXPECT_EQ(flapkit_test::ReadBytes(dir.File("target.txt")), "new");
  struct stat st {};
  ASSERT_EQ(::stat(dir.File("target.txt").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u) << "the replaced file keeps its permissions";
  EXPECT_EQ(flapkit_test::ListFolder(dir.path()),
            (std::vector<std::string>{"link.txt", "target.txt"}));
  // A folder is refused, and so is an empty name.
  EXPECT_THROW(WriteFileAtomic(dir.path(), "x"), OutputError);
  EXPECT_THROW(WriteFileAtomic("", "x"), OutputError);
  EXPECT_TRUE(ResolveOutput("/dev/null").write_through);
  EXPECT_EQ(ResolveOutput("/dev/stdout").fd, 1);
  EXPECT_FALSE(ResolveOutput(dir.File("link.txt")).write_through);
  EXPECT_EQ(ResolveOutput(dir.File("link.txt")).file, dir.File("target.txt"));
}

// Issue 16: a command that failed after writing one output left it behind. Inside a
// transaction the files are prepared and appear only on Commit.
TEST(FileIoTest, OutputTransactionMovesFilesIntoPlaceOnlyOnCommit) {
  flapkit_test::TempDir dir;
  {
    OutputTransaction t;
    WriteFileAtomic(dir.File("a.txt"), "a");
    WriteFileAtomic(dir.File("b.txt"), "b");
    EXPECT_FALSE(std::filesystem::exists(dir.File("a.txt")));
    EXPECT_EQ(flapkit_test::ListFolder(dir.path()).size(), 2u);  // the two temporary files
  }
  EXPECT_TRUE(flapkit_test::ListFolder(dir.path()).empty()) << "discarded without Commit";
  {
    OutputTransaction t;
    WriteFileAtomic(dir.File("a.txt"), "a");
    {
      OutputTransaction inner;  // nested: receives the writes while it is open
      WriteFileAtomic(dir.File("b.txt"), "b");
      inner.Commit();
    }
    EXPECT_TRUE(std::filesystem::exists(dir.File("b.txt")));
    EXPECT_FALSE(std::filesystem::exists(dir.File("a.txt")));
    t.Commit();
  }
  EXPECT_EQ(flapkit_test::ListFolder(dir.path()), (std::vector<std::string>{"a.txt", "b.txt"}));
  EXPECT_EQ(flapkit_test::ReadBytes(dir.File("a.txt")), "a");
}

// Issue 16: reading /dev/zero grew memory without bound.
TEST(FileIoTest, ReadsStopAtTheByteLimit) {
  ::setenv("FLAPKIT_MAX_INPUT_BYTES", "100000", 1);
  EXPECT_EQ(MaxInputBytes(), 100000u);
  try {
    ReadFile("/dev/zero");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "/dev/zero: more than 100000 bytes, the input limit (set FLAPKIT_MAX_INPUT_BYTES to "
              "a larger number of bytes to raise it; docs/reliability.md)");
  }
  flapkit_test::TempDir dir;
  flapkit_test::WriteText(dir.File("big"), std::string(100001, 'x'));
  EXPECT_THROW(ReadFile(dir.File("big")), InputError);
  flapkit_test::WriteText(dir.File("fits"), std::string(100000, 'x'));
  EXPECT_EQ(ReadFile(dir.File("fits")).size(), 100000u);
  ::unsetenv("FLAPKIT_MAX_INPUT_BYTES");
  EXPECT_EQ(MaxInputBytes(), std::size_t{256} << 20);
}

// Issue 16: provenance with a file name that is not UTF-8 made nlohmann throw type_error.316.
TEST(FileIoTest, DumpJsonEscapesBytesThatAreNotUtf8) {
  const nlohmann::json j = {{"data", "D\xff.csv"}, {"k\xfe", {1, "ok\xc3\xa9"}}};
  EXPECT_EQ(DumpJson(j), "{\n  \"data\": \"D\\\\xff.csv\",\n  \"k\\\\xfe\": [\n    1,\n    \"ok\xc3\xa9\"\n  ]\n}\n");
}

TEST(TextTest, PrintableEscapesControlsAndInvalidUtf8AndCuts) {
  EXPECT_EQ(Printable("a\nb\x01\x7f\xff\xc3\xa9", 100), "a\\x0ab\\x01\\x7f\\xff\xc3\xa9");
  EXPECT_EQ(Printable("abcdef", 3), "abc...");
  // A truncated sequence and an overlong form are not UTF-8.
  EXPECT_EQ(Printable("\xe2\x82", 10), "\\xe2\\x82");
  EXPECT_EQ(Printable("\xc0\xaf", 10), "\\xc0\\xaf");
}

TEST(TextTest, ValidUtf8EscapesOnlyInvalidBytes) {
  EXPECT_EQ(ValidUtf8("O\xff.json"), "O\\xff.json");
  EXPECT_EQ(ValidUtf8("caf\xc3\xa9\ttab"), "caf\xc3\xa9\ttab");
  // The result is valid UTF-8: nlohmann dumps it.
  EXPECT_NO_THROW(nlohmann::json(ValidUtf8("\xff\xfe")).dump());
}

}  // namespace
}  // namespace file_io_test
}  // namespace sysid
