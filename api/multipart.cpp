// Terrell api: multipart/form-data (RFC 7578 over RFC 2046 framing), see multipart.h. The body
// is scanned with std::string searches only, so no read goes past its end; malformed framing,
// a missing close delimiter and parts without a Content-Disposition are errors.
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "api/multipart.h"

namespace terrell::api {

namespace {

constexpr std::size_t kMaxHeaderBytes = 16u << 10;  // one part's header block
constexpr std::size_t kMaxBoundary = 70;            // RFC 2046

Error bad(std::string message, std::string field = {}) {
  return make_error(ErrorCode::invalid_argument, std::move(message), std::move(field));
}

char lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

std::string to_lower(std::string s) {
  for (char& c : s) c = lower(c);
  return s;
}

bool is_space(char c) { return c == ' ' || c == '\t'; }

std::string trim(const std::string& s) {
  std::size_t b = 0;
  std::size_t e = s.size();
  while (b < e && is_space(s[b])) ++b;
  while (e > b && is_space(s[e - 1])) --e;
  return s.substr(b, e - b);
}

// A header value "token; a=b; c=\"d;e\"": the leading token (lower case) and its parameters
// (names lower case, values unquoted).
struct HeaderValue {
  std::string token;
  std::vector<std::pair<std::string, std::string>> params;

  const std::string* find(const std::string& name) const {
    for (const auto& p : params) {
      if (p.first == name) return &p.second;
    }
    return nullptr;
  }
};

Result<HeaderValue> parse_header_value(const std::string& value, const char* header) {
  HeaderValue out;
  std::size_t i = 0;
  const std::size_t n = value.size();
  while (i < n && value[i] != ';') ++i;
  out.token = to_lower(trim(value.substr(0, i)));
  while (i < n) {
    ++i;  // ';'
    while (i < n && is_space(value[i])) ++i;
    if (i >= n) break;  // a trailing ';'
    const std::size_t name_begin = i;
    while (i < n && value[i] != '=' && value[i] != ';') ++i;
    std::string name = to_lower(trim(value.substr(name_begin, i - name_begin)));
    std::string param;
    if (i < n && value[i] == '=') {
      ++i;
      while (i < n && is_space(value[i])) ++i;
      if (i < n && value[i] == '"') {
        ++i;
        bool closed = false;
        while (i < n) {
          const char c = value[i++];
          if (c == '"') {
            closed = true;
            break;
          }
          if (c == '\\' && i < n) {
            param.push_back(value[i++]);
          } else {
            param.push_back(c);
          }
        }
        if (!closed) {
          return bad(std::string(header) + " has an unterminated quoted parameter", header);
        }
        while (i < n && value[i] != ';') {
          if (!is_space(value[i])) {
            return bad(std::string(header) + " has characters after a quoted parameter", header);
          }
          ++i;
        }
      } else {
        const std::size_t vb = i;
        while (i < n && value[i] != ';') ++i;
        param = trim(value.substr(vb, i - vb));
      }
    }
    if (name.empty()) return bad(std::string(header) + " has a parameter without a name", header);
    out.params.emplace_back(std::move(name), std::move(param));
  }
  return out;
}

bool has_control(const std::string& s) {
  for (const char c : s) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return true;
  }
  return false;
}

// One part's header block (lines separated by CRLF, no final empty line).
Status parse_part_headers(const std::string& block, std::size_t index, Part* part) {
  const std::string where = "multipart part " + std::to_string(index);
  bool disposition = false;
  std::size_t pos = 0;
  while (pos < block.size()) {
    std::size_t eol = block.find("\r\n", pos);
    if (eol == std::string::npos) eol = block.size();
    const std::string line = block.substr(pos, eol - pos);
    pos = eol + 2;
    if (line.empty()) continue;
    if (is_space(line.front())) return bad(where + ": folded header lines are not supported");
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos || colon == 0) {
      return bad(where + ": malformed header line (no name before ':')");
    }
    const std::string name = to_lower(trim(line.substr(0, colon)));
    const std::string value = trim(line.substr(colon + 1));
    if (name == "content-disposition") {
      if (disposition) return bad(where + ": more than one Content-Disposition header");
      disposition = true;
      auto hv = parse_header_value(value, "Content-Disposition");
      if (!hv) return bad(where + ": " + hv.error().message);
      if (hv->token != "form-data") {
        return bad(where + ": Content-Disposition must be form-data (got \"" + hv->token + "\")");
      }
      const std::string* part_name = hv->find("name");
      if (part_name == nullptr || part_name->empty()) {
        return bad(where + ": Content-Disposition has no name");
      }
      part->name = *part_name;
      if (const std::string* filename = hv->find("filename"); filename != nullptr) {
        part->filename = *filename;
      }
      if (has_control(part->name) || has_control(part->filename)) {
        return bad(where + ": control characters in the part's name or filename");
      }
    } else if (name == "content-type") {
      part->content_type = value;
    }
    // Other headers (Content-Transfer-Encoding is deprecated by RFC 7578) are ignored.
  }
  if (!disposition) return bad(where + " has no Content-Disposition header");
  return {};
}

}  // namespace

