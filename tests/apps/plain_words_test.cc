// util/flapkit_binary.cc's PlainWords: how RunFlapkit splits a command line when it runs
// flapkit::Main in the test process (the sanitizer build). The reference is the shell itself:
// for every line PlainWords accepts, `sh -c` must hand a program the same words; the lines it
// refuses are those only the shell can run.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "util/flapkit_binary.h"
#include "util/test_util.h"

namespace plain_words_test {
namespace {

using flapkit_test::PlainWords;

// The words `sh -c` passes for LINE: printf prints each argument followed by a NUL byte.
std::vector<std::string> ShellWords(const std::string& line) {
  const flapkit_test::CommandResult r = flapkit_test::Run("printf '%s\\0' " + line);
  EXPECT_EQ(r.exit_code, 0) << flapkit_test::Show(r);
  std::vector<std::string> words;
  std::string w;
  for (char c : r.out) {
    if (c == '\0') {
      words.push_back(w);
      w.clear();
    } else {
      w += c;
    }
  }
  return words;
}

TEST(PlainWordsTest, AgreesWithTheShell) {
  const std::string odd_name = "/tmp/a b/it's \"here\"; $HOME | `x` *.csv";
  const std::vector<std::string> lines = {
      "identify data/ident.csv --order 4 -o m.json",
      "  bode   m.json\t--band 1:2e3  --points=400 ",
      "margins " + flapkit_test::Quote(odd_name) + " --json",
      "tune m.json --band-hz 50,100 --max-notch-db -3.5 --out a%b^c@d+e",
      "lift x" + flapkit_test::Quote("") + "y ''",
      "simulate a\\ b\\'c m.json",
      "reduce --order=12 -- -x",
  };
  for (const std::string& line : lines) {
    SCOPED_TRACE(line);
    const auto words = PlainWords(line);
    ASSERT_TRUE(words.has_value());
    EXPECT_EQ(*words, ShellWords(line));
  }
  // Spot checks of what the shell gave (so that a broken shell call cannot pass the loop).
  EXPECT_EQ(*PlainWords("margins " + flapkit_test::Quote(odd_name)),
            (std::vector<std::string>{"margins", odd_name}));
  EXPECT_EQ(*PlainWords("lift x''y ''"), (std::vector<std::string>{"lift", "xy", ""}));
  EXPECT_EQ(*PlainWords("simulate a\\ b"), (std::vector<std::string>{"simulate", "a b"}));
  EXPECT_EQ(*PlainWords(""), std::vector<std::string>{});
}

TEST(PlainWordsTest, LeavesShellSyntaxToTheShell) {
  for (const std::string line :
       {"identify - < data/ident.csv", "bode m.json > out.csv", "bode m.json 2>&1",
        "bode m.json | head", "bode m.json; true", "bode m.json && true", "bode $HOME/m.json",
        "bode `pwd`/m.json", "bode $(pwd)/m.json", "bode *.json", "bode m?.json",
        "bode \"m.json\"", "bode ~/m.json", "bode m.json # comment", "bode 'm.json",
        "bode m.json\\", "bode (m.json)", "bode {a,b}.json", "bode m.json &", "bode [ab].json",
        "bode !x"}) {
    EXPECT_FALSE(PlainWords(line).has_value()) << line;
  }
}

}  // namespace
}  // namespace plain_words_test
