// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "tool_args.h"

#include <charconv>
#include <cmath>
#include <sstream>
#include <system_error>

namespace laser3d::tools {

ArgParser::ArgParser(std::string program, Usage usage) : program_(std::move(program)), usage_(usage) {}

ArgParser &ArgParser::add(const std::string &names, bool takes_value,
                          std::function<void(const std::string &, const std::string &)> handle) {
  Option option;
  std::istringstream spellings(names);
  for (std::string name; std::getline(spellings, name, '|');) option.names.push_back(name);
  option.takes_value = takes_value;
  option.handle = std::move(handle);
  options_.push_back(std::move(option));
  return *this;
}

ArgParser &ArgParser::flag(const std::string &names, std::function<void()> on_flag) {
  return add(names, false, [on_flag = std::move(on_flag)](const std::string &, const std::string &) { on_flag(); });
}

ArgParser &ArgParser::text(const std::string &names, std::string *target) {
  return add(names, true, [target](const std::string &, const std::string &value) { *target = value; });
}

ArgParser &ArgParser::text(const std::string &names, std::function<void(const std::string &)> on_value) {
  return add(names, true,
             [on_value = std::move(on_value)](const std::string &, const std::string &value) { on_value(value); });
}

ArgParser &ArgParser::texts(const std::string &names, std::vector<std::string> *target) {
  return add(names, true, [target](const std::string &, const std::string &value) { target->push_back(value); });
}

ArgParser &ArgParser::integer(const std::string &names, int *target) {
  return integer(names, [target](int value) { *target = value; });
}

ArgParser &ArgParser::integer(const std::string &names, std::function<void(int)> on_value) {
  return add(names, true, [on_value = std::move(on_value)](const std::string &name, const std::string &value) {
    const auto parsed = parse_int(value);
    if (!parsed) throw UsageError(name + " wants an integer, got '" + value + "'");
    on_value(*parsed);
  });
}

ArgParser &ArgParser::number(const std::string &names, double *target) {
  return number(names, [target](double value) { *target = value; });
}

ArgParser &ArgParser::number(const std::string &names, std::function<void(double)> on_value) {
  return add(names, true, [on_value = std::move(on_value)](const std::string &name, const std::string &value) {
    const auto parsed = parse_double(value);
    if (!parsed) throw UsageError(name + " wants a number, got '" + value + "'");
    on_value(*parsed);
  });
}

ArgParser &ArgParser::positionals(std::vector<std::string> *target) {
  positionals_ = target;
  return *this;
}

const ArgParser::Option *ArgParser::find(const std::string &name) const {
  for (const Option &option : options_)
    for (const std::string &spelling : option.names)
      if (spelling == name) return &option;
  return nullptr;
}

std::optional<int> ArgParser::parse(int argc, char **argv) const {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      usage_(stdout);
      return 0;
    }
    const Option *option = find(arg);
    if (!option) {
      if (positionals_ && arg.rfind('-', 0) != 0) {
        positionals_->push_back(arg);
        continue;
      }
      return usage_error((arg.rfind('-', 0) == 0 ? "unknown option " : "unexpected argument ") + arg);
    }
    std::string value;
    if (option->takes_value) {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s: %s needs a value\n", program_.c_str(), arg.c_str());
        return 2;
      }
      value = argv[++i]; /* taken as it is, even when it starts with '-' ("--focal -3") */
    }
    try {
      option->handle(arg, value);
    } catch (const UsageError &e) {
      if (e.show_usage) return usage_error(e.what());
      std::fprintf(stderr, "%s: %s\n", program_.c_str(), e.what());
      return 2;
    }
  }
  return std::nullopt;
}

int ArgParser::usage_error(const std::string &message) const {
  if (!message.empty()) std::fprintf(stderr, "%s: %s\n", program_.c_str(), message.c_str());
  usage_(stderr);
  return 2;
}

namespace {

/* std::from_chars: the whole text or nothing, and independent of the C locale (which gst_init
 * may have set from the environment: strtod would then stop at the '.' of "0.05"). It refuses
 * blanks and a leading '+', which we allow for the sign only. */
template <typename T>
std::optional<T> parse_whole(const std::string &text) {
  const char *begin = text.data(), *end = text.data() + text.size();
  if (begin != end && *begin == '+' && end - begin > 1 && begin[1] != '-') ++begin;
  T value{};
  const auto [stop, error] = std::from_chars(begin, end, value);
  if (begin == end || error != std::errc() || stop != end) return std::nullopt;
  return value;
}

}  // namespace

std::optional<int> parse_int(const std::string &text) { return parse_whole<int>(text); }

std::optional<double> parse_double(const std::string &text) {
  const auto value = parse_whole<double>(text);
  if (!value || !std::isfinite(*value)) return std::nullopt; /* from_chars reads "inf" and "nan" */
  return value;
}

std::optional<std::pair<int, int>> parse_size(const std::string &text) {
  const size_t x = text.find_first_of("xX");
  if (x == std::string::npos) return std::nullopt;
  const auto a = parse_int(text.substr(0, x)), b = parse_int(text.substr(x + 1));
  if (!a || !b || *a < 1 || *b < 1) return std::nullopt;
  return std::make_pair(*a, *b);
}

std::optional<std::vector<double>> parse_numbers(const std::string &text, size_t count) {
  std::vector<double> numbers;
  std::istringstream items(text);
  for (std::string item; std::getline(items, item, ',');) {
    const auto number = parse_double(item);
    if (!number) return std::nullopt;
    numbers.push_back(*number);
  }
  if (count && numbers.size() != count) return std::nullopt;
  return numbers;
}

}  // namespace laser3d::tools
