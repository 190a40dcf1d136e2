// What every program's command line shares: number options checked by the
// toolkit's own rules (finite, in a range described in words: CLI11's own
// checks let "nan" through and print DBL_MAX with its 309 digits), and one
// exit code for a bad command line (2, as for any bad input).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "fpr/common/config.h"
#include "fpr/common/error.h"

namespace fpr::apps {

// A number option's text: finite and within `range`.
inline CLI::Validator Number(const Range& range) {
  return CLI::Validator(
      [range](std::string& text) -> std::string {
        const std::optional<double> v = ParseNumber(text);
        if (!v) return "'" + text + "' is not a finite number";
        if (!range.Contains(*v)) return "'" + text + "' is not " + range.Describe();
        return "";
      },
      range.Describe() == Range::Any().Describe() ? std::string() : range.Describe());
}

// Every floating-point option of `app` and its subcommands refuses what is
// not a finite number, also those given no range of their own.
inline void FiniteNumbers(CLI::App& app) {
  for (CLI::Option* o : app.get_options()) {
    if (o->get_type_name().rfind("FLOAT", 0) == 0) o->check(Number(Range::Any()));
  }
  for (CLI::App* sub : app.get_subcommands({})) FiniteNumbers(*sub);
}

}  // namespace fpr::apps

// CLI11_PARSE with the toolkit's exit codes: 0 after --help, 2 for a bad
// command line (CLI11's own codes run past 100).
#define FPR_PARSE(app, argc, argv)                                       \
  do {                                                                   \
    ::fpr::apps::FiniteNumbers(app);                                     \
    try {                                                                \
      (app).parse((argc), (argv));                                       \
    } catch (const CLI::ParseError& e) {                                 \
      return (app).exit(e) == 0 ? ::fpr::kExitOk : ::fpr::kExitBadInput; \
    }                                                                    \
  } while (false)
