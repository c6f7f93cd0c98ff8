// flapkit/parse_message.h: a CLI11 parse error as the contract's one-line error (docs/cli.md),
// naming the flag, what it accepts and, for a typo, the nearest flag.
#include "flapkit/parse_message.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <string>
#include <vector>

namespace flapkit {
namespace parse_message {
namespace {

// What an option accepts, in words, from its CLI11 type and its help text.
std::string Accepts(const CLI::Option* opt) {
  std::string type = opt->get_type_name();
  std::string what;
  if (type.rfind("INT", 0) == 0) {
    what = "a whole number";
  } else if (type.rfind("UINT", 0) == 0) {
    what = "a whole number >= 0";
  } else if (type.rfind("FLOAT", 0) == 0) {
    what = "a number";
  } else {
    what = "a value";
  }
  const std::string desc = opt->get_description();
  return desc.empty() ? what : what + ": " + desc;
}

// Levenshtein distance (for "did you mean").
size_t Distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// The flag of `app` nearest to `word`, when it is near (a typo), else "".
std::string Nearest(const CLI::App* app, const std::string& word) {
  std::string best;
  size_t best_d = std::max<size_t>(3, word.size() / 3) + 1;
  for (const CLI::Option* opt : app->get_options()) {
    for (const std::string& n : opt->get_lnames()) {
      const size_t d = Distance(word, "--" + n);
      if (d < best_d) best_d = d, best = "--" + n;
    }
  }
  return best;
}

// "'CMD' has no flag --X (did you mean --Y? see ...)" for the word `word` ("--X" or "--X=V").
std::string NoSuchFlag(const CLI::App* sub, const std::string& word, const std::string& see) {
  const std::string flag = word.substr(0, word.find('='));
  const std::string near = Nearest(sub, flag);
  return "'" + sub->get_name() + "' has no flag " + flag + " (" +
         (near.empty() ? "" : "did you mean " + near + "? ") + see + " for its flags)";
}

}  // namespace
}  // namespace parse_message

// A CLI11 parse error as the contract's one-line error: names the flag and what it accepts
// (CLI11's own wording, "The following arguments were not expected: ...", "Could not convert:
// --order = auto", never reaches the user).
std::string ParseMessage(const CLI::ParseError& e, const CLI::App& root, const CLI::App* sub) {
  using namespace parse_message;
  const std::string where = sub ? " " + sub->get_name() : std::string();
  const std::string see = "see 'flapkit help" + where + "'";
  const std::string text = e.what();
  auto option = [&](const std::string& name) -> const CLI::Option* {
    return sub ? sub->get_option_no_throw(name) : root.get_option_no_throw(name);
  };
  auto after = [&](const std::string& prefix) {
    return text.rfind(prefix, 0) == 0 ? text.substr(prefix.size()) : std::string();
  };
  if (dynamic_cast<const CLI::ExtrasError*>(&e)) {
    std::string args = after("The following arguments were not expected: ");
    if (args.empty()) args = after("The following argument was not expected: ");
    // CLI11 lists them last first: the first flag on the command line, else the first word.
    std::vector<std::string> words;
    for (size_t at = 0; at <= args.size();) {
      const size_t sp = args.find(' ', at);
      const std::string w = args.substr(at, sp == std::string::npos ? std::string::npos : sp - at);
      if (!w.empty()) words.insert(words.begin(), w);
      if (sp == std::string::npos) break;
      at = sp + 1;
    }
    std::string first = words.empty() ? std::string() : words.front();
    for (const std::string& w : words) {
      if (w.rfind("-", 0) == 0) {
        first = w;
        break;
      }
    }
    if (!sub) return "unknown command '" + first + "' (" + see + " for the commands)";
    if (first.rfind("-", 0) == 0) return NoSuchFlag(sub, first, see);
    return "'" + sub->get_name() + "' takes no further argument '" + first + "' (" + see + ")";
  }
  if (dynamic_cast<const CLI::ConversionError*>(&e) ||
      dynamic_cast<const CLI::ValidationError*>(&e)) {
    std::string rest = after("Could not convert: ");
    const size_t eq = rest.find(" = ");
    if (eq != std::string::npos) {
      const std::string name = rest.substr(0, eq), value = rest.substr(eq + 3);
      if (const CLI::Option* opt = option(name)) {
        return name + " is '" + value + "': give " + Accepts(opt) + " (" + see + ")";
      }
      return name + " is '" + value + "' (" + see + ")";
    }
  }
  if (dynamic_cast<const CLI::RequiredError*>(&e) && sub != nullptr) {
    // A misspelt flag makes a required one "missing": name the word not understood first.
    for (const std::string& w : sub->remaining()) {
      if (w.rfind("-", 0) == 0) return NoSuchFlag(sub, w, see);
    }
  }
  if (dynamic_cast<const CLI::RequiredError*>(&e)) {
    const size_t at = text.find(" is required");
    if (at != std::string::npos) {
      const std::string name = text.substr(0, at);
      if (const CLI::Option* opt = option(name)) {
        return name + " is required: give " + Accepts(opt) + " (" + see + ")";
      }
    }
    return text + " (" + see + ")";
  }
  if (dynamic_cast<const CLI::ArgumentMismatch*>(&e)) {
    const std::string name = text.substr(0, text.find(':'));
    if (const CLI::Option* opt = option(name)) {
      return name + " needs a value: give " + Accepts(opt) + " (" + see + ")";
    }
  }
  return text + " (" + see + ")";
}

}  // namespace flapkit
