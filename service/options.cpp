// Terrell service: the commands' options (see options.h).
#include "service/options.h"

#include <cerrno>
#include <cstdlib>
#include <exception>
#include <memory>
#include <utility>

namespace terrell::service::options {

namespace {

// A setter's error on its way out of CLI11's parse (which calls the setters).
struct SetterError : std::exception {
  explicit SetterError(Error e) : error(std::move(e)) {}
  const char* what() const noexcept override { return error.message.c_str(); }
  Error error;
};

// The help's first column (option names, value types, defaults).
constexpr std::size_t kHelpColumn = 36;

}  // namespace

Result<long long> parse_integer(const std::string& name, const std::string& text, long long lo,
                                long long hi) {
  char* end = nullptr;
  errno = 0;
  const long long n = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno != 0 || n < lo || n > hi) {
    if (lo == -kAnyInt && hi == kAnyInt) {
      return make_error(ErrorCode::invalid_argument,
                        "--" + name + " expects an integer (got '" + text + "')", name);
    }
    return make_error(ErrorCode::invalid_argument,
                      "--" + name + " must be an integer in [" + std::to_string(lo) + ", " +
                          std::to_string(hi) + "] (got '" + text + "')",
                      name);
  }
  return n;
}

Result<std::vector<double>> parse_numbers(const std::string& name, const std::string& text,
                                          std::size_t n) {
  auto bad = [&] {
    return make_error(ErrorCode::invalid_argument,
                      "--" + name + " expects " + std::to_string(n) +
                          " comma-separated numbers (got '" + text + "')",
                      name);
  };
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0') return bad();
    out.push_back(v);
  }
  if (out.size() != n) return bad();
  return out;
}

CLI::Option* value(CLI::App& app, const std::string& name, const std::string& type,
                   const std::string& description, Setter set) {
  auto* opt = app.add_option(
      "--" + name,
      [set = std::move(set)](const CLI::results_t& results) {
        if (auto st = set(results.back()); !st) throw SetterError(st.error());
        return true;
      },
      description);
  return opt->type_name(type)->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
}

CLI::Option* values(CLI::App& app, const std::string& name, const std::string& type,
                    const std::string& description, Setter set) {
  auto* opt = app.add_option(
      "--" + name,
      [set = std::move(set)](const CLI::results_t& results) {
        for (const std::string& r : results) {
          if (auto st = set(r); !st) throw SetterError(st.error());
        }
        return true;
      },
      description);
  return opt->type_name(type)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

CLI::Option* flag(CLI::App& app, const std::string& name, bool& dst,
                  const std::string& description) {
  return app.add_flag("--" + name, dst, description)->disable_flag_override();
}

CLI::Option* argument(CLI::App& app, const std::string& name, std::string& dst,
                      const std::string& description) {
  return app.add_option(name, dst, description)->type_name("");
}

void gl_context(CLI::App& app, context::ContextOptions& dst) {
  choice(app, "backend", dst.backend, context::parse_backend, "egl|osmesa", "GL backend");
  integer(app, "egl-device", dst.egl_device, 0, 1024,
          "EGL device index from terrell info (default TERRELL_EGL_DEVICE)")
      ->default_str("");
}

Result<Parsed> parse(CLI::App& app, int argc, char** argv, int first) {
  std::vector<std::string> args;  // CLI11 takes them last first
  for (int i = argc - 1; i >= first; --i) {
    std::string a = argv[i];
    // "--name=" is the empty value, as "--name ''" is (CLI11 would take the next argument).
    if (a.size() > 3 && a.rfind("--", 0) == 0 && a.find('=') == a.size() - 1) {
      args.emplace_back();
      a.pop_back();
    }
    args.push_back(std::move(a));
  }
  try {
    app.parse(args);
  } catch (const SetterError& e) {
    return e.error;
  } catch (const CLI::CallForHelp&) {
    return Parsed::help;
  } catch (const CLI::ExtrasError& e) {
    // Named as before CLI11 (whose message lists the arguments last first).
    const std::vector<std::string> rest = app.remaining();
    if (rest.empty()) return make_error(ErrorCode::invalid_argument, e.what());
    const std::string& a = rest.front();
    if (a.rfind("--", 0) != 0)
      return make_error(ErrorCode::invalid_argument, "unexpected argument '" + a + "'");
    const std::string name = a.substr(2, a.find('=') - 2);
    return make_error(ErrorCode::invalid_argument, "unknown option --" + name, name);
  } catch (const CLI::ParseError& e) {
    return make_error(ErrorCode::invalid_argument, e.what());
  }
  return Parsed::run;
}

std::string help(const CLI::App& app) {
  auto formatter = std::make_shared<CLI::Formatter>();
  formatter->column_width(kHelpColumn);
  formatter->label("Subcommands", "Commands");
  formatter->label("SUBCOMMAND", "COMMAND");
  return formatter->make_help(&app, app.get_name(), CLI::AppFormatMode::Normal);
}

}  // namespace terrell::service::options
