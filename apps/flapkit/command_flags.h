// What a command's flags are bound into, the flag groups that several commands declare alike,
// and the factory that builds a rendered command from its flag declarations (docs/architecture.md,
// "A command in three parts"). Header only (a few lines each): the commands' unity batches compile
// them where they are used.
#ifndef FLAPKIT_COMMAND_FLAGS_H_
#define FLAPKIT_COMMAND_FLAGS_H_

#include <CLI/CLI.hpp>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>

#include "flapkit/common.h"

namespace flapkit {

/// What a command's flags are bound into: the typed run's Options (docs/architecture.md, "A command
/// in three parts") and --json.
template <class Options>
struct CommandFlags {
  Options options;
  bool json = false;
};

/// Whether an Outcome carries `warnings` for the caller to print (report's prints its own as it
/// runs).
template <class Outcome, class = void>
struct HasWarnings : std::false_type {};
template <class Outcome>
struct HasWarnings<Outcome, std::void_t<decltype(std::declval<Outcome>().warnings)>>
    : std::true_type {};

/// --json, bound to `flags->json`.
template <class Options>
void AddJsonFlag(CLI::App* sub, CommandFlags<Options>* flags,
                 const std::string& help = "Print the results as one JSON object") {
  sub->add_flag("--json", flags->json, help);
}

/// --notch-half-width-hz B and its alias --band-hz, both bound to `*band` (analyze, tune, report).
template <class T>
void AddNotchBandFlags(CLI::App* sub, T* band, const std::string& help) {
  sub->add_option("--notch-half-width-hz", *band, help);
  sub->add_option("--band-hz", *band, "Alias of --notch-half-width-hz");
}

/// --from, --to and --points of a logarithmic frequency grid (bode, compare); `which` names it in
/// the help ("--csv " or ""): "Lowest frequency of the WHICHgrid, Hz (default fs/10000)", ...
template <class Hz, class Points>
void AddGridFlags(CLI::App* sub, Hz* from, Hz* to, Points* points, const std::string& which) {
  sub->add_option("--from", *from,
                  "Lowest frequency of the " + which + "grid, Hz (default fs/10000)");
  sub->add_option("--to", *to, "Highest frequency of the " + which + "grid, Hz (default fs/2)");
  sub->add_option("--points", *points, "Points of the " + which + "log grid (default 1000)");
}

/// The subcommand `name` of `root`, described by `about`, whose flags `declare` binds into one
/// CommandFlags<Options>; its run is the typed `run` of those Options: the Outcome's warnings (if
/// it has them) printed with Warn(), then the Outcome rendered on stdout, as `json` with --json
/// and as `text` otherwise; exit 0 (errors leave as the run's exceptions).
template <class Options, class Outcome>
Command Rendered(CLI::App& root, const std::string& name, const std::string& about,
                 void (*declare)(CLI::App*, CommandFlags<Options>*), Outcome (*run)(const Options&),
                 nlohmann::json (*json)(const Outcome&), std::string (*text)(const Outcome&)) {
  auto flags = std::make_shared<CommandFlags<Options>>();
  CLI::App* sub = root.add_subcommand(name, about);
  declare(sub, flags.get());
  return {sub, [flags, run, json, text]() {
            const Outcome out = run(flags->options);
            if constexpr (HasWarnings<Outcome>::value) {
              for (const std::string& w : out.warnings) Warn(w);
            }
            if (flags->json) {
              PrintJson(json(out));
            } else {
              std::cout << text(out);
            }
            return 0;
          }};
}

/// The factory (CommandFactory) of the rendered command whose flags, run and renderings are
/// `kDeclare`, `kRun`, `kJson` and `kText` (Rendered); RegisterRendered sets its name and line.
template <auto kDeclare, auto kRun, auto kJson, auto kText>
struct RenderedFactory {
  static inline const char* name = nullptr;  // constant-initialized: set before main
  static inline const char* about = nullptr;
  static Command Add(CLI::App& root) {
    return Rendered(root, name, about, kDeclare, kRun, kJson, kText);
  }
};

/// Registers (RegisterCommand, at `order`) the command `name`, described by `about` in `flapkit
/// help` and its --help, whose flags `kDeclare` declares and whose run, --json object and text are
/// `kRun`, `kJson` and `kText`. For a file-scope `const bool kRegistered = ...`.
template <auto kDeclare, auto kRun, auto kJson, auto kText>
bool RegisterRendered(int order, const char* name, const char* about) {
  using Factory = RenderedFactory<kDeclare, kRun, kJson, kText>;
  Factory::name = name;
  Factory::about = about;
  return RegisterCommand(order, name, &Factory::Add);
}

}  // namespace flapkit

#endif  // FLAPKIT_COMMAND_FLAGS_H_
