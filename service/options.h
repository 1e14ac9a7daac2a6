// Terrell service: how the `terrell` commands declare and parse their options (CLI11). Each
// option is bound to a field by a setter that converts and checks its text while it is parsed;
// the value rules (integers, numbers, vectors, names) and their error messages live here, once,
// for render, serve, batch and the rest. Every option is `--name VALUE` or `--name=VALUE` (the
// empty value too); the last one given wins unless a command says otherwise.
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include <CLI/CLI.hpp>
#include <glm/glm.hpp>

#include "renderer/context/context.h"
#include "renderer/core/result.h"

namespace terrell::service::options {

// Sets a field from an option's text, or says why the text is wrong (ErrorCode::invalid_argument,
// the message naming the option, field = its name without "--").
using Setter = std::function<Status(const std::string& text)>;

// The value rules, also for texts that are not whole options (--background color:r,g,b).
// Integers: decimal (strtoll: optional sign), the whole text, within [lo, hi].
Result<long long> parse_integer(const std::string& name, const std::string& text, long long lo,
                                long long hi);
// Exactly n comma-separated numbers (strtod syntax).
Result<std::vector<double>> parse_numbers(const std::string& name, const std::string& text,
                                          std::size_t n);

// The range of integers whose real bounds a later check gives (the request's validation).
inline constexpr long long kAnyInt = 1000000000;

// --NAME VALUE: `set` gets the text. `type` is what the help shows for VALUE.
CLI::Option* value(CLI::App& app, const std::string& name, const std::string& type,
                   const std::string& description, Setter set);

// --NAME VALUE, repeatable: `set` gets each text, in the order given.
CLI::Option* values(CLI::App& app, const std::string& name, const std::string& type,
                    const std::string& description, Setter set);

// --NAME alone (no value; --NAME=true is allowed, any other value is an error).
CLI::Option* flag(CLI::App& app, const std::string& name, bool& dst,
                  const std::string& description);

// A positional argument (NAME in the usage line), at most one.
CLI::Option* argument(CLI::App& app, const std::string& name, std::string& dst,
                      const std::string& description);

// Text as given: a std::string or std::optional<std::string>.
template <class T>
CLI::Option* text(CLI::App& app, const std::string& name, T& dst, const std::string& type,
                  const std::string& description) {
  return value(app, name, type, description, [&dst](const std::string& v) -> Status {
    dst = v;
    return {};
  });
}

// An integer in [lo, hi] (any integral field type); the help shows the field's default.
template <class T>
CLI::Option* integer(CLI::App& app, const std::string& name, T& dst, long long lo, long long hi,
                     const std::string& description) {
  auto* opt =
      value(app, name, "INT", description, [&dst, name, lo, hi](const std::string& v) -> Status {
        auto n = parse_integer(name, v, lo, hi);
        if (!n) return n.error();
        dst = static_cast<T>(*n);
        return {};
      });
  return opt->default_str(std::to_string(dst));
}

// A number: a double or std::optional<double> (shown without a default).
template <class T>
CLI::Option* number(CLI::App& app, const std::string& name, T& dst, const std::string& type,
                    const std::string& description) {
  auto* opt = value(app, name, type, description, [&dst, name](const std::string& v) -> Status {
    auto n = parse_numbers(name, v, 1);
    if (!n) return n.error();
    dst = (*n)[0];
    return {};
  });
  if constexpr (std::is_arithmetic_v<T>) {
    std::ostringstream shown;
    shown << dst;
    opt->default_str(shown.str());
  }
  return opt;
}

// N comma-separated numbers into an optional glm vector ("x,y,z").
template <glm::length_t N, glm::qualifier Q>
CLI::Option* vec(CLI::App& app, const std::string& name, std::optional<glm::vec<N, double, Q>>& dst,
                 const std::string& type, const std::string& description) {
  return value(app, name, type, description, [&dst, name](const std::string& v) -> Status {
    auto n = parse_numbers(name, v, N);
    if (!n) return n.error();
    glm::vec<N, double, Q> out;
    for (glm::length_t i = 0; i < N; ++i) out[i] = (*n)[static_cast<std::size_t>(i)];
    dst = out;
    return {};
  });
}

// One of a set of names, read by the name's own parse function (pipeline::parse_method, ...);
// its error is reported as "--NAME: <its message>". `names` is what the help shows; the default
// is the field's, by the name's to_string.
template <class T>
CLI::Option* choice(CLI::App& app, const std::string& name, T& dst,
                    Result<T> (*parse)(const std::string&), const std::string& names,
                    const std::string& description) {
  return value(app, name, names, description,
               [&dst, name, parse](const std::string& v) -> Status {
                 auto parsed = parse(v);
                 if (!parsed)
                   return Error{parsed.error().code, "--" + name + ": " + parsed.error().message,
                                name};
                 dst = *parsed;
                 return {};
               })
      ->default_str(to_string(dst));
}

// --backend egl|osmesa and --egl-device N, shared by every command that makes a GL context.
void gl_context(CLI::App& app, context::ContextOptions& dst);

// Parses argv[first..argc) into app's options: Parsed::help when -h/--help was given (print
// help(app)), an Error for a bad argument (a setter's, or CLI11's for an unknown option, a
// missing value, an unexpected argument: all ErrorCode::invalid_argument).
enum class Parsed { run, help };
Result<Parsed> parse(CLI::App& app, int argc, char** argv, int first);

// The help text of a command (its usage line, options with their descriptions, footer).
std::string help(const CLI::App& app);

}  // namespace terrell::service::options
