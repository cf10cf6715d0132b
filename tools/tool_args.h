// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* The command-line parser every laser3d-* tool shares, so they all treat -h/--help, missing
 * values, unknown options and malformed numbers the same way:
 *
 *   tools::ArgParser args("laser3d-bud-tops", usage);
 *   args.text("--map", &map_file).number("--radius", &radius).text("--csv", &csv);
 *   if (const auto status = args.parse(argc, argv)) return *status;
 *
 * Options are handled in command-line order (a handler may depend on an earlier option, e.g.
 * laser3d-line-board-poses' --camera before --floor). Every usage error is one line,
 * "<program>: <what is wrong>", on stderr and exit status 2; numbers are parsed strictly, so
 * "--frames 12x" is refused instead of becoming atoi's 12 (or "" atoi's 0). */
#pragma once

#include <cstdio>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace laser3d::tools {

/* Thrown by an option handler for a value it cannot use; parse() prints "<program>: <what()>"
 * (plus the usage when show_usage) and returns 2. */
class UsageError : public std::runtime_error {
 public:
  explicit UsageError(const std::string &message, bool show_usage = false)
      : std::runtime_error(message), show_usage(show_usage) {}
  bool show_usage;
};

class ArgParser {
 public:
  using Usage = void (*)(FILE *out);

  ArgParser(std::string program, Usage usage);

  /* `names` lists the spellings of one option separated by '|', e.g. "-o|--output". */
  ArgParser &flag(const std::string &names, std::function<void()> on_flag);
  ArgParser &text(const std::string &names, std::string *target);
  ArgParser &text(const std::string &names, std::function<void(const std::string &)> on_value);
  /* repeatable: every occurrence appends */
  ArgParser &texts(const std::string &names, std::vector<std::string> *target);
  ArgParser &integer(const std::string &names, int *target);
  ArgParser &integer(const std::string &names, std::function<void(int)> on_value);
  ArgParser &number(const std::string &names, double *target);
  ArgParser &number(const std::string &names, std::function<void(double)> on_value);
  /* Arguments not starting with '-' (image files, gst-launch sources); without this they are
   * usage errors. */
  ArgParser &positionals(std::vector<std::string> *target);

  /* Handles argv[1..]: the exit status main should return right away (0 after --help, 2 after
   * a usage error), or nullopt to go on. */
  std::optional<int> parse(int argc, char **argv) const;

  /* For checks after parse() (required options...): prints "<program>: <message>" (when not
   * empty) and the usage on stderr; returns 2, the status to exit with. */
  int usage_error(const std::string &message) const;

  const std::string &program() const { return program_; }

 private:
  struct Option {
    std::vector<std::string> names;
    bool takes_value = true;
    std::function<void(const std::string &name, const std::string &value)> handle;
  };
  ArgParser &add(const std::string &names, bool takes_value,
                 std::function<void(const std::string &, const std::string &)> handle);
  const Option *find(const std::string &name) const;

  std::string program_;
  Usage usage_;
  std::vector<Option> options_;
  std::vector<std::string> *positionals_ = nullptr;
};

/* Strict conversions: the whole text must be the number (no blanks, no trailing characters),
 * in range and finite; nullopt otherwise. */
std::optional<int> parse_int(const std::string &text);
std::optional<double> parse_double(const std::string &text);

/* "9x6" -> (9, 6), both >= 1; "1.5,-2,0" -> {1.5, -2, 0} with exactly `count` numbers (any
 * number when 0); nullopt when malformed. */
std::optional<std::pair<int, int>> parse_size(const std::string &text);
std::optional<std::vector<double>> parse_numbers(const std::string &text, size_t count);

}  // namespace laser3d::tools
