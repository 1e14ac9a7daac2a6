// Terrell api: the bounded JSON parse (see json_document.h).
#include "api/json_document.h"

#include <cstddef>
#include <exception>
#include <string>
#include <utility>
#include <vector>

namespace terrell::api {

std::string member_path(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string index_path(const std::string& parent, std::size_t i) {
  return parent + "[" + std::to_string(i) + "]";
}

std::string strip_exception_id(const std::string& what) {
  if (!what.empty() && what.front() == '[') {
    const auto close = what.find("] ");
    if (close != std::string::npos) return what.substr(close + 2);
  }
  return what;
}

namespace {

class DomBuilder final : public nlohmann::json_sax<json> {
 public:
  explicit DomBuilder(std::size_t max_depth) : max_depth_(max_depth) {}

  bool null() override { return put(json(nullptr)); }
  bool boolean(bool val) override { return put(json(val)); }
  bool number_integer(number_integer_t val) override { return put(json(val)); }
  bool number_unsigned(number_unsigned_t val) override { return put(json(val)); }
  bool number_float(number_float_t val, const string_t& /*text*/) override {
    return put(json(val));
  }
  bool string(string_t& val) override { return put(json(std::move(val))); }
  bool binary(binary_t& /*val*/) override {
    return fail("binary values are not JSON", current_path());
  }
  bool start_object(std::size_t /*elements*/) override { return open(json::object()); }
  bool key(string_t& val) override {
    Frame& top = stack_.back();
    if (top.node->contains(val)) {
      return fail("duplicate key '" + val + "'", member_path(top.path, val));
    }
    top.key = std::move(val);
    return true;
  }
  bool end_object() override { return close(); }
  bool start_array(std::size_t /*elements*/) override { return open(json::array()); }
  bool end_array() override { return close(); }
  bool parse_error(std::size_t /*position*/, const std::string& /*last_token*/,
                   const nlohmann::json::exception& ex) override {
    if (!failed_) fail("body is not valid JSON: " + strip_exception_id(ex.what()), {});
    return false;
  }

  bool failed() const { return failed_; }
  const Error& error() const { return error_; }
  json& root() { return root_; }

 private:
  struct Frame {
    json* node;
    std::string path;  // of this container
    std::string key;   // objects: the key whose value comes next
  };

  std::string current_path() const {
    if (stack_.empty()) return {};
    const Frame& top = stack_.back();
    return top.node->is_array() ? index_path(top.path, top.node->size())
                                : member_path(top.path, top.key);
  }

  // Inserts a value at the current position; returns where it went.
  json* insert(json value) {
    if (stack_.empty()) {
      root_ = std::move(value);
      return &root_;
    }
    Frame& top = stack_.back();
    if (top.node->is_array()) {
      top.node->push_back(std::move(value));
      return &top.node->back();
    }
    json& slot = (*top.node)[top.key];
    slot = std::move(value);
    return &slot;
  }

  bool put(json value) {
    insert(std::move(value));
    return true;
  }

  bool open(json container) {
    const std::string path = current_path();
    if (stack_.size() >= max_depth_) {
      return fail("nested deeper than " + std::to_string(max_depth_) + " levels", path);
    }
    json* node = insert(std::move(container));
    stack_.push_back(Frame{node, path, {}});
    return true;
  }

  bool close() {
    if (!stack_.empty()) stack_.pop_back();
    return true;
  }

  bool fail(std::string message, std::string path) {
    failed_ = true;
    error_ = make_error(ErrorCode::invalid_argument, std::move(message), std::move(path));
    return false;
  }

  std::size_t max_depth_;
  json root_;
  std::vector<Frame> stack_;
  bool failed_ = false;
  Error error_;
};

}  // namespace

// Parses `text` into a document; every failure is a malformed body.
Result<json> parse_document(const std::string& text, std::size_t max_depth) {
  // nlohmann's lexer takes a NUL byte for the end of input, so "{}\0garbage" would parse as
  // "{}". JSON allows no raw NUL anywhere (in strings it must be escaped as \u0000).
  if (const std::size_t nul = text.find('\0'); nul != std::string::npos) {
    return make_error(ErrorCode::invalid_argument,
                      "body is not valid JSON: a NUL byte at offset " + std::to_string(nul));
  }
  DomBuilder builder(max_depth == 0 ? 1 : max_depth);
  bool ok = false;
  try {
    ok = json::sax_parse(text, &builder, json::input_format_t::json, /*strict=*/true);
  } catch (const std::exception& e) {
    return make_error(ErrorCode::invalid_argument,
                      std::string("body is not valid JSON: ") + strip_exception_id(e.what()));
  }
  if (builder.failed()) return builder.error();
  if (!ok) return make_error(ErrorCode::invalid_argument, "body is not valid JSON");
  return std::move(builder.root());
}

}  // namespace terrell::api