Result<std::vector<Part>> parse_multipart(const std::string& content_type, const std::string& body,
                                          std::size_t max_parts) {
  auto ct = parse_header_value(content_type, "Content-Type");
  if (!ct) return ct.error();
  if (ct->token != "multipart/form-data") {
    return make_error(ErrorCode::unsupported_media,
                      "expected multipart/form-data (got \"" + ct->token + "\")", "Content-Type");
  }
  const std::string* boundary_param = ct->find("boundary");
  if (boundary_param == nullptr || boundary_param->empty()) {
    return bad("multipart body without boundary (the Content-Type needs boundary=...)",
               "Content-Type");
  }
  const std::string& boundary = *boundary_param;
  if (boundary.size() > kMaxBoundary || has_control(boundary)) {
    return bad("multipart boundary must be 1 to 70 printable characters", "Content-Type");
  }

  const std::string dash = "--" + boundary;
  const std::string delimiter = "\r\n" + dash;
  // The first delimiter: at the very start, or after a preamble.
  std::size_t pos = 0;
  if (body.compare(0, dash.size(), dash) == 0) {
    pos = dash.size();
  } else {
    const std::size_t first = body.find(delimiter);
    if (first == std::string::npos) return bad("multipart body has no boundary line");
    pos = first + delimiter.size();
  }

  std::vector<Part> parts;
  while (true) {
    // After a delimiter: "--" closes the body; otherwise optional padding, then CRLF.
    if (body.compare(pos, 2, "--") == 0) break;  // the epilogue, if any, is ignored
    while (pos < body.size() && is_space(body[pos])) ++pos;
    if (body.compare(pos, 2, "\r\n") != 0) {
      return bad(pos >= body.size() ? "multipart body is truncated (no final boundary)"
                                    : "multipart boundary line is malformed");
    }
    pos += 2;
    if (parts.size() >= max_parts) {
      return make_error(ErrorCode::limit_exceeded,
                        "multipart body has more than " + std::to_string(max_parts) + " parts");
    }
    Part part;
    std::size_t content = 0;
    if (body.compare(pos, 2, "\r\n") == 0) {
      content = pos + 2;  // no headers
    } else {
      const std::size_t end = body.find("\r\n\r\n", pos);
      if (end == std::string::npos) {
        return bad("multipart body is truncated (part " + std::to_string(parts.size()) +
                   " headers do not end)");
      }
      if (end - pos > kMaxHeaderBytes) {
        return bad("multipart part " + std::to_string(parts.size()) + " headers are too long");
      }
      if (auto st = parse_part_headers(body.substr(pos, end - pos), parts.size(), &part); !st) {
        return st.error();
      }
      content = end + 4;
    }
    if (part.name.empty()) {
      return bad("multipart part " + std::to_string(parts.size()) +
                 " has no Content-Disposition header");
    }
    const std::size_t next = body.find(delimiter, content);
    if (next == std::string::npos) {
      return bad("multipart body is truncated (no final boundary)");
    }
    part.bytes.assign(body.begin() + static_cast<std::ptrdiff_t>(content),
                      body.begin() + static_cast<std::ptrdiff_t>(next));
    parts.push_back(std::move(part));
    pos = next + delimiter.size();
  }
  return parts;
}

}  // namespace terrell::api
